//! A thin layer over ash and gpu-allocator: instance and device choice, buffers, compute
//! pipelines, command recording with explicit barriers, and timestamp queries. It knows
//! nothing of ray tracing.

mod buffer;
mod commands;
mod context;
mod pipeline;
mod timestamps;

pub use buffer::{Buffer, BufferDesc};
pub use commands::{Access, Recorder};
pub use context::{list_devices, Context, ContextOptions, DeviceInfo};
pub use pipeline::{ComputePipeline, DescriptorSet, PipelineLayout};
pub use timestamps::TimestampPool;

pub use ash::vk;
pub use gpu_allocator::MemoryLocation;

use crate::Error;

/// Wraps a failed Vulkan call with what was being done.
pub(crate) fn check<T>(result: Result<T, vk::Result>, doing: &str) -> crate::Result<T> {
    result.map_err(|result| Error::Vulkan {
        doing: doing.to_owned(),
        result,
    })
}
