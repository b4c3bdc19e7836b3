//! A window's surface and the swapchain that presents to it, on the context's one queue.
//!
//! The swapchain's images are filled by a transfer from a buffer that compute work wrote
//! in the image's own byte order, so no format needs to be a storage format and nothing
//! passes through the host. One frame is in flight at a time: every submission is waited
//! on, so the one acquire semaphore is free again when the next image is acquired, and each
//! image has its own "ready to present" semaphore, free again once that image is acquired
//! again (the presentation engine may hold it until then).

use std::cell::Cell;
use std::ffi::CStr;
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::commands::{Access, Recorder};
use super::context::{Context, Shared};
use super::error::check;
use super::error::{Error, Result, TimeLimit};
use super::Buffer;

/// The order of a swapchain texel's four bytes in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    Rgba,
    Bgra,
}

/// The formats a swapchain may take, best first, with their byte order. Each is 8 bits a
/// channel; the UNORM ones show the bytes as they are, like a PNG viewer, and the sRGB ones
/// do too, since bytes copied into an image are not converted.
const FORMATS: [(vk::Format, ByteOrder); 4] = [
    (vk::Format::B8G8R8A8_UNORM, ByteOrder::Bgra),
    (vk::Format::R8G8B8A8_UNORM, ByteOrder::Rgba),
    (vk::Format::B8G8R8A8_SRGB, ByteOrder::Bgra),
    (vk::Format::R8G8B8A8_SRGB, ByteOrder::Rgba),
];

/// Bytes of one swapchain texel.
pub const TEXEL_BYTES: u64 = 4;

/// A window system's surface on the context's instance.
pub struct Surface {
    shared: Arc<Shared>,
    loader: ash::khr::surface::Instance,
    raw: vk::SurfaceKHR,
}

impl Surface {
    /// The instance extensions a surface on `display` needs (`ContextOptions::
    /// surface_extensions`).
    pub fn required_extensions(display: RawDisplayHandle) -> Result<Vec<&'static CStr>> {
        let names =
            ash_window::enumerate_required_extensions(display).map_err(|result| Error::Call {
                doing: "finding the extensions a window surface needs".into(),
                result,
            })?;
        // SAFETY: ash-window returns pointers to its own static, NUL-terminated names.
        Ok(names
            .iter()
            .map(|&p| unsafe { CStr::from_ptr(p) })
            .collect())
    }

    /// The surface of `window` on `display`, checked to be one the context's queue can
    /// present to.
    ///
    /// # Safety
    /// The handles must be valid, and the window must outlive the surface.
    pub unsafe fn new(
        ctx: &Context,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> Result<Surface> {
        let shared = ctx.shared.clone();
        // SAFETY: the caller vouches for the handles; the instance was made with the
        // extensions `required_extensions` names (Context::new checks they were enabled).
        let raw = check(
            unsafe {
                ash_window::create_surface(&shared.entry, &shared.instance, display, window, None)
            },
            "creating the window's surface",
        )?;
        let loader = ash::khr::surface::Instance::new(&shared.entry, &shared.instance);
        let surface = Surface {
            shared,
            loader,
            raw,
        };
        // SAFETY: a plain query of this instance's physical device and surface.
        let supported = check(
            unsafe {
                surface.loader.get_physical_device_surface_support(
                    surface.shared.physical,
                    ctx.queue_family,
                    surface.raw,
                )
            },
            "asking whether the device can present to the window",
        )?;
        if !supported {
            return Err(Error::Refused(format!(
                "{} cannot present to this window from its compute queue; choose another \
                 device with --device",
                ctx.info.name
            )));
        }
        Ok(surface)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: swapchains made from the surface hold an Arc to it, so none is left.
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

/// What acquiring an image gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acquired {
    /// The image to fill and present; `suboptimal`: it still presents, but the swapchain
    /// should be made again for the surface as it now is.
    Image { index: u32, suboptimal: bool },
    /// The surface changed (a resize): make the swapchain again before presenting.
    OutOfDate,
}

/// What presenting an image gave.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Presented {
    Done,
    /// Presented, or not, but the swapchain should be made again.
    Stale,
    /// The present failed (the message says how); the swapchain must be made again, and
    /// the frame shown anew.
    Failed(String),
}

/// A swapchain with its images, and the semaphores that order them with the queue.
pub struct Swapchain {
    shared: Arc<Shared>,
    _surface: Arc<Surface>,
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    pub format: vk::Format,
    pub byte_order: ByteOrder,
    pub extent: (u32, u32),
    pub present_mode: vk::PresentModeKHR,
    /// Whether images can be read back (TRANSFER_SRC usage), for screenshots.
    pub readable: bool,
    /// Signalled when the acquired image may be written.
    acquire: vk::Semaphore,
    /// An image was acquired and no submission has waited on `acquire` since.
    acquire_signalled: Cell<bool>,
    /// One per image: signalled when the image's contents are written.
    ready: Vec<vk::Semaphore>,
    /// The swapchain can serve no more frames and must be made again; every acquire
    /// answers `OutOfDate`. Either a frame failed after its image was acquired (the image
    /// is still the program's and `acquire` is still signalled, which an acquire must not
    /// signal again), or a present failed (it may or may not have waited on its image's
    /// `ready`). A new swapchain gives the image back and brings new semaphores; this
    /// one's are destroyed with it once the queue is idle.
    broken: Cell<bool>,
    queue: vk::Queue,
}

impl Swapchain {
    /// A swapchain on `surface` for a window of `size` pixels (used where the surface
    /// leaves the size to the swapchain), replacing `old` if given. `None` when the surface
    /// has no area (a minimised window): there is nothing to present to until it has.
    ///
    /// FIFO presentation: it never tears, every driver has it, and since a frame is drawn
    /// only when something changed, it costs no busy loop.
    pub fn new(
        ctx: &Context,
        surface: &Arc<Surface>,
        size: (u32, u32),
        old: Option<Swapchain>,
    ) -> Result<Option<Swapchain>> {
        let pd = ctx.shared.physical;
        let s = surface.raw;
        let l = &surface.loader;
        // SAFETY: plain queries of this instance's physical device and surface.
        let (caps, formats) = unsafe {
            (
                check(
                    l.get_physical_device_surface_capabilities(pd, s),
                    "reading the surface's capabilities",
                )?,
                check(
                    l.get_physical_device_surface_formats(pd, s),
                    "listing the surface's formats",
                )?,
            )
        };
        let extent = image_extent(&caps, size);
        // The old swapchain goes once the new one exists (or the window has no area).
        let old_raw = old.as_ref().map_or(vk::SwapchainKHR::null(), |o| o.raw);
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let (format, byte_order) = image_format(&formats)?;
        let (usage, readable) = image_usage(&caps)?;
        let info = create_info(s, &caps, (format, extent, usage), old_raw);
        let loader = ash::khr::swapchain::Device::new(&ctx.shared.instance, &ctx.shared.device);
        // SAFETY: valid create info; the old swapchain (if any) is retired by this call
        // and destroyed below, after the device is idle.
        let raw = check(
            unsafe { loader.create_swapchain(&info, None) },
            "creating the swapchain",
        )?;
        drop(old);
        let mut chain = Swapchain {
            shared: ctx.shared.clone(),
            _surface: surface.clone(),
            loader,
            raw,
            images: Vec::new(),
            format,
            byte_order,
            extent: (extent.width, extent.height),
            present_mode: vk::PresentModeKHR::FIFO,
            readable,
            acquire: vk::Semaphore::null(),
            acquire_signalled: Cell::new(false),
            ready: Vec::new(),
            broken: Cell::new(false),
            queue: ctx.queue,
        };
        chain.make_images_and_semaphores()?;
        Ok(Some(chain))
    }

    /// Lists the new swapchain's images and makes its semaphores: one to acquire with, one
    /// per image to present it when it is ready.
    fn make_images_and_semaphores(&mut self) -> Result<()> {
        // SAFETY: plain calls on the new swapchain and device; what is made is destroyed
        // by the swapchain's drop if a later step fails.
        unsafe {
            self.images = check(
                self.loader.get_swapchain_images(self.raw),
                "listing the swapchain's images",
            )?;
            let d = &self.shared.device;
            let info = vk::SemaphoreCreateInfo::default();
            self.acquire = check(d.create_semaphore(&info, None), "creating a semaphore")?;
            for _ in 0..self.images.len() {
                let s = check(d.create_semaphore(&info, None), "creating a semaphore")?;
                self.ready.push(s);
            }
        }
        Ok(())
    }

    /// Bytes of a buffer that holds one whole image.
    pub fn image_bytes(&self) -> u64 {
        u64::from(self.extent.0) * u64::from(self.extent.1) * TEXEL_BYTES
    }

    /// The next image to fill. Waits (on the host) until one is free, at most as long as
    /// a submission may take.
    pub fn acquire(&self) -> Result<Acquired> {
        if self.acquire_signalled.get() {
            // The last acquired image never reached a submission.
            self.broken.set(true);
        }
        if self.broken.get() {
            return Ok(Acquired::OutOfDate);
        }
        let limit = self.shared.submission_limit;
        let timeout = u64::try_from(limit.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the acquire semaphore is unsignalled: the submission that waited on it
        // last has completed (every submission is waited on).
        let result = unsafe {
            self.loader
                .acquire_next_image(self.raw, timeout, self.acquire, vk::Fence::null())
        };
        match result {
            Ok((index, suboptimal)) => {
                self.acquire_signalled.set(true);
                Ok(Acquired::Image { index, suboptimal })
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => Err(Error::Timeout {
                doing: "waiting for a swapchain image".into(),
                limit: TimeLimit::Submission {
                    seconds: limit.as_secs_f64(),
                },
            }),
            Err(e) => check(Err(e), "acquiring a swapchain image"),
        }
    }

    /// Records into `recorder` the copy of `texels` (`image_bytes` of them, in the image's
    /// byte order, written by work before this that did `written_by`) into image `index`,
    /// and then, with `keep`, the copy of the image into `keep` for the host to read. The
    /// image ends ready to present.
    pub fn record_fill(
        &self,
        recorder: &mut Recorder,
        index: u32,
        texels: &Arc<Buffer>,
        written_by: Access,
        keep: Option<&Arc<Buffer>>,
    ) -> Result<()> {
        let bytes = self.image_bytes();
        texels.check_range(0, bytes)?;
        if let Some(k) = keep {
            if !self.readable {
                return Err(Error::Refused(
                    "the window's images cannot be read back (no TRANSFER_SRC usage)".into(),
                ));
            }
            k.check_range(0, bytes)?;
        }
        let image = *self
            .images
            .get(index as usize)
            .ok_or_else(|| Error::Refused(format!("no swapchain image {index}")))?;
        recorder.barrier(written_by, Access::TRANSFER_READ)?;
        let (device, cmd) = recorder.recording("a swapchain copy")?;
        let commands = ImageCommands {
            device,
            cmd,
            image,
            extent: self.extent,
        };
        let transfer = vk::PipelineStageFlags::TRANSFER;
        let written = (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::AccessFlags::TRANSFER_WRITE,
        );
        // The transition waits for the acquire semaphore, which the submission waits on at
        // the transfer stage; the old contents are not needed.
        let undefined = (vk::ImageLayout::UNDEFINED, vk::AccessFlags::empty());
        commands.transition((transfer, undefined), (transfer, written));
        commands.copy_in(texels);
        let mut last = written;
        if let Some(k) = keep {
            let readable = (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::AccessFlags::TRANSFER_READ,
            );
            commands.transition((transfer, last), (transfer, readable));
            commands.copy_out(k);
            // The transition to present only has to follow the read.
            last = (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::AccessFlags::empty(),
            );
        }
        // Presentation waits on the semaphore, which makes the writes visible to it.
        let present = (vk::ImageLayout::PRESENT_SRC_KHR, vk::AccessFlags::empty());
        commands.transition(
            (transfer, last),
            (vk::PipelineStageFlags::BOTTOM_OF_PIPE, present),
        );
        recorder.hold_buffer(texels);
        if let Some(k) = keep {
            recorder.hold_buffer(k);
        }
        Ok(())
    }

    /// Submits `recorder`'s recording (which filled image `index`), waits for it, and
    /// presents the image. A present that fails is `Presented::Failed`, and the swapchain
    /// answers the next acquire with `OutOfDate`, so that the caller makes a new one.
    pub fn submit_and_present(&self, recorder: &mut Recorder, index: u32) -> Result<Presented> {
        let ready = *self
            .ready
            .get(index as usize)
            .ok_or_else(|| Error::Refused(format!("no swapchain image {index}")))?;
        recorder.submit_with_semaphores(
            &[(self.acquire, vk::PipelineStageFlags::TRANSFER)],
            &[ready],
        )?;
        self.acquire_signalled.set(false);
        if self.shared.take_present_fault() {
            self.broken.set(true);
            return Ok(Presented::Failed(
                "presenting a frame: ERROR_OUT_OF_HOST_MEMORY (simulated: \
                 Faults::present_fails)"
                    .into(),
            ));
        }
        let swapchains = [self.raw];
        let indices = [index];
        let waits = [ready];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and filled by the submission that signals `ready`.
        match unsafe { self.loader.queue_present(self.queue, &info) } {
            Ok(false) => Ok(Presented::Done),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Presented::Stale),
            Err(vk::Result::ERROR_DEVICE_LOST) => {
                check(Err(vk::Result::ERROR_DEVICE_LOST), "presenting a frame")
            }
            Err(e) => {
                self.broken.set(true);
                Ok(Presented::Failed(format!("presenting a frame: {e}")))
            }
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        if self.shared.is_abandoned() {
            // A submission was given up on and may still run: waiting for the queue could
            // take as long as the limit just enforced (closing the window would hang), and
            // destroying would free what it uses. Left to the process's end, as the device
            // is (`Shared`'s drop).
            return;
        }
        // SAFETY: the queue is idle once the wait returns, so nothing uses the swapchain's
        // images or semaphores; presentation of its last image has been queued and the
        // queue's idleness covers the present's semaphore wait.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            for &s in &self.ready {
                d.destroy_semaphore(s, None);
            }
            if self.acquire != vk::Semaphore::null() {
                d.destroy_semaphore(self.acquire, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}

/// Commands on one swapchain image in a recording command buffer.
struct ImageCommands<'a> {
    device: &'a ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    extent: (u32, u32),
}

/// An image layout with the accesses made in it.
type ImageState = (vk::ImageLayout, vk::AccessFlags);

impl ImageCommands<'_> {
    const RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    };

    /// The whole image as a copy region of a tightly packed buffer.
    fn region(&self) -> vk::BufferImageCopy {
        let layers = vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        vk::BufferImageCopy::default()
            .image_subresource(layers)
            .image_extent(vk::Extent3D {
                width: self.extent.0,
                height: self.extent.1,
                depth: 1,
            })
    }

    /// The image from one layout (after `from`'s stage and accesses) to another (before
    /// `to`'s).
    fn transition(
        &self,
        from: (vk::PipelineStageFlags, ImageState),
        to: (vk::PipelineStageFlags, ImageState),
    ) {
        let barrier = vk::ImageMemoryBarrier::default()
            .old_layout(from.1 .0)
            .src_access_mask(from.1 .1)
            .new_layout(to.1 .0)
            .dst_access_mask(to.1 .1)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.image)
            .subresource_range(Self::RANGE);
        // SAFETY: the command buffer is recording; the image belongs to a live swapchain.
        unsafe {
            self.device.cmd_pipeline_barrier(
                self.cmd,
                from.0,
                to.0,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[barrier],
            )
        }
    }

    /// The image's texels from `texels` (the image is in TRANSFER_DST_OPTIMAL, and the
    /// buffer holds a whole image: the caller checked both).
    fn copy_in(&self, texels: &Buffer) {
        // SAFETY: recording; layout and size as the caller checked.
        unsafe {
            self.device.cmd_copy_buffer_to_image(
                self.cmd,
                texels.raw,
                self.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[self.region()],
            )
        };
    }

    /// The image's texels into `keep` (the image is in TRANSFER_SRC_OPTIMAL), for the
    /// host to read.
    fn copy_out(&self, keep: &Buffer) {
        // SAFETY: as `copy_in`, the other way.
        unsafe {
            self.device.cmd_copy_image_to_buffer(
                self.cmd,
                self.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                keep.raw,
                &[self.region()],
            );
            let to_host = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            self.device.cmd_pipeline_barrier(
                self.cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[to_host],
                &[],
                &[],
            );
        }
    }
}

/// The swapchain of `surface` with `caps`: images of `format`, `extent` and `usage`, one
/// more than the fewest the surface takes, FIFO presentation, opaque where it can be;
/// `old` is the swapchain it replaces.
fn create_info(
    surface: vk::SurfaceKHR,
    caps: &vk::SurfaceCapabilitiesKHR,
    (format, extent, usage): (vk::Format, vk::Extent2D, vk::ImageUsageFlags),
    old: vk::SwapchainKHR,
) -> vk::SwapchainCreateInfoKHR<'static> {
    let mut count = caps.min_image_count + 1;
    if caps.max_image_count > 0 {
        count = count.min(caps.max_image_count);
    }
    let alpha = [
        vk::CompositeAlphaFlagsKHR::OPAQUE,
        vk::CompositeAlphaFlagsKHR::INHERIT,
        vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
        vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
    ]
    .into_iter()
    .find(|a| caps.supported_composite_alpha.contains(*a))
    .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
    vk::SwapchainCreateInfoKHR::default()
        .surface(surface)
        .min_image_count(count)
        .image_format(format)
        .image_color_space(vk::ColorSpaceKHR::SRGB_NONLINEAR)
        .image_extent(extent)
        .image_array_layers(1)
        .image_usage(usage)
        .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
        .pre_transform(caps.current_transform)
        .composite_alpha(alpha)
        .present_mode(vk::PresentModeKHR::FIFO)
        .clipped(true)
        .old_swapchain(old)
}

/// The images' size: the surface's, or the window's `size` within the surface's limits
/// where the surface leaves it to the swapchain.
fn image_extent(caps: &vk::SurfaceCapabilitiesKHR, size: (u32, u32)) -> vk::Extent2D {
    if caps.current_extent.width != u32::MAX {
        return caps.current_extent;
    }
    let (min, max) = (caps.min_image_extent, caps.max_image_extent);
    vk::Extent2D {
        width: size.0.clamp(min.width, max.width),
        height: size.1.clamp(min.height, max.height),
    }
}

/// The first of paprsek's formats the surface offers in sRGB, and its byte order.
fn image_format(formats: &[vk::SurfaceFormatKHR]) -> Result<(vk::Format, ByteOrder)> {
    FORMATS
        .iter()
        .copied()
        .find(|(f, _)| {
            formats
                .iter()
                .any(|sf| sf.format == *f && sf.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        })
        .ok_or_else(|| {
            Error::Refused(format!(
                "the window offers none of the 8-bit RGBA formats paprsek presents in \
                 (it offers {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            ))
        })
}

/// The images' usage: written by transfers (which the surface must allow), and read by
/// them where it allows that too (for screenshots); with whether they are readable.
fn image_usage(caps: &vk::SurfaceCapabilitiesKHR) -> Result<(vk::ImageUsageFlags, bool)> {
    let supported = caps.supported_usage_flags;
    if !supported.contains(vk::ImageUsageFlags::TRANSFER_DST) {
        return Err(Error::Refused(
            "the window's images cannot be written by a transfer (TRANSFER_DST usage)".into(),
        ));
    }
    let readable = supported.contains(vk::ImageUsageFlags::TRANSFER_SRC);
    let mut usage = vk::ImageUsageFlags::TRANSFER_DST;
    if readable {
        usage |= vk::ImageUsageFlags::TRANSFER_SRC;
    }
    Ok((usage, readable))
}
