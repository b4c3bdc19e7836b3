//! A thin layer over ash and gpu-allocator: instance and device choice with optional
//! features, buffers, compute pipelines (specialized, cached, checked against their
//! reflected SPIR-V), command recording with explicit barriers that keeps alive what it
//! references, timestamp queries, SPIR-V reflection, and a window's surface and swapchain. It knows nothing of ray tracing,
//! and no raw Vulkan handle leaves it.

mod buffer;
mod commands;
mod context;
mod pipeline;
pub mod spirv;
mod swapchain;
mod timestamps;

pub use buffer::{Buffer, BufferDesc};
pub use commands::{Access, Recorder};
pub use context::{
    list_devices, Context, ContextOptions, DeviceFeatures, DeviceInfo, Faults,
    DEFAULT_SUBMISSION_LIMIT,
};
pub use pipeline::{
    ComputePipeline, DescriptorSet, KernelCode, PipelineCache, PipelineLayout, Specialization,
};
pub use spirv::DescriptorKind;
pub use swapchain::{Acquired, ByteOrder, Presented, Surface, Swapchain, TEXEL_BYTES};
pub use timestamps::TimestampPool;

pub use ash::vk;
pub use gpu_allocator::MemoryLocation;

use crate::{Error, Memory};

/// Wraps a failed Vulkan call with what was being done.
fn check<T>(result: Result<T, vk::Result>, doing: &str) -> crate::Result<T> {
    result.map_err(|result| failure(result, doing))
}

/// The error for a failed call: the failures a caller can act on (a lost device, no
/// memory) get their own kinds and advice; the rest name the call's result.
fn failure(result: vk::Result, doing: &str) -> Error {
    let doing = doing.to_owned();
    match result {
        vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { doing },
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => Error::OutOfMemory {
            memory: Memory::Device,
            doing,
        },
        vk::Result::ERROR_OUT_OF_HOST_MEMORY => Error::OutOfMemory {
            memory: Memory::Host,
            doing,
        },
        result => Error::Vulkan { doing, result },
    }
}
