//! Frames that go to a PNG, quantized on the device: the float frame's last step is
//! glsl/output/to_rgb8.comp, which writes the PNG's 8-bit RGB bytes straight into
//! host-visible memory, so that 3 bytes a pixel cross to the host instead of 12 and the host
//! quantizes nothing. The kernel also counts the frame's NaN and infinite values, so that
//! such a frame is refused as a float image with one is (`Error::NonFinite`).

use std::sync::Arc;

use crate::gpu::kernels::kernel;
use crate::image::Rgb8Image;
use crate::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, DescriptorKind, DescriptorSet,
    KernelCode, MemoryLocation, PipelineCache, PipelineLayout, Recorder,
};
use crate::{Error, Result};

const KERNEL: &str = "output/to_rgb8";

/// Workgroups along x of a dispatch, within every device's `maxComputeWorkGroupCount` (at
/// least 65 535); larger frames take rows of them along y.
const GROUPS_PER_ROW: u64 = 32_768;

/// The kernel's pipeline, made on a frame's first use of it.
pub(super) struct Rgb8Kernel {
    layout: Arc<PipelineLayout>,
    pipeline: Arc<ComputePipeline>,
    /// Invocations per workgroup, as the kernel declares; each writes one word, four
    /// channel values.
    group_width: u64,
}

impl Rgb8Kernel {
    pub(super) fn new(ctx: &Context, cache: &PipelineCache) -> Result<Rgb8Kernel> {
        let compiled = kernel(KERNEL, "")
            .ok_or_else(|| Error::Gpu(format!("kernel {KERNEL} was not built")))?;
        let layout = PipelineLayout::new(ctx, &[DescriptorKind::StorageBuffer; 3], 4)?;
        let pipeline = ComputePipeline::new(
            ctx,
            &layout,
            cache,
            KernelCode {
                name: compiled.name,
                spirv: compiled.spirv,
            },
            &[],
        )?;
        Ok(Rgb8Kernel {
            layout,
            pipeline,
            group_width: u64::from(compiled.workgroup_size[0]),
        })
    }
}

/// A frame size's buffers for the kernel: the bytes and the non-finite count, both where
/// the host reads them, and the set that binds them with the float frame.
pub(super) struct Rgb8Buffers {
    bytes: Arc<Buffer>,
    non_finite: Arc<Buffer>,
    set: Arc<DescriptorSet>,
    /// The frame's channel values, three a pixel.
    values: u32,
}

impl Rgb8Buffers {
    /// Buffers for frames of `pixels`, whose floats the schedule copies into `frame`.
    pub(super) fn new(
        ctx: &Context,
        kernel: &Rgb8Kernel,
        frame: &Arc<Buffer>,
        pixels: u64,
    ) -> Result<Rgb8Buffers> {
        let values = u32::try_from(3 * pixels)
            .map_err(|_| Error::Gpu(format!("{pixels} pixels are too many for one frame")))?;
        let buffer = |name: &str, size: u64, usage: vk::BufferUsageFlags| {
            Buffer::new(
                ctx,
                &BufferDesc {
                    name,
                    size,
                    usage: vk::BufferUsageFlags::STORAGE_BUFFER | usage,
                    location: MemoryLocation::GpuToCpu,
                },
            )
            .map(Arc::new)
        };
        let words = u64::from(values).div_ceil(4);
        let bytes = buffer("8-bit frame", 4 * words, vk::BufferUsageFlags::empty())?;
        let non_finite = buffer("non-finite count", 4, vk::BufferUsageFlags::TRANSFER_DST)?;
        let set = DescriptorSet::new(
            ctx,
            &kernel.layout,
            &[(0, frame), (1, &bytes), (2, &non_finite)],
        )?;
        Ok(Rgb8Buffers {
            bytes,
            non_finite,
            set,
            values,
        })
    }

    /// Records the kernel after the schedule's copies into the float frame, and leaves its
    /// results visible to the host.
    pub(super) fn record(&self, recorder: &mut Recorder, kernel: &Rgb8Kernel) -> Result<()> {
        recorder.fill(&self.non_finite, 0)?;
        // The frame's copies and the count's zeroing come before the kernel reads and adds.
        recorder.barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE)?;
        let groups = u64::from(self.values)
            .div_ceil(4)
            .div_ceil(kernel.group_width);
        let x = groups.min(GROUPS_PER_ROW);
        let y = groups.div_ceil(x.max(1));
        recorder.dispatch(
            &kernel.pipeline,
            &self.set,
            &self.values.to_ne_bytes(),
            [x as u32, y as u32, 1],
        )?;
        recorder.barrier(Access::COMPUTE_READ_WRITE, Access::HOST_READ)?;
        Ok(())
    }

    /// The frame's bytes, once the GPU is done, and how many of its values were NaN or
    /// infinite.
    pub(super) fn read(&self, width: u32, height: u32) -> Result<(Rgb8Image, u64)> {
        let bytes = self.bytes.read()?[..self.values as usize].to_vec();
        let count: &[u32] = bytemuck::try_cast_slice(&self.non_finite.read()?[..4])
            .map_err(|e| Error::Gpu(format!("reading the non-finite count: {e}")))?;
        Ok((
            Rgb8Image {
                width,
                height,
                bytes,
            },
            u64::from(count[0]),
        ))
    }
}
