//! The GPU renderer as the library's users see it: an engine on one device and the
//! schedule it renders with.

use super::engine::GpuEngine;
use super::frame::{DeviceFrame, FrameOptions, FrameProfile};
use super::layout::Precision;
use super::prepared::PreparedScene;
use super::schedule::Schedule;
use super::schedules::{pick, schedule};
use crate::image::{Image, Rgb8Image};
use crate::render::{Rendered, Renderer};
use crate::scene::{RenderSettings, Scene};
use crate::vk::{ContextOptions, DeviceInfo};
use crate::Result;

/// A device with a schedule ready to run: prepare a scene once, render it many times.
pub struct GpuRenderer {
    engine: GpuEngine,
    /// `None`: `auto`, a schedule picked for each frame ([`pick`]).
    schedule: Option<Box<dyn Schedule>>,
    options: FrameOptions,
}

impl GpuRenderer {
    /// Opens the device, with the `auto` schedule.
    pub fn new(options: &ContextOptions) -> Result<Self> {
        Ok(GpuRenderer {
            engine: GpuEngine::new(options)?,
            schedule: None,
            options: FrameOptions {
                kernel_shape: super::environment::kernel_shape(),
                ..FrameOptions::default()
            },
        })
    }

    /// Renders with the schedule called `name` (see [`super::SCHEDULES`]; `auto` picks one
    /// for each frame).
    pub fn with_schedule(mut self, name: &str) -> Result<Self> {
        self.set_schedule(name)?;
        Ok(self)
    }

    /// Traces no ray whose float32 path weight is below `cutoff` (default
    /// `scene::DEFAULT_CUTOFF`; 0 traces every ray).
    pub fn with_cutoff(mut self, cutoff: f32) -> Self {
        self.options.cutoff = cutoff;
        self
    }

    /// Caps the bytes of one tile's buffers (default: the schedule's share of device
    /// memory), which makes frames split into more tiles.
    pub fn with_stack_budget(mut self, bytes: u64) -> Self {
        self.options.tile_budget = Some(bytes);
        self
    }

    /// Counts rays by kind (the default), or specializes the kernels without the counters.
    pub fn with_ray_counting(mut self, on: bool) -> Self {
        self.options.count_rays = on;
        self
    }

    /// Computes in `precision` (default float32); scenes are prepared at it.
    pub fn with_precision(mut self, precision: Precision) -> Self {
        self.options.precision = precision;
        self
    }

    /// Finds hits with `accel` (default the BVH); scenes are prepared with it.
    pub fn with_accel(mut self, accel: crate::bvh::Accel) -> Self {
        self.options.accel = accel;
        self
    }

    /// Traces `samples` per pixel (default 1, the pixel's centre; `scene::pixel_sample`).
    pub fn with_samples(mut self, samples: u32) -> Self {
        self.options.samples = samples;
        self
    }

    /// The frame options, to change between frames (a scene must be prepared at the
    /// precision it renders at).
    pub fn options_mut(&mut self) -> &mut FrameOptions {
        &mut self.options
    }

    /// Lets go of the pipelines and frame buffers kept for later frames
    /// (`GpuEngine::release_cached`).
    pub fn release_cached(&mut self) {
        self.engine.release_cached();
    }

    /// Pipelines made since the device opened: a frame whose kernels are all kept makes
    /// none.
    pub fn pipelines_made(&self) -> u64 {
        self.engine.pipelines_made()
    }

    /// Switches to the schedule called `name` (`auto` included) between frames.
    pub fn set_schedule(&mut self, name: &str) -> Result<()> {
        self.schedule = match name {
            "auto" => None,
            _ => Some(schedule(name)?),
        };
        Ok(())
    }

    /// Renders with the numerical methods `numerics` (default: robust).
    pub fn with_numerics(mut self, numerics: crate::scene::Numerics) -> Self {
        self.options.numerics = numerics;
        self
    }

    /// The schedule's name as chosen: `auto` or a schedule's own.
    pub fn schedule_name(&self) -> &'static str {
        self.schedule.as_ref().map_or("auto", |s| s.name())
    }

    /// The schedule a frame of `prepared` at `settings` runs with.
    pub fn schedule_for(
        &self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
    ) -> Result<Box<dyn Schedule>> {
        match &self.schedule {
            Some(s) => schedule(s.name()),
            None => {
                let frame = prepared.frame(
                    settings,
                    self.options.cutoff,
                    self.options.samples,
                    self.options.kernel_shape,
                );
                let device = self.engine.device();
                schedule(pick(
                    &frame,
                    device.subgroup_arithmetic,
                    self.engine.loop_cap().turns,
                ))
            }
        }
    }

    /// The schedule a frame of `prepared` at `settings` runs with, and its memory plan on
    /// this device: what `render` would do, without doing it.
    pub fn plan_for(
        &self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
    ) -> Result<(Box<dyn Schedule>, crate::gpu::FramePlan)> {
        let schedule = self.schedule_for(prepared, settings)?;
        let frame = prepared.frame(
            settings,
            self.options.cutoff,
            self.options.samples,
            self.options.kernel_shape,
        );
        let plan = schedule.plan(self.engine.device(), &frame, self.options.tile_budget)?;
        Ok((schedule, plan))
    }

    pub fn device(&self) -> &DeviceInfo {
        self.engine.device()
    }

    /// The open device (`GpuEngine::context`).
    pub fn context(&self) -> &crate::vk::Context {
        self.engine.context()
    }

    /// The frame options in force.
    pub fn options(&self) -> &FrameOptions {
        &self.options
    }

    /// One frame of a prepared scene, left in device memory (`GpuEngine::render_on_device`).
    pub fn render_on_device(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
    ) -> Result<(DeviceFrame, FrameProfile)> {
        let schedule = self.schedule_for(prepared, settings)?;
        self.engine
            .render_on_device(prepared, settings, schedule.as_ref(), self.options)
    }

    /// Reads a frame left on the device back to the host.
    pub fn download(&mut self, frame: &DeviceFrame) -> Result<Image> {
        self.engine.download(frame)
    }

    pub fn validation_enabled(&self) -> bool {
        self.engine.validation_enabled()
    }

    /// Uploads `scene` to the device once, at the renderer's precision, for any number of
    /// frames.
    pub fn prepare(&mut self, scene: &Scene) -> Result<PreparedScene> {
        let memory = self
            .options
            .scene_memory
            .or_else(super::environment::scene_memory);
        self.engine
            .prepare(scene, self.options.precision, self.options.accel, memory)
    }

    /// One frame of a prepared scene.
    pub fn render_prepared(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
    ) -> Result<(Image, FrameProfile)> {
        let schedule = self.schedule_for(prepared, settings)?;
        self.engine
            .render(prepared, settings, schedule.as_ref(), self.options, None)
    }

    /// As [`GpuRenderer::render_prepared`], telling `progress` (launches done, launches in
    /// all) about ten times a second while the GPU works.
    pub fn render_prepared_with_progress(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<(Image, FrameProfile)> {
        let schedule = self.schedule_for(prepared, settings)?;
        self.engine.render(
            prepared,
            settings,
            schedule.as_ref(),
            self.options,
            Some(progress),
        )
    }

    /// One frame of a prepared scene for a PNG: quantized to 8 bits on the device, the
    /// bytes `Image::to_rgb8` gives of the float frame (`GpuEngine::render_rgb8`).
    pub fn render_rgb8(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
    ) -> Result<(Rgb8Image, FrameProfile)> {
        let schedule = self.schedule_for(prepared, settings)?;
        self.engine
            .render_rgb8(prepared, settings, schedule.as_ref(), self.options, None)
    }

    /// As [`GpuRenderer::render_rgb8`], telling `progress` as
    /// [`GpuRenderer::render_prepared_with_progress`] does.
    pub fn render_rgb8_with_progress(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<(Rgb8Image, FrameProfile)> {
        let schedule = self.schedule_for(prepared, settings)?;
        self.engine.render_rgb8(
            prepared,
            settings,
            schedule.as_ref(),
            self.options,
            Some(progress),
        )
    }

    /// Prepares `scene` and renders one frame of it, with its profile.
    pub fn render_profiled(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
    ) -> Result<(Image, FrameProfile)> {
        settings.check()?;
        let prepared = self.prepare(scene)?;
        self.render_prepared(&prepared, settings)
    }
}

impl Renderer for GpuRenderer {
    fn describe(&self) -> String {
        let d = self.device();
        format!(
            "vulkan, {} schedule; device {} ({}), driver {} {}",
            self.schedule_name(),
            d.name,
            d.kind,
            d.driver_name,
            d.driver_info
        )
        .trim()
        .to_owned()
    }

    fn render(&mut self, scene: &Scene, settings: &RenderSettings) -> Result<Rendered> {
        let (image, profile) = self.render_profiled(scene, settings)?;
        Ok(Rendered {
            image,
            rays: profile.rays,
        })
    }
}
