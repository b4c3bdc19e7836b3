//! Recording and submitting one command buffer, with barriers written as
//! "from (stage, access) to (stage, access)". A recording holds a reference to every
//! buffer, pipeline, descriptor set and query pool it names until its submission has
//! completed, so safe code cannot free what the GPU is about to use.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use ash::vk;

use super::context::{Context, Shared, DEFAULT_SUBMISSION_LIMIT};
use super::error::check;
use super::error::{Error, Result, TimeLimit};
use super::{Buffer, ComputePipeline, DescriptorSet, TimestampPool};

/// One side of a memory dependency: which stage, doing which access.
#[derive(Debug, Clone, Copy)]
pub struct Access {
    pub stage: vk::PipelineStageFlags,
    pub access: vk::AccessFlags,
}

impl Access {
    /// Storage and uniform reads and storage writes of compute kernels.
    pub const COMPUTE_READ_WRITE: Access = Access {
        stage: vk::PipelineStageFlags::COMPUTE_SHADER,
        access: vk::AccessFlags::from_raw(
            vk::AccessFlags::SHADER_READ.as_raw()
                | vk::AccessFlags::SHADER_WRITE.as_raw()
                | vk::AccessFlags::UNIFORM_READ.as_raw(),
        ),
    };
    /// Dispatch arguments read by an indirect dispatch.
    pub const INDIRECT_READ: Access = Access {
        stage: vk::PipelineStageFlags::DRAW_INDIRECT,
        access: vk::AccessFlags::INDIRECT_COMMAND_READ,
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

/// Something a recording references and must keep alive until its submission completes.
pub(super) trait Resource {
    /// The device it was made on.
    fn shared(&self) -> &Arc<Shared>;
}
impl Resource for Buffer {
    fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }
}
impl Resource for ComputePipeline {
    fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }
}
impl Resource for DescriptorSet {
    fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }
}
impl Resource for TimestampPool {
    fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }
}

/// Recordings begun so far, in every recorder: a recording's number ties the timestamps
/// written in it to the reset recorded in it.
static RECORDINGS: AtomicU64 = AtomicU64::new(1);

/// Where the recorder is in its cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    /// Nothing recorded, or the last submission has completed.
    Idle,
    Recording,
    /// Submitted, and not known to have completed (a wait failed).
    Pending,
    /// Submitted and given up on at a time limit (the one given): the GPU may still be
    /// running it, so nothing it uses is ever destroyed (see `Shared::abandoned`).
    Abandoned(TimeLimit),
}

/// A command pool with one primary command buffer and a fence to wait on it.
pub struct Recorder {
    shared: Arc<Shared>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queue: vk::Queue,
    state: State,
    held: Vec<Arc<dyn Resource>>,
    /// The number of the open (or last) recording.
    recording: u64,
    /// `maxComputeWorkGroupCount`, which no dispatch may pass.
    max_groups: [u32; 3],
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
            let cmd = match device.allocate_command_buffers(&alloc) {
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
                cmd,
                fence,
                queue: ctx.queue,
                state: State::Idle,
                held: Vec::new(),
                recording: 0,
                max_groups: ctx.info.max_workgroup_count,
            })
        }
    }

    fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    fn hold(&mut self, resource: Arc<dyn Resource>) {
        // Frames reference the same few objects thousands of times: keep one of each.
        if !self.held.iter().any(|h| Arc::ptr_eq(h, &resource)) {
            self.held.push(resource);
        }
    }

    /// An error unless `resource` (`what`) was made on this recorder's device: a handle
    /// of another device is undefined behaviour in Vulkan.
    fn check_device(&self, resource: &dyn Resource, what: &str) -> Result<()> {
        if Arc::ptr_eq(resource.shared(), &self.shared) {
            Ok(())
        } else {
            Err(Error::Refused(format!(
                "{what} was made on another device than the recorder's"
            )))
        }
    }

    fn ensure_recording(&self, what: &str) -> Result<()> {
        if self.state == State::Recording {
            Ok(())
        } else {
            Err(Error::Refused(format!(
                "{what} outside a recording (call begin first)"
            )))
        }
    }

    /// Starts a new recording; the previous submission must have completed.
    pub fn begin(&mut self) -> Result<()> {
        match self.state {
            // Whatever comes after work given up on at a limit is past that limit too.
            State::Abandoned(limit) => {
                return Err(Error::Timeout {
                    doing: "starting GPU work after an abandoned submission".into(),
                    limit,
                })
            }
            State::Pending => {
                return Err(Error::Refused(
                    "the previous submission has not completed; it cannot be re-recorded".into(),
                ))
            }
            State::Recording => {
                return Err(Error::Refused("a recording is already open".into()));
            }
            State::Idle => {}
        }
        self.held.clear();
        self.recording = RECORDINGS.fetch_add(1, Ordering::Relaxed);
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is not pending (state Idle).
        unsafe {
            check(
                self.device()
                    .reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()),
                "resetting a command buffer",
            )?;
            check(
                self.device().begin_command_buffer(self.cmd, &info),
                "beginning a command buffer",
            )?;
        }
        self.state = State::Recording;
        Ok(())
    }

    /// Work after the barrier that does `to` waits for, and sees the writes of, all the
    /// work before it that did `from`.
    pub fn barrier(&mut self, from: Access, to: Access) -> Result<()> {
        self.ensure_recording("a barrier")?;
        let memory = vk::MemoryBarrier::default()
            .src_access_mask(from.access)
            .dst_access_mask(to.access);
        // SAFETY: the command buffer is recording.
        unsafe {
            self.device().cmd_pipeline_barrier(
                self.cmd,
                from.stage,
                to.stage,
                vk::DependencyFlags::empty(),
                &[memory],
                &[],
                &[],
            )
        };
        Ok(())
    }

    /// As [`Recorder::barrier`], for the bytes `offset .. offset + size` of `buffer` only.
    pub fn buffer_barrier(
        &mut self,
        buffer: &Arc<Buffer>,
        offset: u64,
        size: u64,
        from: Access,
        to: Access,
    ) -> Result<()> {
        self.ensure_recording("a barrier")?;
        self.check_device(&**buffer, &format!("`{}`", buffer.name()))?;
        buffer.check_range(offset, size)?;
        let range = vk::BufferMemoryBarrier::default()
            .src_access_mask(from.access)
            .dst_access_mask(to.access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(buffer.raw)
            .offset(offset)
            .size(size);
        // SAFETY: the command buffer is recording; the buffer is live (held below) and the
        // range lies inside it.
        unsafe {
            self.device().cmd_pipeline_barrier(
                self.cmd,
                from.stage,
                to.stage,
                vk::DependencyFlags::empty(),
                &[],
                &[range],
                &[],
            )
        };
        self.hold(buffer.clone());
        Ok(())
    }

    fn bind(
        &mut self,
        pipeline: &Arc<ComputePipeline>,
        set: &Arc<DescriptorSet>,
        push: &[u8],
    ) -> Result<()> {
        self.ensure_recording("a dispatch")?;
        self.check_device(&**pipeline, &format!("kernel {}", pipeline.name))?;
        self.check_device(
            &**set,
            &format!("the descriptor set of kernel {}", pipeline.name),
        )?;
        let layout = pipeline.layout();
        if !Arc::ptr_eq(layout, set.layout()) {
            return Err(Error::Refused(format!(
                "kernel {}: the descriptor set was made for another layout",
                pipeline.name
            )));
        }
        if push.len() as u32 != layout.push_bytes {
            return Err(Error::Refused(format!(
                "kernel {}: {} bytes of push constants, the layout takes {}",
                pipeline.name,
                push.len(),
                layout.push_bytes
            )));
        }
        // SAFETY: the command buffer is recording; pipeline, layout and set are live (held
        // below) and made for each other (checked above).
        unsafe {
            let d = self.device();
            d.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
            d.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                layout.raw,
                0,
                &[set.raw],
                &[],
            );
            if !push.is_empty() {
                d.cmd_push_constants(self.cmd, layout.raw, vk::ShaderStageFlags::COMPUTE, 0, push);
            }
        }
        self.hold(pipeline.clone());
        self.hold(set.clone());
        Ok(())
    }

    /// `groups` (x, y, z) workgroups of `pipeline` reading `set`, with `push` as its push
    /// constants.
    pub fn dispatch(
        &mut self,
        pipeline: &Arc<ComputePipeline>,
        set: &Arc<DescriptorSet>,
        push: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        if let Some(axis) = (0..3).find(|&i| groups[i] > self.max_groups[i]) {
            return Err(Error::Refused(format!(
                "kernel {}: {} workgroups along {}, more than the device's \
                 maxComputeWorkGroupCount of {}",
                pipeline.name,
                groups[axis],
                ["x", "y", "z"][axis],
                self.max_groups[axis]
            )));
        }
        self.bind(pipeline, set, push)?;
        // SAFETY: recording, with a compute pipeline bound just now.
        unsafe {
            self.device()
                .cmd_dispatch(self.cmd, groups[0], groups[1], groups[2])
        };
        Ok(())
    }

    /// As [`Recorder::dispatch`], with the group counts read by the GPU from three u32 in
    /// `arguments` at `offset` (written by earlier work: put an `INDIRECT_READ` barrier
    /// between).
    pub fn dispatch_indirect(
        &mut self,
        pipeline: &Arc<ComputePipeline>,
        set: &Arc<DescriptorSet>,
        push: &[u8],
        arguments: &Arc<Buffer>,
        offset: u64,
    ) -> Result<()> {
        self.ensure_recording("a dispatch")?;
        self.check_device(&**arguments, &format!("`{}`", arguments.name()))?;
        arguments.check_usage(vk::BufferUsageFlags::INDIRECT_BUFFER, "dispatch arguments")?;
        arguments.check_range(offset, 12)?;
        if offset % 4 != 0 {
            return Err(Error::Refused(format!(
                "indirect dispatch arguments at offset {offset}: not a multiple of 4"
            )));
        }
        self.bind(pipeline, set, push)?;
        // SAFETY: recording, pipeline bound; the arguments lie inside a live buffer.
        unsafe {
            self.device()
                .cmd_dispatch_indirect(self.cmd, arguments.raw, offset)
        };
        self.hold(arguments.clone());
        Ok(())
    }

    /// Copies `size` bytes from `src` at `src_offset` to `dst` at `dst_offset`.
    pub fn copy(
        &mut self,
        src: &Arc<Buffer>,
        src_offset: u64,
        dst: &Arc<Buffer>,
        dst_offset: u64,
        size: u64,
    ) -> Result<()> {
        self.ensure_recording("a copy")?;
        self.check_device(&**src, &format!("`{}`", src.name()))?;
        self.check_device(&**dst, &format!("`{}`", dst.name()))?;
        src.check_usage(vk::BufferUsageFlags::TRANSFER_SRC, "a copy's source")?;
        dst.check_usage(vk::BufferUsageFlags::TRANSFER_DST, "a copy's destination")?;
        src.check_range(src_offset, size)?;
        dst.check_range(dst_offset, size)?;
        let region = vk::BufferCopy {
            src_offset,
            dst_offset,
            size,
        };
        // SAFETY: the command buffer is recording; both buffers are live (held below) and
        // large enough (checked above).
        unsafe {
            self.device()
                .cmd_copy_buffer(self.cmd, src.raw, dst.raw, &[region])
        };
        self.hold(src.clone());
        self.hold(dst.clone());
        Ok(())
    }

    /// Writes `data` into `buffer` at `offset` from the command stream itself
    /// (`vkCmdUpdateBuffer`): the small per-frame constants, in order with the work around
    /// them and with no host-visible memory to race on. At most 65536 bytes, a multiple of 4.
    pub fn update(&mut self, buffer: &Arc<Buffer>, offset: u64, data: &[u8]) -> Result<()> {
        self.ensure_recording("a buffer update")?;
        self.check_device(&**buffer, &format!("`{}`", buffer.name()))?;
        buffer.check_usage(
            vk::BufferUsageFlags::TRANSFER_DST,
            "an update's destination",
        )?;
        buffer.check_range(offset, data.len() as u64)?;
        if data.len() > 65536 || data.len() % 4 != 0 || offset % 4 != 0 {
            return Err(Error::Refused(format!(
                "updating `{}` with {} bytes at {offset}: at most 65536, both multiples of 4",
                buffer.name(),
                data.len()
            )));
        }
        // SAFETY: recording; the range lies in a live buffer (held below).
        unsafe {
            self.device()
                .cmd_update_buffer(self.cmd, buffer.raw, offset, data)
        };
        self.hold(buffer.clone());
        Ok(())
    }

    /// Fills the whole of `buffer` with the 32-bit `value`.
    pub fn fill(&mut self, buffer: &Arc<Buffer>, value: u32) -> Result<()> {
        self.ensure_recording("a fill")?;
        self.check_device(&**buffer, &format!("`{}`", buffer.name()))?;
        buffer.check_usage(vk::BufferUsageFlags::TRANSFER_DST, "a fill's destination")?;
        // SAFETY: the command buffer is recording; the buffer is live (held below).
        unsafe {
            self.device()
                .cmd_fill_buffer(self.cmd, buffer.raw, 0, vk::WHOLE_SIZE, value)
        };
        self.hold(buffer.clone());
        Ok(())
    }

    /// Resets every query of `pool`; must come before the first timestamp in it.
    pub fn reset_timestamps(&mut self, pool: &Arc<TimestampPool>) -> Result<()> {
        self.ensure_recording("a timestamp reset")?;
        self.check_device(&**pool, "the timestamp pool")?;
        pool.record_reset(self.cmd, self.recording);
        self.hold(pool.clone());
        Ok(())
    }

    /// A timestamp taken once all earlier commands have reached `stage`; returns its index
    /// for [`TimestampPool::elapsed_ms`].
    pub fn timestamp(
        &mut self,
        pool: &Arc<TimestampPool>,
        stage: vk::PipelineStageFlags,
    ) -> Result<u32> {
        self.ensure_recording("a timestamp")?;
        self.check_device(&**pool, "the timestamp pool")?;
        let index = pool.record_write(self.cmd, stage, self.recording)?;
        self.hold(pool.clone());
        Ok(index)
    }

    /// Ends the recording, submits it, and waits until the GPU has finished it; then lets
    /// go of what it held.
    pub fn submit_and_wait(&mut self) -> Result<()> {
        self.submit_and_poll(std::time::Duration::MAX, || {})
    }

    /// As [`Recorder::submit_and_wait`], calling `poll` every `every` while the GPU works
    /// (to show progress).
    pub fn submit_and_poll(
        &mut self,
        every: std::time::Duration,
        poll: impl FnMut(),
    ) -> Result<()> {
        self.submit(&[], &[], every, poll)
    }

    /// As [`Recorder::submit_and_wait`], the work waiting at each stage given for its
    /// semaphore and signalling `signals` when done: how work is ordered with a swapchain's
    /// acquire and present, which the host does not wait on.
    pub(super) fn submit_with_semaphores(
        &mut self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> Result<()> {
        self.submit(waits, signals, std::time::Duration::MAX, || {})
    }

    fn submit(
        &mut self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
        every: std::time::Duration,
        mut poll: impl FnMut(),
    ) -> Result<()> {
        self.ensure_recording("a submission")?;
        let buffers = [self.cmd];
        let wait_semaphores: Vec<vk::Semaphore> = waits.iter().map(|w| w.0).collect();
        let wait_stages: Vec<vk::PipelineStageFlags> = waits.iter().map(|w| w.1).collect();
        let submit = vk::SubmitInfo::default()
            .command_buffers(&buffers)
            .wait_semaphores(&wait_semaphores)
            .wait_dst_stage_mask(&wait_stages)
            .signal_semaphores(signals);
        // SAFETY: the buffer was recorded by `begin` and the calls above; the fence is
        // unsignalled (it is reset after every wait).
        unsafe {
            let d = &self.shared.device;
            self.state = State::Idle;
            check(d.end_command_buffer(self.cmd), "ending a command buffer")?;
            let shared = &self.shared;
            // No new work is started once the deadline has passed.
            if let Some(deadline) = shared.deadline.filter(|d| d.passed()) {
                self.state = State::Idle;
                return Err(Error::Timeout {
                    doing: "starting GPU work".into(),
                    limit: TimeLimit::Deadline {
                        seconds: deadline.limit().as_secs_f64(),
                    },
                });
            }
            if shared.faults.out_of_host_memory {
                self.state = State::Idle;
                return check(
                    Err(vk::Result::ERROR_OUT_OF_HOST_MEMORY),
                    "submitting GPU work",
                );
            }
            check(
                d.queue_submit(self.queue, &[submit], self.fence),
                "submitting GPU work",
            )?;
            self.state = State::Pending;
            self.wait_for_fence(every, &mut poll)?;
            check(
                self.shared.device.reset_fences(&[self.fence]),
                "resetting a fence",
            )?;
        }
        self.state = State::Idle;
        self.held.clear();
        if self.shared.faults.device_lost {
            return check(Err(vk::Result::ERROR_DEVICE_LOST), "waiting for the GPU");
        }
        Ok(())
    }

    /// Waits for the submission's fence, calling `poll` every `every`, until the deadline
    /// of the whole command where there is one, else this submission's own limit: past
    /// it, the submission is abandoned.
    fn wait_for_fence(
        &mut self,
        every: std::time::Duration,
        poll: &mut impl FnMut(),
    ) -> Result<()> {
        let shared = &self.shared;
        let submitted = Instant::now();
        let (give_up_at, limit) = match shared.deadline {
            Some(deadline) => (
                deadline.at(),
                TimeLimit::Deadline {
                    seconds: deadline.limit().as_secs_f64(),
                },
            ),
            None => (
                submitted
                    .checked_add(shared.submission_limit)
                    .unwrap_or(submitted + DEFAULT_SUBMISSION_LIMIT),
                TimeLimit::Submission {
                    seconds: shared.submission_limit.as_secs_f64(),
                },
            ),
        };
        loop {
            // The work may be done already (a short one, or a driver that runs it inside
            // the submit call): look at the fence before the clock.
            let now = Instant::now();
            let slice = give_up_at.saturating_duration_since(now).min(every);
            let timeout = u64::try_from(slice.as_nanos()).unwrap_or(u64::MAX);
            // SAFETY: the fence belongs to this recorder and was just submitted with.
            match unsafe { shared.device.wait_for_fences(&[self.fence], true, timeout) } {
                Ok(()) => return Ok(()),
                Err(vk::Result::TIMEOUT) => poll(),
                Err(e) => return check(Err(e), "waiting for the GPU"),
            }
            if Instant::now() >= give_up_at {
                shared.abandon();
                self.state = State::Abandoned(limit);
                return Err(Error::Timeout {
                    doing: "waiting for the GPU".into(),
                    limit,
                });
            }
        }
    }

    /// The command buffer being recorded, for the recording helpers of this module's
    /// siblings (swapchain images); fails outside a recording.
    pub(super) fn recording(&mut self, what: &str) -> Result<(&ash::Device, vk::CommandBuffer)> {
        self.ensure_recording(what)?;
        Ok((&self.shared.device, self.cmd))
    }

    /// Keeps `buffer` alive until the submission completes.
    pub(super) fn hold_buffer(&mut self, buffer: &Arc<Buffer>) {
        self.hold(buffer.clone());
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if matches!(self.state, State::Abandoned(_)) {
            // The GPU may still be running the submission: keep its command buffer and
            // everything it uses alive until the process ends.
            std::mem::forget(std::mem::take(&mut self.held));
            return;
        }
        // SAFETY: a submission whose wait failed may still run: wait for the device before
        // freeing the pool; the resources it uses are freed after (`held` drops later).
        unsafe {
            if self.state == State::Pending {
                let _ = self.shared.device.device_wait_idle();
            }
            self.shared.device.destroy_fence(self.fence, None);
            self.shared.device.destroy_command_pool(self.pool, None);
        }
    }
}
