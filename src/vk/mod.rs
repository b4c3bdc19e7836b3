//! A thin layer over ash and gpu-allocator: instance and device choice with optional
//! features, buffers, compute pipelines (specialized, cached, checked against their
//! reflected SPIR-V), command recording with explicit barriers that keeps alive what it
//! references, timestamp queries, SPIR-V reflection, and a window's surface and swapchain. It knows nothing of ray tracing,
//! and no raw Vulkan handle leaves it.

mod buffer;
mod commands;
mod context;
mod error;
mod pipeline;
pub mod spirv;
mod swapchain;
mod timestamps;

pub use buffer::{Buffer, BufferDesc, DEDICATED_READBACK_FROM};
pub use commands::{Access, Recorder};
pub use context::{
    list_devices, Context, ContextOptions, DeviceFeatures, DeviceInfo, Faults,
    DEFAULT_SUBMISSION_LIMIT,
};
pub use error::{Error, Memory, Result, TimeLimit};
pub use pipeline::{
    ComputePipeline, DescriptorSet, KernelCode, PipelineCache, PipelineLayout, Specialization,
    TEXEL_BUFFER_BYTES,
};
pub use spirv::DescriptorKind;
pub use swapchain::{Acquired, ByteOrder, Presented, Surface, Swapchain, TEXEL_BYTES};
pub use timestamps::TimestampPool;

pub use ash::vk;
pub use gpu_allocator::MemoryLocation;
