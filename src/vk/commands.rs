//! Recording and submitting one command buffer, with barriers written as
//! "from (stage, access) to (stage, access)".

use std::sync::Arc;

use ash::vk;

use super::check;
use super::context::{Context, Shared};
use super::{Buffer, ComputePipeline, DescriptorSet, PipelineLayout};
use crate::Result;

/// One side of a memory dependency: which stage, doing which access.
#[derive(Debug, Clone, Copy)]
pub struct Access {
    pub stage: vk::PipelineStageFlags,
    pub access: vk::AccessFlags,
}

impl Access {
    pub const COMPUTE_READ_WRITE: Access = Access {
        stage: vk::PipelineStageFlags::COMPUTE_SHADER,
        access: vk::AccessFlags::from_raw(
            vk::AccessFlags::SHADER_READ.as_raw() | vk::AccessFlags::SHADER_WRITE.as_raw(),
        ),
    };
    pub const TRANSFER_READ: Access = Access {
        stage: vk::PipelineStageFlags::TRANSFER,
        access: vk::AccessFlags::TRANSFER_READ,
    };
    pub const TRANSFER_WRITE: Access = Access {
        stage: vk::PipelineStageFlags::TRANSFER,
        access: vk::AccessFlags::TRANSFER_WRITE,
    };
    pub const HOST_READ: Access = Access {
        stage: vk::PipelineStageFlags::HOST,
        access: vk::AccessFlags::HOST_READ,
    };
}

/// A command pool with one primary command buffer and a fence to wait on it.
pub struct Recorder {
    shared: Arc<Shared>,
    pool: vk::CommandPool,
    pub raw: vk::CommandBuffer,
    fence: vk::Fence,
    queue: vk::Queue,
}

impl Recorder {
    pub fn new(ctx: &Context) -> Result<Self> {
        let device = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos on a live device; on failure what exists is destroyed.
        unsafe {
            let pool = check(
                device.create_command_pool(&info, None),
                "creating a command pool",
            )?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let raw = match device.allocate_command_buffers(&alloc) {
                Ok(buffers) => buffers[0],
                Err(result) => {
                    device.destroy_command_pool(pool, None);
                    return check(Err(result), "allocating a command buffer");
                }
            };
            let fence = match device.create_fence(&vk::FenceCreateInfo::default(), None) {
                Ok(f) => f,
                Err(result) => {
                    device.destroy_command_pool(pool, None);
                    return check(Err(result), "creating a fence");
                }
            };
            Ok(Recorder {
                shared: ctx.shared.clone(),
                pool,
                raw,
                fence,
                queue: ctx.queue,
            })
        }
    }

    fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// Starts a new recording (the previous one must have completed).
    pub fn begin(&mut self) -> Result<()> {
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is not pending (submit_and_wait waits for it).
        unsafe {
            check(
                self.device()
                    .reset_command_buffer(self.raw, vk::CommandBufferResetFlags::empty()),
                "resetting a command buffer",
            )?;
            check(
                self.device().begin_command_buffer(self.raw, &info),
                "beginning a command buffer",
            )
        }
    }

    /// Work after the barrier that does `to` waits for, and sees the writes of, the work
    /// before it that did `from`.
    pub fn barrier(&self, from: Access, to: Access) {
        let memory = vk::MemoryBarrier::default()
            .src_access_mask(from.access)
            .dst_access_mask(to.access);
        // SAFETY: the command buffer is recording.
        unsafe {
            self.device().cmd_pipeline_barrier(
                self.raw,
                from.stage,
                to.stage,
                vk::DependencyFlags::empty(),
                &[memory],
                &[],
                &[],
            )
        };
    }

    /// `groups` workgroups of `pipeline`, with `push` as its push constants.
    pub fn dispatch(
        &self,
        pipeline: &ComputePipeline,
        layout: &PipelineLayout,
        set: &DescriptorSet,
        push: &[u8],
        groups: u32,
    ) {
        // SAFETY: the command buffer is recording; pipeline, layout and set are live and
        // made for each other.
        unsafe {
            let d = self.device();
            d.cmd_bind_pipeline(self.raw, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
            d.cmd_bind_descriptor_sets(
                self.raw,
                vk::PipelineBindPoint::COMPUTE,
                layout.raw,
                0,
                &[set.raw],
                &[],
            );
            d.cmd_push_constants(self.raw, layout.raw, vk::ShaderStageFlags::COMPUTE, 0, push);
            d.cmd_dispatch(self.raw, groups, 1, 1);
        }
    }

    /// Copies `size` bytes from `src` at `src_offset` to `dst` at `dst_offset`.
    pub fn copy(&self, src: &Buffer, src_offset: u64, dst: &Buffer, dst_offset: u64, size: u64) {
        let region = vk::BufferCopy {
            src_offset,
            dst_offset,
            size,
        };
        // SAFETY: the command buffer is recording; both buffers are live and large enough.
        unsafe {
            self.device()
                .cmd_copy_buffer(self.raw, src.raw, dst.raw, &[region])
        };
    }

    /// Fills the whole of `buffer` with the 32-bit `value`.
    pub fn fill(&self, buffer: &Buffer, value: u32) {
        // SAFETY: the command buffer is recording; the buffer is live and TRANSFER_DST.
        unsafe {
            self.device()
                .cmd_fill_buffer(self.raw, buffer.raw, 0, vk::WHOLE_SIZE, value)
        };
    }

    /// Ends the recording, submits it, and waits until the GPU has finished it.
    pub fn submit_and_wait(&mut self) -> Result<()> {
        let buffers = [self.raw];
        let submit = vk::SubmitInfo::default().command_buffers(&buffers);
        // SAFETY: the buffer was recorded by `begin` and the calls above; the fence is
        // unsignalled (it is reset after every wait).
        unsafe {
            let d = self.device();
            check(d.end_command_buffer(self.raw), "ending a command buffer")?;
            check(
                d.queue_submit(self.queue, &[submit], self.fence),
                "submitting GPU work",
            )?;
            check(
                d.wait_for_fences(&[self.fence], true, u64::MAX),
                "waiting for the GPU",
            )?;
            check(d.reset_fences(&[self.fence]), "resetting a fence")
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // SAFETY: submit_and_wait leaves nothing pending.
        unsafe {
            self.shared.device.destroy_fence(self.fence, None);
            self.shared.device.destroy_command_pool(self.pool, None);
        }
    }
}
