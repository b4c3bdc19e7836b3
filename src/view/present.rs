//! Putting frames on a window: the swapchain on the renderer's own device, the kernel that
//! turns a frame left on the device into swapchain texels (glsl/view/to_swapchain.comp),
//! and the transfer into the acquired image. The pixels never pass through the host; with
//! screenshots on, each presented image is also copied back, so that the last one can be
//! written out as it was shown.

use std::sync::Arc;

use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use crate::gpu::kernels::kernel;
use crate::gpu::layout::shader_struct;
use crate::gpu::DeviceFrame;
use crate::image::Image;
use crate::vk::spirv::ShaderStruct;
use crate::vk::{
    vk, Access, Acquired, Buffer, BufferDesc, ByteOrder, ComputePipeline, Context, DescriptorKind,
    DescriptorSet, KernelCode, MemoryLocation, PipelineCache, PipelineLayout, Presented, Recorder,
    Surface, Swapchain,
};
use crate::{Error, Result};

const KERNEL: &str = "view/to_swapchain";

shader_struct! {
    /// The kernel's push constants (`Present` in the GLSL).
    pub struct PresentParams as "Present" {
        pub width: u32,
        pub height: u32,
        pub bgra: u32,
        pub unused: u32,
    }
}

/// Threads per workgroup along x, as the kernel declares.
const GROUP_WIDTH: u32 = 64;

/// What a call to `present` did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    Presented,
    /// The window has no area (minimised) or its swapchain was out of date: nothing was
    /// shown; the swapchain is made again for the next try.
    Skipped,
    /// The present failed (the message says how): nothing was shown, and the swapchain is
    /// made again for the next try.
    Failed(String),
}

/// A window's surface and swapchain, and what fills its images.
pub struct Presenter {
    // Declared in drop order: the recorder waits for its last submission first.
    recorder: Recorder,
    swapchain: Option<Swapchain>,
    surface: Arc<Surface>,
    layout: Arc<PipelineLayout>,
    pipeline: Arc<ComputePipeline>,
    texels: Option<Arc<Buffer>>,
    /// The last presented image, read back (with screenshots on).
    kept: Option<Arc<Buffer>>,
    kept_extent: Option<(u32, u32, ByteOrder)>,
    keep: bool,
    /// The swapchain must be made again before the next present.
    stale: bool,
    size: (u32, u32),
}

impl Presenter {
    /// A presenter for `window` on `display` sized `size`, on `ctx`, which was opened with
    /// `Surface::required_extensions(display)`. With `keep`, every presented image is read
    /// back for `last_presented`.
    ///
    /// # Safety
    /// The handles must be valid, and the window must outlive the presenter.
    pub unsafe fn new(
        ctx: &Context,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        size: (u32, u32),
        keep: bool,
    ) -> Result<Presenter> {
        // SAFETY: passed on from the caller.
        let surface = Arc::new(unsafe { Surface::new(ctx, display, window)? });
        let compiled = kernel(KERNEL, "")
            .ok_or_else(|| Error::Gpu(format!("kernel {KERNEL} was not built")))?;
        let layout = PipelineLayout::new(
            ctx,
            &[DescriptorKind::StorageBuffer, DescriptorKind::StorageBuffer],
            PresentParams::LAYOUT.size,
        )?;
        let cache = PipelineCache::new(ctx)?;
        let pipeline = ComputePipeline::new(
            ctx,
            &layout,
            &cache,
            KernelCode {
                name: compiled.name,
                spirv: compiled.spirv,
            },
            &[],
        )?;
        let swapchain = Swapchain::new(ctx, &surface, size, None)?;
        Ok(Presenter {
            recorder: Recorder::new(ctx)?,
            swapchain,
            surface,
            layout,
            pipeline,
            texels: None,
            kept: None,
            kept_extent: None,
            keep,
            stale: false,
            size,
        })
    }

    /// The window is now `size` pixels: the swapchain is made again before the next
    /// present.
    pub fn resize(&mut self, size: (u32, u32)) {
        if size != self.size {
            self.size = size;
            self.stale = true;
        }
    }

    /// The size frames should be rendered at: the swapchain's, which may differ from the
    /// window's where the surface decides; `None` while the window has no area.
    pub fn frame_size(&mut self, ctx: &Context) -> Result<Option<(u32, u32)>> {
        self.refresh(ctx)?;
        Ok(self.swapchain.as_ref().map(|s| s.extent))
    }

    /// The swapchain's format and present mode, for the log.
    pub fn describe(&self) -> String {
        match &self.swapchain {
            Some(s) => format!("{:?}, {:?} present mode", s.format, s.present_mode),
            None => "no swapchain (the window has no area)".into(),
        }
    }

    fn refresh(&mut self, ctx: &Context) -> Result<()> {
        if self.stale || self.swapchain.is_none() {
            let old = self.swapchain.take();
            self.swapchain = Swapchain::new(ctx, &self.surface, self.size, old)?;
            self.stale = false;
        }
        Ok(())
    }

    fn buffer(
        ctx: &Context,
        name: &str,
        size: u64,
        location: MemoryLocation,
    ) -> Result<Arc<Buffer>> {
        let usage = match location {
            MemoryLocation::GpuToCpu => vk::BufferUsageFlags::TRANSFER_DST,
            _ => vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
        };
        Ok(Arc::new(Buffer::new(
            ctx,
            &BufferDesc {
                name,
                size,
                usage,
                location,
            },
        )?))
    }

    /// Shows `frame`, which must have the size `frame_size` gave: converted to texels,
    /// copied into the next image and presented. Waits until the GPU work is done (one
    /// frame is in flight at a time).
    pub fn present(&mut self, ctx: &Context, frame: &DeviceFrame) -> Result<Outcome> {
        self.refresh(ctx)?;
        let Some(chain) = &self.swapchain else {
            return Ok(Outcome::Skipped);
        };
        if chain.extent != (frame.width, frame.height) {
            // The surface changed size since the frame was asked for: render again.
            self.stale = true;
            return Ok(Outcome::Skipped);
        }
        let index = match chain.acquire()? {
            Acquired::Image { index, suboptimal } => {
                self.stale |= suboptimal;
                index
            }
            Acquired::OutOfDate => {
                self.stale = true;
                return Ok(Outcome::Skipped);
            }
        };
        let bytes = chain.image_bytes();
        if self.texels.as_ref().is_none_or(|t| t.size < bytes) {
            self.texels = Some(Self::buffer(
                ctx,
                "swapchain texels",
                bytes,
                MemoryLocation::GpuOnly,
            )?);
        }
        if self.keep && self.kept.as_ref().is_none_or(|k| k.size < bytes) {
            self.kept = Some(Self::buffer(
                ctx,
                "presented image readback",
                bytes,
                MemoryLocation::GpuToCpu,
            )?);
        }
        let texels = self.texels.clone().expect("made above");
        let set = DescriptorSet::new(ctx, &self.layout, &[(0, &frame.buffer), (1, &texels)])?;
        let params = PresentParams {
            width: frame.width,
            height: frame.height,
            bgra: u32::from(chain.byte_order == ByteOrder::Bgra),
            unused: 0,
        };
        let r = &mut self.recorder;
        r.begin()?;
        // The frame was written by the renderer's kernels and copies, on this queue.
        r.barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE)?;
        r.barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
        r.dispatch(
            &self.pipeline,
            &set,
            bytemuck::bytes_of(&params),
            [frame.width.div_ceil(GROUP_WIDTH), frame.height, 1],
        )?;
        let kept = if self.keep { self.kept.as_ref() } else { None };
        chain.record_fill(r, index, &texels, Access::COMPUTE_READ_WRITE, kept)?;
        let presented = chain.submit_and_present(r, index)?;
        if kept.is_some() {
            self.kept_extent = Some((frame.width, frame.height, chain.byte_order));
        }
        match presented {
            Presented::Done => {}
            Presented::Stale => self.stale = true,
            Presented::Failed(why) => {
                self.stale = true;
                return Ok(Outcome::Failed(why));
            }
        }
        let errors = ctx.take_validation_errors();
        if !errors.is_empty() {
            return Err(Error::Validation(errors));
        }
        Ok(Outcome::Presented)
    }

    /// The last image presented, as read back from the swapchain (with `keep` on).
    pub fn last_presented(&self) -> Result<Option<Image>> {
        let (Some(kept), Some((width, height, order))) = (&self.kept, self.kept_extent) else {
            return Ok(None);
        };
        let bytes = kept.read()?;
        let texels = width as usize * height as usize;
        let pixels = bytes
            .chunks_exact(4)
            .take(texels)
            .map(|t| {
                let (r, g, b) = match order {
                    ByteOrder::Rgba => (t[0], t[1], t[2]),
                    ByteOrder::Bgra => (t[2], t[1], t[0]),
                };
                [r, g, b].map(|c| f32::from(c) / 255.0)
            })
            .collect();
        Ok(Some(Image {
            width,
            height,
            pixels,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vk::spirv::reflect;

    #[test]
    fn the_present_kernel_lays_out_its_constants_as_the_host_does() {
        let k = kernel(KERNEL, "").expect("the present kernel is built");
        let r = reflect(k.spirv).unwrap();
        let push = r.push_constants.expect("push constants");
        let host = PresentParams::LAYOUT;
        assert_eq!(host.differences(&push), Vec::<String>::new());
        assert_eq!(push.name, host.glsl_name);
        assert_eq!(k.workgroup_size, [GROUP_WIDTH, 1, 1]);
        let kinds: Vec<_> = r.bindings.iter().map(|b| (b.binding, b.kind)).collect();
        assert_eq!(
            kinds,
            [
                (0, DescriptorKind::StorageBuffer),
                (1, DescriptorKind::StorageBuffer)
            ]
        );
    }
}
