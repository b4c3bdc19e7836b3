//! The GPU engine every schedule runs on: it opens the device, prepares scenes, keeps one
//! pipeline per kernel variant (through a pipeline cache) and the frame resources of
//! recent plans, and turns a schedule's recording into an image and a profile.
//!
//! ```text
//! Scene --prepare--> PreparedScene --+
//!                                    +--> Schedule::plan --> FramePlan
//! RenderSettings --------------------+         |
//!                               frame resources (reused per plan)
//!                                              |
//!                      Schedule::record --> Recording --> submit --> Image + FrameProfile
//! ```

mod pipelines;
mod resources;
mod rgb8;
mod run;

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use pipelines::Pipelines;
use resources::FrameResources;
use run::read_image;

use crate::bvh::Accel;
use crate::constants::{STATUS_LOOPS_CUT, STATUS_QUEUE_OVERFLOW};
use crate::gpu::environment::pipeline_cache_dir;
use crate::gpu::frame::{DeviceFrame, FrameOptions, FrameProfile};
use crate::gpu::layout::{
    Binding, Precision, SceneMemory, PIXEL_BYTES, SPEC_ACCEL_BVH, SPEC_COUNT_RAYS,
    SPEC_INTERSECT_ROBUST, SPEC_LIVE_GROUPS, SPEC_OFFSET_ROBUST, SPEC_OPAQUE_UNIFORMS,
    SPEC_REFLECTION, SPEC_REFRACTION, SPEC_SHADOWS, SPEC_SHADOWS_BESIDE_TRACE,
    SPEC_SHADOWS_SORTED_APART, SPEC_SMOOTH_NORMALS, SPEC_SPECULAR, SPEC_STACK_SIZE,
    SPEC_WALK_BY_STEPS,
};
use crate::gpu::loop_cap::{self, LoopCap};
use crate::gpu::pipeline_store;
use crate::gpu::prepared::PreparedScene;
use crate::gpu::schedule::{FramePlan, FrameSpec, Schedule};
use crate::image::{Image, Rgb8Image};
use crate::scene::{
    check_cutoff, check_samples, IntersectMethod, OffsetMethod, RenderSettings, Scene,
};
use crate::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, ContextOptions, DeviceInfo,
    MemoryLocation, PipelineCache, PipelineLayout, Recorder, Specialization,
};
use crate::{Error, Result};

static NEXT_CONTEXT: AtomicU64 = AtomicU64::new(1);

/// An open device with everything frames reuse.
pub struct GpuEngine {
    // Declared in drop order: the recorder waits for any pending work first.
    recorder: Recorder,
    frames: Vec<FrameResources>,
    pipelines: Pipelines,
    /// One pipeline layout per place of the scene's arrays (`SceneMemory`), in `ALL`'s
    /// order.
    layouts: [Arc<PipelineLayout>; 2],
    cache: PipelineCache,
    /// Where the cache is kept between processes (`gpu::pipeline_store`), the fingerprint
    /// of what was read from it: the file is written again only when its data changed.
    cache_file: Option<PathBuf>,
    cache_read: Option<u64>,
    /// The device's cap on loop turns, measured when the engine opens.
    loop_cap: LoopCap,
    /// The kernel that quantizes frames for a PNG, made on the first such frame.
    rgb8: Option<rgb8::Rgb8Kernel>,
    ctx: Context,
    id: u64,
}

impl GpuEngine {
    /// Opens the device, with float64 arithmetic enabled where it has it (for
    /// `Precision::F64`).
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let mut options = options.clone();
        options.where_present.float64 = true;
        let ctx = Context::new(&options)?;
        let push_bytes = std::mem::size_of::<super::layout::StepParams>() as u32;
        let layouts = [
            PipelineLayout::new(&ctx, &Binding::layout(SceneMemory::Storage), push_bytes)?,
            PipelineLayout::new(&ctx, &Binding::layout(SceneMemory::Uniform), push_bytes)?,
        ];
        let mut recorder = Recorder::new(&ctx)?;
        let loop_cap = loop_cap::measure(&ctx, &mut recorder)?;
        let cache_file = pipeline_cache_dir().map(|dir| pipeline_store::path_for(&dir, &ctx.info));
        let stored = cache_file.as_deref().and_then(pipeline_store::load);
        let cache = PipelineCache::with_data(&ctx, stored.as_deref().unwrap_or_default())?;
        let engine = GpuEngine {
            recorder,
            frames: Vec::new(),
            pipelines: Pipelines::default(),
            layouts,
            cache,
            cache_file,
            cache_read: stored.as_deref().map(pipeline_store::fingerprint),
            loop_cap,
            rgb8: None,
            ctx,
            id: NEXT_CONTEXT.fetch_add(1, Ordering::Relaxed),
        };
        engine.check_validation()?;
        Ok(engine)
    }

    pub fn device(&self) -> &DeviceInfo {
        &self.ctx.info
    }

    /// The open device, for work beside the frames that shares it (a window's swapchain).
    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// The device's cap on the loop turns of one invocation, measured by a probe kernel
    /// when the engine opened (`gpu::loop_cap`).
    pub fn loop_cap(&self) -> LoopCap {
        self.loop_cap
    }

    pub fn validation_enabled(&self) -> bool {
        self.ctx.validation_enabled()
    }

    fn check_validation(&self) -> Result<()> {
        let errors = self.ctx.take_validation_errors();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(Error::Validation(errors))
        }
    }

    /// Pipelines made since the engine opened (those found kept are not counted).
    pub fn pipelines_made(&self) -> u64 {
        self.pipelines.made
    }

    /// Lets go of every pipeline and frame buffer kept for later frames (they are made
    /// again when needed): between pieces of work that share none, on a driver whose
    /// pipelines are large.
    pub fn release_cached(&mut self) {
        self.pipelines.clear();
        self.frames.clear();
        self.rgb8 = None;
    }

    /// Uploads `scene` once, for any number of frames computed in `precision`, with its
    /// BVH built and uploaded when `accel` asks for one, and its arrays where `memory`
    /// asks (None: where this device reads them fastest, `SceneMemory::choose`).
    pub fn prepare(
        &mut self,
        scene: &Scene,
        precision: Precision,
        accel: Accel,
        memory: Option<SceneMemory>,
    ) -> Result<PreparedScene> {
        self.check_precision(precision)?;
        let prepared = PreparedScene::upload(
            &self.ctx,
            self.id,
            &mut self.recorder,
            scene,
            (precision, accel),
            memory,
        )?;
        self.check_validation()?;
        Ok(prepared)
    }

    /// Refuses a precision the device cannot compute in.
    fn check_precision(&self, precision: Precision) -> Result<()> {
        if precision == Precision::F64 && !self.ctx.enabled.float64 {
            return Err(Error::Gpu(format!(
                "--precision f64 needs shaderFloat64, which {} lacks; use --precision f32",
                self.ctx.info.name
            )));
        }
        Ok(())
    }

    /// The pipeline layout of frames whose scene is in `memory`.
    fn layout(&self, memory: SceneMemory) -> &Arc<PipelineLayout> {
        layout_in(&self.layouts, memory)
    }

    /// The pipelines of `kernels` (variants for the scene in `memory`) specialized by
    /// `spec`, in their order; those not kept are made now (`pipelines`).
    fn pipelines(
        &mut self,
        kernels: &[&'static crate::gpu::kernels::Kernel],
        memory: SceneMemory,
        spec: &[Specialization],
    ) -> Result<Vec<Arc<ComputePipeline>>> {
        let layout = layout_in(&self.layouts, memory);
        let made = self
            .pipelines
            .get(&self.ctx, &self.cache, layout, kernels, spec)?;
        self.check_validation()?;
        Ok(made)
    }

    fn buffer(
        &self,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Arc<Buffer>> {
        Ok(Arc::new(Buffer::new(
            &self.ctx,
            &BufferDesc {
                name,
                size,
                usage,
                location,
            },
        )?))
    }

    /// Renders `prepared` at `settings` with `schedule`. `progress`, if given, hears
    /// (launches done, launches in all) about ten times a second while the GPU works, read
    /// from the timestamps already written (nothing is when the queue has none).
    ///
    /// The kernels are specialized for the effects the scene calls for at these settings
    /// (`scene::Features`) and trace to its effective depth. A frame whose queues overflow
    /// is rendered again with the schedule's larger plan.
    pub fn render(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        schedule: &dyn Schedule,
        options: FrameOptions,
        progress: Option<&mut dyn FnMut(u64, u64)>,
    ) -> Result<(Image, FrameProfile)> {
        let (frame, profile) = self.render_to(
            prepared,
            settings,
            schedule,
            options,
            progress,
            Destination::Host,
        )?;
        match frame {
            Rendered::Host(image) => Ok((image, profile)),
            _ => Err(Error::Gpu("a float frame was not read back".into())),
        }
    }

    /// As [`GpuEngine::render`], for a PNG: the frame quantized to 8 bits on the device
    /// (`rgb8`), the same bytes as [`Image::to_rgb8`] of the float frame, a quarter of its
    /// bytes read back. A frame with a NaN or infinite value is refused
    /// (`Error::NonFinite`), as writing a float image with one is.
    pub fn render_rgb8(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        schedule: &dyn Schedule,
        options: FrameOptions,
        progress: Option<&mut dyn FnMut(u64, u64)>,
    ) -> Result<(Rgb8Image, FrameProfile)> {
        if self.rgb8.is_none() {
            self.rgb8 = Some(rgb8::Rgb8Kernel::new(&self.ctx, &self.cache)?);
            self.check_validation()?;
        }
        let (frame, profile) = self.render_to(
            prepared,
            settings,
            schedule,
            options,
            progress,
            Destination::HostRgb8,
        )?;
        match frame {
            Rendered::HostRgb8(_, non_finite) if non_finite > 0 => Err(Error::NonFinite {
                count: non_finite as usize,
            }),
            Rendered::HostRgb8(image, _) => Ok((image, profile)),
            _ => Err(Error::Gpu("an 8-bit frame was not read back".into())),
        }
    }

    /// As [`GpuEngine::render`], leaving the frame in device memory for more GPU work (a
    /// window's present) instead of reading it back; `download` reads it when wanted.
    pub fn render_on_device(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        schedule: &dyn Schedule,
        options: FrameOptions,
    ) -> Result<(DeviceFrame, FrameProfile)> {
        let (frame, profile) = self.render_to(
            prepared,
            settings,
            schedule,
            options,
            None,
            Destination::Device,
        )?;
        match frame {
            Rendered::Device(frame) => Ok((frame, profile)),
            _ => Err(Error::Gpu("a device frame was read back".into())),
        }
    }

    /// Reads a frame left on the device back to the host.
    pub fn download(&mut self, frame: &DeviceFrame) -> Result<Image> {
        let bytes = u64::from(frame.width) * u64::from(frame.height) * PIXEL_BYTES;
        self.recorder.begin()?;
        self.recorder
            .barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)?;
        self.recorder
            .barrier(Access::TRANSFER_WRITE, Access::TRANSFER_READ)?;
        self.recorder
            .copy(&frame.buffer, 0, &frame.readback, 0, bytes)?;
        self.recorder
            .barrier(Access::TRANSFER_WRITE, Access::HOST_READ)?;
        self.recorder.submit_and_wait()?;
        self.check_validation()?;
        let settings = RenderSettings {
            width: frame.width,
            height: frame.height,
            depth: 0,
        };
        read_image(&frame.readback, &settings)
    }

    fn render_to(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        schedule: &dyn Schedule,
        options: FrameOptions,
        mut progress: Option<&mut dyn FnMut(u64, u64)>,
        destination: Destination,
    ) -> Result<(Rendered, FrameProfile)> {
        settings.check()?;
        check_cutoff(options.cutoff)?;
        check_samples(options.samples)?;
        if prepared.context_id != self.id {
            return Err(Error::Gpu(
                "the scene was prepared on another engine; prepare it on this one".into(),
            ));
        }
        // `prepare` checked that the device computes in the scene's precision.
        if prepared.precision != options.precision {
            return Err(Error::Gpu(format!(
                "the scene was prepared at {} and the frame asks for {}; prepare it at {}",
                prepared.precision, options.precision, options.precision
            )));
        }
        let host_start = Instant::now();
        let frame = prepared.frame(
            settings,
            options.cutoff,
            options.samples,
            options.kernel_shape,
        );
        let mut plan = schedule.plan(&self.ctx.info, &frame, options.tile_budget)?;
        let mut regrown = 0;
        loop {
            let attempt = Attempt {
                plan: &plan,
                regrown,
                host_start,
                destination,
            };
            let (image, profile, status) = self.run_frame(
                prepared,
                &frame,
                schedule,
                attempt,
                options,
                progress.as_deref_mut(),
            )?;
            if status & STATUS_LOOPS_CUT != 0 {
                return self.render_within_loop_cap(
                    prepared,
                    settings,
                    schedule,
                    options,
                    progress,
                    destination,
                );
            }
            if status & STATUS_QUEUE_OVERFLOW == 0 {
                return Ok((image, profile));
            }
            plan = match schedule.grow(&self.ctx.info, &frame, options.tile_budget, &plan) {
                Some(next) => next?,
                None => {
                    return Err(Error::Gpu(format!(
                        "the {} schedule's queues overflowed with {} rays per pixel, its \
                         largest plan",
                        schedule.name(),
                        plan.queue_rays_per_pixel
                    )))
                }
            };
            regrown += 1;
        }
    }

    /// A frame whose loops the driver cut short with `schedule`, rendered again with the
    /// schedule that does less in each invocation, or refused: a cut frame is never
    /// returned.
    fn render_within_loop_cap(
        &mut self,
        prepared: &PreparedScene,
        settings: &RenderSettings,
        schedule: &dyn Schedule,
        options: FrameOptions,
        progress: Option<&mut dyn FnMut(u64, u64)>,
        destination: Destination,
    ) -> Result<(Rendered, FrameProfile)> {
        let device = &self.ctx.info;
        let cap = self
            .loop_cap
            .turns
            .map_or("a number of".to_owned(), |n| n.to_string());
        let advice = if prepared.accel == Accel::None {
            "Use the BVH (--accel bvh), "
        } else {
            "Spread the objects that one ray meets (thousands of them in one place), "
        };
        let refusal = |why: String| {
            Error::LoopsCut(format!(
                "{} ({}) leaves every loop of an invocation after {cap} turns, and the {} \
                 schedule's loops needed more for some rays of this frame{why}; the frame is \
                 refused rather than returned incomplete. {advice}lower the depth, or render on \
                 another device (docs/gpu.md, \"Loop turns\")",
                device.name,
                device.driver_name,
                schedule.name()
            ))
        };
        let Some(name) = schedule.within_loop_cap() else {
            return Err(refusal(String::new()));
        };
        if !device.subgroup_arithmetic {
            return Err(refusal(format!(
                ", and the {name} schedule, which does less per invocation, needs subgroup \
                 operations the device lacks"
            )));
        }
        let other = super::schedules::schedule(name)?;
        let (image, mut profile) =
            self.render_to(prepared, settings, &*other, options, progress, destination)?;
        profile.instead_of = Some(schedule.name());
        Ok((image, profile))
    }

    /// The specialization of every kernel for `frame` and `options` on a device that is a
    /// CPU driver (`cpu_device`) or not.
    fn specialization(
        frame: &FrameSpec,
        options: &FrameOptions,
        cpu_device: bool,
    ) -> [Specialization; 15] {
        let f = &frame.features;
        let flag = |id, on: bool| Specialization {
            id,
            value: u32::from(on),
        };
        [
            flag(SPEC_COUNT_RAYS, options.count_rays),
            flag(
                SPEC_INTERSECT_ROBUST,
                options.numerics.intersect == IntersectMethod::Robust,
            ),
            flag(
                SPEC_OFFSET_ROBUST,
                options.numerics.offset == OffsetMethod::Robust,
            ),
            flag(SPEC_REFLECTION, f.reflection),
            flag(SPEC_REFRACTION, f.refraction),
            flag(SPEC_SHADOWS, f.shadows),
            flag(SPEC_SPECULAR, f.specular),
            flag(SPEC_SMOOTH_NORMALS, f.smooth),
            Specialization {
                id: SPEC_STACK_SIZE,
                value: frame.traced_depth() + 1,
            },
            flag(SPEC_ACCEL_BVH, frame.accel == Accel::Bvh),
            flag(SPEC_OPAQUE_UNIFORMS, cpu_device),
            flag(SPEC_WALK_BY_STEPS, frame.shape.walks_by_steps()),
            flag(SPEC_SHADOWS_SORTED_APART, frame.shape.sorts_shadows_apart()),
            flag(SPEC_LIVE_GROUPS, frame.shape.launches_live_groups()),
            flag(SPEC_SHADOWS_BESIDE_TRACE, frame.traces_shadows_beside()),
        ]
    }
}

/// The pipeline cache goes to disk for the next process, if this one compiled anything.
impl Drop for GpuEngine {
    fn drop(&mut self) {
        if let (true, Some(path)) = (self.pipelines.made > 0, &self.cache_file) {
            if let Ok(data) = self.cache.data() {
                if self.cache_read != Some(pipeline_store::fingerprint(&data)) {
                    pipeline_store::save(path, &data);
                }
            }
        }
    }
}

/// Where a frame's pixels end up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Destination {
    /// Read back into an `Image`.
    Host,
    /// Left in device memory (`DeviceFrame`).
    Device,
    /// Quantized to 8 bits on the device and read back (`rgb8`).
    HostRgb8,
}

enum Rendered {
    Host(Image),
    Device(DeviceFrame),
    /// The bytes, and how many of the frame's values were NaN or infinite.
    HostRgb8(Rgb8Image, u64),
}

/// One try at rendering a frame: the plan, how many larger plans came before it, and when
/// the frame's host work began (its profile's `host_ms` spans every try).
struct Attempt<'a> {
    plan: &'a FramePlan,
    regrown: u32,
    host_start: Instant,
    destination: Destination,
}

/// The layout for the scene's arrays in `memory`, of the engine's `layouts`.
fn layout_in(layouts: &[Arc<PipelineLayout>; 2], memory: SceneMemory) -> &Arc<PipelineLayout> {
    match memory {
        SceneMemory::Storage => &layouts[0],
        SceneMemory::Uniform => &layouts[1],
    }
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
