//! Frames that go to a PNG, quantized on the device: each tile's last step is
//! glsl/output/to_rgb8.comp, which turns the tile frame buffer's floats into the PNG's 8-bit
//! RGB bytes, copied to their place in host-visible memory, so that 3 bytes a pixel cross
//! to the host instead of 12 and the host quantizes nothing. The kernel also counts the
//! frame's NaN and infinite values, so that such a frame is refused as a float image with
//! one is (`Error::NonFinite`).

use std::sync::Arc;

use super::GpuEngine;
use crate::gpu::kernels::kernel;
use crate::gpu::schedule::{Quantizer, TileOutput};
use crate::image::Rgb8Image;
use crate::vk::{
    vk, Buffer, ComputePipeline, Context, DescriptorKind, DescriptorSet, KernelCode,
    MemoryLocation, PipelineCache, PipelineLayout, Recorder,
};
use crate::{Error, Result};

const KERNEL: &str = "output/to_rgb8";

/// The kernel's pipeline, made on a frame's first use of it.
pub(super) struct Rgb8Kernel {
    layout: Arc<PipelineLayout>,
    pipeline: Arc<ComputePipeline>,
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
        Ok(Rgb8Kernel { layout, pipeline })
    }
}

/// A plan's buffers for the kernel: a tile's bytes on the device, the frame's bytes and the
/// non-finite count where the host reads them, and the set that binds the tile frame
/// buffer with the first and the count.
pub(super) struct Rgb8Buffers {
    tile_bytes: Arc<Buffer>,
    bytes: Arc<Buffer>,
    non_finite: Arc<Buffer>,
    set: Arc<DescriptorSet>,
}

impl Rgb8Buffers {
    /// Buffers for frames of `pixels` in tiles of up to `tile_pixels`, whose floats the
    /// schedule leaves in `tile_frame`.
    pub(super) fn new(
        engine: &GpuEngine,
        kernel: &Rgb8Kernel,
        tile_frame: &Arc<Buffer>,
        tile_pixels: u64,
        pixels: u64,
    ) -> Result<Rgb8Buffers> {
        let buffer = |name, size, usage, location| engine.buffer(name, size, usage, location);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let tile_bytes = buffer(
            "8-bit tile",
            4 * (3 * tile_pixels).div_ceil(4),
            storage | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let bytes = buffer(
            "8-bit frame",
            3 * pixels,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let non_finite = buffer(
            "non-finite count",
            4,
            storage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let set = DescriptorSet::new(
            &engine.ctx,
            &kernel.layout,
            &[(0, tile_frame), (1, &tile_bytes), (2, &non_finite)],
        )?;
        Ok(Rgb8Buffers {
            tile_bytes,
            bytes,
            non_finite,
            set,
        })
    }

    /// Zeroes the count, among the transfers before the frame's kernels.
    pub(super) fn zero_count(&self, recorder: &mut Recorder) -> Result<()> {
        Ok(recorder.fill(&self.non_finite, 0)?)
    }

    /// Where the frame's tiles put their pixels: through the kernel into these buffers.
    pub(super) fn tile_output<'a>(&'a self, kernel: &'a Rgb8Kernel) -> TileOutput<'a> {
        TileOutput::Rgb8(Quantizer {
            pipeline: &kernel.pipeline,
            set: &self.set,
            tile_bytes: &self.tile_bytes,
            bytes: &self.bytes,
        })
    }

    /// The bytes of the frame of `width` x `height`, once the GPU is done, and how many of
    /// its values were NaN or infinite.
    pub(super) fn read(&self, width: u32, height: u32) -> Result<(Rgb8Image, u64)> {
        let frame_bytes = 3 * width as usize * height as usize;
        let bytes = self.bytes.read()?[..frame_bytes].to_vec();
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
