//! Buffers whose memory comes from gpu-allocator, each allocation named.

use std::sync::atomic::Ordering;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::{AllocationError, MemoryLocation};

use super::context::{Context, Shared};
use super::error::check;
use super::error::{Error, Memory, Result};

/// What buffer to make.
#[derive(Debug, Clone, Copy)]
pub struct BufferDesc<'a> {
    /// Names the allocation in leak reports and errors.
    pub name: &'a str,
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    /// `GpuOnly` for device-local data, `CpuToGpu` for staging, `GpuToCpu` for readback.
    pub location: MemoryLocation,
}

/// A buffer and its memory; both are freed on drop.
pub struct Buffer {
    pub(super) shared: Arc<Shared>,
    pub(super) raw: vk::Buffer,
    allocation: Option<Allocation>,
    /// Bytes requested (Vulkan forbids empty buffers, so at least 16).
    pub size: u64,
    /// Bytes of memory it holds, counted against a forced budget.
    counted: u64,
    name: String,
    /// What it was made for: the recorder and descriptor sets refuse other uses.
    usage: vk::BufferUsageFlags,
}

/// Buffers the host reads back from this size up get memory of their own (a dedicated
/// allocation) rather than a place inside a block they share. Where in its memory a buffer
/// sits decides how fast the GPU copies into it: a frame's readback placed after a small
/// buffer in a shared block took an H100 about 0.08 ms longer to fill (5.9 MB) than one at
/// the start of its memory (docs/BENCHMARKS.md, "Kernels shaped for the device").
pub const DEDICATED_READBACK_FROM: u64 = 1 << 20;

/// Memory of `requirements` for the buffer `raw` that `desc` describes (`size` bytes), from
/// the context's allocator and counted against its forced budget; out of memory where the
/// budget or the allocator runs out, or where a simulated fault says so.
fn allocate(
    ctx: &Context,
    desc: &BufferDesc<'_>,
    raw: vk::Buffer,
    requirements: vk::MemoryRequirements,
    size: u64,
) -> Result<Allocation> {
    let shared = &ctx.shared;
    let memory = match desc.location {
        MemoryLocation::GpuOnly => Memory::Device,
        _ => Memory::HostVisible,
    };
    let out_of_memory = || Error::OutOfMemory {
        memory,
        doing: format!("allocating {size} bytes for `{}`", desc.name),
    };
    if shared.faults.out_of_device_memory && memory == Memory::Device {
        return Err(out_of_memory());
    }
    // A forced budget counts every buffer, as on a device of one heap.
    let before = shared
        .allocated
        .fetch_add(requirements.size, Ordering::SeqCst);
    let refund = || {
        shared
            .allocated
            .fetch_sub(requirements.size, Ordering::SeqCst)
    };
    if shared
        .forced_budget
        .is_some_and(|budget| before + requirements.size > budget)
    {
        refund();
        return Err(out_of_memory());
    }
    let Ok(mut allocator) = shared.allocator.lock() else {
        refund();
        return Err(Error::Refused("the allocator lock is poisoned".into()));
    };
    let allocation_scheme =
        if desc.location == MemoryLocation::GpuToCpu && size >= DEDICATED_READBACK_FROM {
            AllocationScheme::DedicatedBuffer(raw)
        } else {
            AllocationScheme::GpuAllocatorManaged
        };
    let allocated = allocator.allocate(&AllocationCreateDesc {
        name: desc.name,
        requirements,
        location: desc.location,
        linear: true,
        allocation_scheme,
    });
    allocated.map_err(|e| {
        refund();
        match e {
            AllocationError::OutOfMemory => out_of_memory(),
            e => Error::Refused(format!("allocating {size} bytes for `{}`: {e}", desc.name)),
        }
    })
}

/// The huge page size of x86-64 and arm64 Linux: the kernel backs a range advised with
/// `MADV_HUGEPAGE` with pages of this size where the range covers whole ones.
const HUGE_PAGE: usize = 2 << 20;

/// Asks the kernel to back the whole huge pages inside `allocation` with huge pages, where
/// the allocation is mapped host memory. On a CPU device (lavapipe) device memory is the
/// host's, taken from `malloc`, and a shader's first write to each 4 KiB page of a fresh
/// buffer is a page fault in the thread that runs it, the kernel finding and zeroing a
/// page: tens of thousands of them for buffers of a hundred megabytes (docs/gpu.md,
/// "Memory that is the host's"). Advice only: a kernel without transparent huge pages, or
/// memory it cannot back so, leaves the pages as they are, and so does any error.
fn advise_huge_pages(allocation: &Allocation) {
    #[cfg(target_os = "linux")]
    if let Some(start) = allocation.mapped_ptr() {
        let start = start.as_ptr() as usize;
        let end = start.saturating_add(usize::try_from(allocation.size()).unwrap_or(0));
        let first = start.next_multiple_of(HUGE_PAGE);
        let last = end - end % HUGE_PAGE;
        if last > first {
            // SAFETY: [first, last) lies inside a mapping the allocation holds, and
            // MADV_HUGEPAGE changes how pages are backed, never their contents.
            unsafe {
                libc::madvise(
                    first as *mut libc::c_void,
                    last - first,
                    libc::MADV_HUGEPAGE,
                );
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (allocation, HUGE_PAGE);
}

impl Buffer {
    pub fn new(ctx: &Context, desc: &BufferDesc<'_>) -> Result<Buffer> {
        let device = ctx.device();
        let size = desc.size.max(16);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info on a live device.
        let raw = check(unsafe { device.create_buffer(&info, None) }, desc.name)?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = match allocate(ctx, desc, raw, requirements, size) {
            Ok(allocation) => allocation,
            Err(e) => {
                // SAFETY: the buffer has no memory bound and is not in use.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        if ctx.info.is_cpu() {
            advise_huge_pages(&allocation);
        }
        let buffer = Buffer {
            shared: ctx.shared.clone(),
            raw,
            allocation: Some(allocation),
            size,
            counted: requirements.size,
            name: desc.name.to_owned(),
            usage: desc.usage,
        };
        let memory = buffer.allocation.as_ref().expect("just set");
        // SAFETY: the allocation meets the buffer's requirements and is unbound.
        check(
            unsafe { device.bind_buffer_memory(raw, memory.memory(), memory.offset()) },
            desc.name,
        )?;
        Ok(buffer)
    }

    /// An error unless `offset .. offset + size` lies inside the buffer.
    pub fn check_range(&self, offset: u64, size: u64) -> Result<()> {
        match offset.checked_add(size) {
            Some(end) if end <= self.size => Ok(()),
            _ => Err(Error::Refused(format!(
                "bytes {offset} + {size} are outside `{}` ({} bytes)",
                self.name, self.size
            ))),
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the buffer's bytes begin in the device memory that holds them, and whether
    /// that memory is the buffer's own (a dedicated allocation).
    pub fn placement(&self) -> (u64, bool) {
        self.allocation
            .as_ref()
            .map_or((0, false), |a| (a.offset(), a.is_dedicated()))
    }

    /// An error unless the buffer was made with `usage` (`what` says for what).
    pub fn check_usage(&self, usage: vk::BufferUsageFlags, what: &str) -> Result<()> {
        if self.usage.contains(usage) {
            Ok(())
        } else {
            Err(Error::Refused(format!(
                "`{}` is used as {what}, but was made without {usage:?}",
                self.name
            )))
        }
    }

    /// Copies `data` to the start of a host-visible buffer. Takes `&mut`: a buffer shared
    /// with a recording or a descriptor set (behind an `Arc`) cannot be written while the
    /// GPU may read it.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let name = self.name.clone();
        let mapped = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::Refused(format!("`{name}` is not host-visible")))?;
        if bytes.len() > mapped.len() {
            return Err(Error::Refused(format!(
                "{} bytes do not fit `{name}` ({} bytes)",
                bytes.len(),
                mapped.len()
            )));
        }
        mapped[..bytes.len()].copy_from_slice(bytes);
        Ok(())
    }

    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
            .ok_or_else(|| Error::Refused(format!("`{}` is not host-visible", self.name)))
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        self.shared
            .allocated
            .fetch_sub(self.counted, Ordering::SeqCst);
        if let Some(allocation) = self.allocation.take() {
            if let Ok(mut allocator) = self.shared.allocator.lock() {
                let _ = allocator.free(allocation);
            }
        }
        // SAFETY: the owner waited for the GPU work that used this buffer to finish.
        unsafe { self.shared.device.destroy_buffer(self.raw, None) };
    }
}
