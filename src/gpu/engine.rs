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

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::kernels::{kernel, Kernel};
use super::layout::{
    Binding, Precision, RayKind, PIXEL_BYTES, RAY_COUNTER_BYTES, SPEC_ACCEL_BVH, SPEC_COUNT_RAYS,
    SPEC_FRUGAL_LOOPS, SPEC_INTERSECT_ROBUST, SPEC_OFFSET_ROBUST, SPEC_REFLECTION, SPEC_REFRACTION,
    SPEC_SHADOWS, SPEC_SPECULAR, SPEC_STACK_SIZE,
};
use super::loop_cap::{self, LoopCap};
use super::prepared::PreparedScene;
use super::schedule::{
    FramePlan, FrameRecording, FrameSpec, KernelDecl, Mark, RecordedFrame, Schedule,
};
use super::schedules::frugal_loops;
use crate::bvh::Accel;
use crate::constants::{
    RAY_KINDS, RAY_LEVELS, STATUS_LOOPS_CUT, STATUS_QUEUE_OVERFLOW, STATUS_WORD,
};
use crate::image::Image;
use crate::render::{RayCounts, RayStats};
use crate::scene::{
    check_cutoff, check_samples, Features, IntersectMethod, Numerics, OffsetMethod, RenderSettings,
    Scene, DEFAULT_CUTOFF,
};
use crate::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, ContextOptions, DescriptorSet,
    DeviceInfo, KernelCode, MemoryLocation, PipelineCache, PipelineLayout, Recorder,
    Specialization, TimestampPool,
};
use crate::{Error, Result};

/// The GPU time of one kernel launch.
#[derive(Debug, Clone, PartialEq)]
pub struct DispatchTiming {
    pub kernel: &'static str,
    pub level: u32,
    pub tile: u32,
    /// Milliseconds from the start of the frame to the start of the launch.
    pub start_ms: f64,
    pub ms: f64,
}

/// What one frame cost, measured with timestamp queries as the thesis measured with CUDA
/// events. `None` timings: the device's queue has no timestamps.
#[derive(Debug, Clone)]
pub struct FrameProfile {
    pub device: String,
    pub driver: String,
    pub schedule: &'static str,
    /// From before the first kernel to after the frame buffer is in host-visible memory.
    pub frame_ms: Option<f64>,
    pub dispatches: Vec<DispatchTiming>,
    /// Launches of each of the schedule's kernels, in the schedule's order, as recorded.
    pub launches: Vec<(&'static str, usize)>,
    /// Invocations of each kernel in the frame (the items its launches covered), same order.
    pub invocations: Vec<(&'static str, u64)>,
    /// The schedule's kernel that runs once per ray slot ([`Schedule::ray_kernel`]).
    pub ray_kernel: &'static str,
    pub plan: FramePlan,
    /// Host wall time of reading the frame back into an Image.
    pub download_ms: f64,
    /// Host wall time from the start of recording to the image being ready.
    pub host_ms: f64,
    /// False when the frame ran with the counters specialized away (all counts 0).
    pub ray_counting: bool,
    pub numerics: Numerics,
    /// The kernels' arithmetic and the samples per pixel.
    pub precision: Precision,
    pub samples: u32,
    /// How rays found what they met, and what the scene's tree is (built at prepare).
    pub accel: Accel,
    pub bvh: Option<crate::bvh::BvhStats>,
    /// The effects the frame ran with, its effective depth and cutoff.
    pub features: Features,
    /// Lights of the scene (for the full tree's shadow rays).
    pub lights: u32,
    /// Rays traced, by level and kind (all 0 without ray counting).
    pub rays: RayStats,
    /// Times the frame was rendered again with larger queues, after its queues overflowed.
    pub regrown: u32,
    /// The schedule asked for, where the frame was rendered again with `schedule` because
    /// the driver cut that one's loops short (docs/gpu.md, "Loop turns").
    pub instead_of: Option<&'static str>,
}

impl FrameProfile {
    /// Total GPU milliseconds and launches of each kernel, in the schedule's order.
    pub fn kernel_totals(&self) -> Vec<(&'static str, f64, usize)> {
        self.launches
            .iter()
            .map(|&(name, launches)| {
                let total = self
                    .dispatches
                    .iter()
                    .filter(|d| d.kernel == name)
                    .map(|d| d.ms)
                    .sum();
                (name, total, launches)
            })
            .collect()
    }
}

/// Per-frame choices that are not render settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    /// Count rays by kind (a little slower); off, the kernels are specialized without the
    /// counters.
    pub count_rays: bool,
    /// Caps the bytes of one tile's buffers, which makes frames split into more tiles.
    pub tile_budget: Option<u64>,
    /// The numerical methods (robust by default).
    pub numerics: Numerics,
    /// Rays whose float32 path weight is below it are not traced (`scene::traced_weight`).
    pub cutoff: f32,
    /// The precision the kernels compute in; scenes are prepared at it.
    pub precision: Precision,
    /// Samples per pixel (`scene::pixel_sample`).
    pub samples: u32,
    /// How rays find what they meet; scenes are prepared with it.
    pub accel: Accel,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            count_rays: true,
            tile_budget: None,
            numerics: Numerics::default(),
            cutoff: DEFAULT_CUTOFF,
            precision: Precision::F32,
            samples: 1,
            accel: Accel::Bvh,
        }
    }
}

/// What frame resources are made for: the schedule, its plan, the frame's pixels and the
/// kernels' precision (which sizes the uniform block).
type FrameKey = (&'static str, FramePlan, u64, Precision);

/// The buffers of frames with one plan, and the set binding them with a prepared scene.
struct FrameResources {
    key: FrameKey,
    buffers: HashMap<Binding, Arc<Buffer>>,
    readback: Arc<Buffer>,
    /// The whole frame in device memory, for frames that stay on the device (made on the
    /// first such frame).
    device_frame: Option<Arc<Buffer>>,
    counters_readback: Arc<Buffer>,
    timestamps: Option<Arc<TimestampPool>>,
    /// The descriptor set for the last scene rendered with these resources.
    set: Option<(u64, Arc<DescriptorSet>)>,
}

/// How many plans' resources are kept: enough to alternate between two sizes without
/// reallocating, few enough not to hoard device memory.
const KEPT_FRAMES: usize = 2;

static NEXT_CONTEXT: AtomicU64 = AtomicU64::new(1);

type PipelineKey = (&'static str, &'static str, Vec<Specialization>);

/// Pipelines kept at most, the least recently used going first. Every scene, depth,
/// precision and switch makes its own specializations, and on lavapipe compiled pipelines
/// are large: an accuracy run over thirteen scenes that kept them all was killed for memory
/// at 24 GiB; with this bound it stays under 4 GiB.
const KEPT_PIPELINES: usize = 32;

/// An open device with everything frames reuse.
pub struct GpuEngine {
    // Declared in drop order: the recorder waits for any pending work first.
    recorder: Recorder,
    frames: Vec<FrameResources>,
    /// Each with the frame count at its last use, for evicting the least recently used.
    pipelines: HashMap<PipelineKey, (Arc<ComputePipeline>, u64)>,
    uses: u64,
    /// The specialization-constant ids each kernel variant declares.
    declared: HashMap<(&'static str, &'static str), Vec<u32>>,
    layout: Arc<PipelineLayout>,
    cache: PipelineCache,
    /// The device's cap on loop turns, measured when the engine opens.
    loop_cap: LoopCap,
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
        let layout = PipelineLayout::new(&ctx, &Binding::layout(), push_bytes)?;
        let mut recorder = Recorder::new(&ctx)?;
        let loop_cap = loop_cap::measure(&ctx, &mut recorder)?;
        let engine = GpuEngine {
            recorder,
            frames: Vec::new(),
            pipelines: HashMap::new(),
            uses: 0,
            declared: HashMap::new(),
            layout,
            cache: PipelineCache::new(&ctx)?,
            loop_cap,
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

    /// Lets go of every pipeline and frame buffer kept for later frames (they are made
    /// again when needed): between pieces of work that share none, on a driver whose
    /// pipelines are large.
    pub fn release_cached(&mut self) {
        self.pipelines.clear();
        self.frames.clear();
    }

    /// Uploads `scene` once, for any number of frames computed in `precision`, with its
    /// BVH built and uploaded when `accel` asks for one.
    pub fn prepare(
        &mut self,
        scene: &Scene,
        precision: Precision,
        accel: Accel,
    ) -> Result<PreparedScene> {
        self.check_precision(precision)?;
        let prepared = PreparedScene::upload(
            &self.ctx,
            self.id,
            &mut self.recorder,
            scene,
            precision,
            accel,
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

    /// The pipeline of `compiled` specialized by `spec`, made on first use.
    fn pipeline(
        &mut self,
        compiled: &'static Kernel,
        spec: &[Specialization],
    ) -> Result<Arc<ComputePipeline>> {
        let key = (compiled.name, compiled.variant, spec.to_vec());
        self.uses += 1;
        if let Some((p, last)) = self.pipelines.get_mut(&key) {
            *last = self.uses;
            return Ok(p.clone());
        }
        // A frame's switches apply to every kernel; one that does not use a switch (the
        // compiler removed it) is specialized by the others alone.
        let declared = match self.declared.get(&(compiled.name, compiled.variant)) {
            Some(ids) => ids.clone(),
            None => {
                let ids: Vec<u32> = crate::vk::spirv::reflect(compiled.spirv)
                    .map_err(|e| Error::Gpu(format!("kernel {}: {e}", compiled.name)))?
                    .spec_constants
                    .iter()
                    .map(|d| d.id)
                    .collect();
                self.declared
                    .insert((compiled.name, compiled.variant), ids.clone());
                ids
            }
        };
        let used: Vec<Specialization> = spec
            .iter()
            .copied()
            .filter(|s| declared.contains(&s.id))
            .collect();
        let pipeline = ComputePipeline::new(
            &self.ctx,
            &self.layout,
            &self.cache,
            KernelCode {
                name: compiled.name,
                spirv: compiled.spirv,
            },
            &used,
        )?;
        self.check_validation()?;
        while self.pipelines.len() >= KEPT_PIPELINES {
            let oldest = self
                .pipelines
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone())
                .expect("the map is not empty");
            self.pipelines.remove(&oldest);
        }
        self.pipelines.insert(key, (pipeline.clone(), self.uses));
        Ok(pipeline)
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

    /// The buffers of frames with `plan` in `precision`: the frame constants, the ray
    /// counters, the plan's per-tile buffers, and a small one for each binding the
    /// schedule does not use (the set still needs one).
    fn frame_buffers(
        &self,
        plan: &FramePlan,
        precision: Precision,
    ) -> Result<HashMap<Binding, Arc<Buffer>>> {
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut buffers = HashMap::new();
        buffers.insert(
            Binding::Frame,
            self.buffer(
                "frame params",
                precision.frame_params_bytes(),
                vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?,
        );
        buffers.insert(
            Binding::RayCounters,
            self.buffer(
                "ray counters",
                RAY_COUNTER_BYTES,
                storage | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::GpuOnly,
            )?,
        );
        for planned in &plan.buffers {
            let name = format!("{:?}", planned.binding);
            // Kernels write the sizes of later dispatches into the queue state.
            let indirect = if planned.binding == Binding::QueueState {
                vk::BufferUsageFlags::INDIRECT_BUFFER
            } else {
                vk::BufferUsageFlags::empty()
            };
            buffers.insert(
                planned.binding,
                self.buffer(
                    &name,
                    planned.bytes,
                    storage | vk::BufferUsageFlags::TRANSFER_SRC | indirect,
                    MemoryLocation::GpuOnly,
                )?,
            );
        }
        // Bindings the schedule does not use still need a buffer in the set.
        for b in Binding::ALL {
            if !buffers.contains_key(&b) && !is_scene_binding(b) {
                buffers.insert(
                    b,
                    self.buffer(
                        &format!("{b:?} (unused)"),
                        16,
                        storage,
                        MemoryLocation::GpuOnly,
                    )?,
                );
            }
        }
        Ok(buffers)
    }

    /// The index in `frames` of the resources for `key`, made (and the oldest dropped)
    /// when there are none.
    fn frame_resources(&mut self, key: FrameKey) -> Result<usize> {
        if let Some(i) = self.frames.iter().position(|f| f.key == key) {
            // Most recently used last.
            let f = self.frames.remove(i);
            self.frames.push(f);
            return Ok(self.frames.len() - 1);
        }
        while self.frames.len() >= KEPT_FRAMES {
            self.frames.remove(0);
        }
        let (_, plan, pixels, precision) = &key;
        let buffers = self.frame_buffers(plan, *precision)?;
        let readback = self.buffer(
            "frame readback",
            pixels * PIXEL_BYTES,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let counters_readback = self.buffer(
            "ray counters readback",
            RAY_COUNTER_BYTES,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let queries = u32::try_from(2 * plan.launches + 2)
            .map_err(|_| Error::Gpu(format!("{} launches in one frame", plan.launches)))?;
        let timestamps = TimestampPool::new(&self.ctx, queries)?;
        self.frames.push(FrameResources {
            key,
            buffers,
            readback,
            device_frame: None,
            counters_readback,
            timestamps,
            set: None,
        });
        Ok(self.frames.len() - 1)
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
            Rendered::Device(_) => Err(Error::Gpu("a host frame stayed on the device".into())),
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
            Rendered::Host(_) => Err(Error::Gpu("a device frame was read back".into())),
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
        let frame = prepared.frame(settings, options.cutoff, options.samples);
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

    /// The specialization of every kernel for `frame` and `options` on a device whose cap
    /// on loop turns is `loop_cap`.
    fn specialization(
        frame: &FrameSpec,
        options: &FrameOptions,
        loop_cap: Option<u32>,
    ) -> [Specialization; 10] {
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
            Specialization {
                id: SPEC_STACK_SIZE,
                value: frame.traced_depth() + 1,
            },
            flag(SPEC_ACCEL_BVH, frame.accel == Accel::Bvh),
            flag(SPEC_FRUGAL_LOOPS, frugal_loops(frame, loop_cap)),
        ]
    }

    /// One submission of `frame` with the attempt's plan: the image, its profile and the
    /// frame's status word. Planned (pipelines, resources, descriptor set), recorded,
    /// submitted, and collected.
    fn run_frame<'f>(
        &mut self,
        prepared: &PreparedScene,
        frame_spec: &FrameSpec,
        schedule: &dyn Schedule,
        attempt: Attempt<'_>,
        options: FrameOptions,
        progress: Option<&mut (dyn FnMut(u64, u64) + 'f)>,
    ) -> Result<(Rendered, FrameProfile, u32)> {
        let spec = Self::specialization(frame_spec, &options, self.loop_cap.turns);
        let pipelines = self.pipelines_for(schedule, frame_spec.precision, &spec)?;
        let index = self.resources_for(schedule, attempt.plan, frame_spec, attempt.destination)?;
        let set = self.descriptor_set(index, prepared)?;
        let target = self.frames[index].target(attempt.destination);
        let params = prepared.frame_params(
            &frame_spec.settings,
            &frame_spec.features,
            frame_spec.samples,
        );
        let (recorded, span) = self.record(
            index,
            Recording {
                set: &set,
                target: &target,
                pipelines,
                params: &params,
            },
            schedule,
            frame_spec,
            attempt.plan,
        )?;
        self.submit(index, recorded.marks.len() as u64, progress)?;
        let finished = Finished {
            index,
            recorded,
            span,
            target,
        };
        self.collect(prepared, frame_spec, schedule, &attempt, options, finished)
    }

    /// The pipelines of `schedule`'s kernels in `precision`, specialized by `spec`, in
    /// the schedule's order.
    fn pipelines_for(
        &mut self,
        schedule: &dyn Schedule,
        precision: Precision,
        spec: &[Specialization],
    ) -> Result<Vec<(&'static KernelDecl, Arc<ComputePipeline>)>> {
        let variant = precision.variant();
        let mut pipelines = Vec::new();
        for &k in schedule.kernels() {
            let compiled = kernel(k.path, variant).ok_or_else(|| {
                Error::Gpu(format!(
                    "kernel {} (variant `{variant}`) was not built",
                    k.path
                ))
            })?;
            pipelines.push((k, self.pipeline(compiled, spec)?));
        }
        Ok(pipelines)
    }

    /// The index of the frame resources for `plan`, with a device frame where the frame
    /// stays on the device.
    fn resources_for(
        &mut self,
        schedule: &dyn Schedule,
        plan: &FramePlan,
        frame_spec: &FrameSpec,
        destination: Destination,
    ) -> Result<usize> {
        let pixels = frame_spec.pixels();
        let key = (schedule.name(), plan.clone(), pixels, frame_spec.precision);
        let index = match self.frame_resources(key.clone()) {
            Ok(index) => index,
            // The kept frames may hold the memory this one needs: free them all, try once more.
            Err(_) if !self.frames.is_empty() => {
                self.frames.clear();
                self.frame_resources(key)?
            }
            Err(e) => return Err(e),
        };
        if destination == Destination::Device && self.frames[index].device_frame.is_none() {
            let buffer = self.buffer(
                "device frame",
                pixels * PIXEL_BYTES,
                vk::BufferUsageFlags::STORAGE_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_DST
                    | vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::GpuOnly,
            )?;
            self.frames[index].device_frame = Some(buffer);
        }
        Ok(index)
    }

    /// The descriptor set binding the frame resources at `index` with `prepared`'s
    /// buffers, kept for the next frame of the same scene.
    fn descriptor_set(
        &mut self,
        index: usize,
        prepared: &PreparedScene,
    ) -> Result<Arc<DescriptorSet>> {
        let frame = &mut self.frames[index];
        if let Some((id, set)) = &frame.set {
            if *id == prepared.id {
                return Ok(set.clone());
            }
        }
        let scene_buffers = [
            (Binding::Spheres, &prepared.spheres),
            (Binding::Triangles, &prepared.triangles),
            (Binding::Materials, &prepared.materials),
            (Binding::Lights, &prepared.lights),
            (Binding::BvhNodes, &prepared.bvh_nodes),
            (Binding::BvhObjects, &prepared.bvh_objects),
        ];
        let mut all: Vec<(u32, &Arc<Buffer>)> = scene_buffers
            .iter()
            .map(|(b, buf)| (b.number(), *buf))
            .collect();
        all.extend(frame.buffers.iter().map(|(b, buf)| (b.number(), buf)));
        let set = DescriptorSet::new(&self.ctx, &self.layout, &all)?;
        frame.set = Some((prepared.id, set.clone()));
        Ok(set)
    }

    /// Records the frame into the engine's recorder: its constants and zeroed counters,
    /// the schedule's work, and the counters' copy for the host. Gives back the launches
    /// and the frame's timestamps (opening, closing).
    fn record(
        &mut self,
        index: usize,
        with: Recording<'_>,
        schedule: &dyn Schedule,
        frame_spec: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<(RecordedFrame, Option<(u32, u32)>)> {
        let frame = &self.frames[index];
        let recorder = &mut self.recorder;
        recorder.begin()?;
        if let Some(t) = &frame.timestamps {
            recorder.reset_timestamps(t)?;
        }
        recorder.update(&frame.buffers[&Binding::Frame], 0, with.params)?;
        recorder.fill(&frame.buffers[&Binding::RayCounters], 0)?;
        // The kernels read the frame's constants and count into zeroed counters.
        recorder.barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE)?;
        let mut recording = FrameRecording::new(
            recorder,
            with.set,
            with.pipelines,
            frame.timestamps.as_ref(),
            &frame.buffers,
            with.target,
        );
        let frame_start = recording.stamp()?;
        schedule.record(&mut recording, frame_spec, plan)?;
        let (recorder, recorded) = recording.finish();
        // The host reads the frame once the copies are done.
        recorder.barrier(Access::TRANSFER_WRITE, Access::HOST_READ)?;
        let frame_end = match &frame.timestamps {
            Some(t) => Some(recorder.timestamp(t, vk::PipelineStageFlags::BOTTOM_OF_PIPE)?),
            None => None,
        };
        // Outside the timed span: the ray counters, once the last kernel has counted.
        recorder.barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)?;
        recorder.copy(
            &frame.buffers[&Binding::RayCounters],
            0,
            &frame.counters_readback,
            0,
            RAY_COUNTER_BYTES,
        )?;
        recorder.barrier(Access::TRANSFER_WRITE, Access::HOST_READ)?;
        Ok((recorded, frame_start.zip(frame_end)))
    }

    /// Submits the recorded frame of `launches` and waits for it, telling `progress` how
    /// many launches are done while it waits.
    fn submit<'f>(
        &mut self,
        index: usize,
        launches: u64,
        progress: Option<&mut (dyn FnMut(u64, u64) + 'f)>,
    ) -> Result<()> {
        let recorder = &mut self.recorder;
        match (progress, &self.frames[index].timestamps) {
            (Some(report), Some(t)) => {
                // Query 0 opens the frame; launch i is queries 2i + 1 and 2i + 2.
                recorder.submit_and_poll(std::time::Duration::from_millis(100), || {
                    if let Ok(written) = t.completed() {
                        report(
                            u64::from(written.saturating_sub(1) / 2).min(launches),
                            launches,
                        );
                    }
                })?;
                report(launches, launches);
            }
            _ => recorder.submit_and_wait()?,
        }
        self.check_validation()
    }

    /// The frame's image (or its place on the device), profile and status word, once the
    /// GPU is done with it.
    fn collect(
        &self,
        prepared: &PreparedScene,
        frame_spec: &FrameSpec,
        schedule: &dyn Schedule,
        attempt: &Attempt<'_>,
        options: FrameOptions,
        finished: Finished,
    ) -> Result<(Rendered, FrameProfile, u32)> {
        let Finished {
            index,
            recorded,
            span,
            target,
        } = finished;
        let frame = &self.frames[index];
        let settings = &frame_spec.settings;
        let (frame_ms, dispatches) = match &frame.timestamps {
            Some(t) => read_timings(t, span, &recorded.marks)?,
            None => (None, Vec::new()),
        };
        let download_start = Instant::now();
        let image = match attempt.destination {
            Destination::Host => Rendered::Host(read_image(&frame.readback, settings)?),
            Destination::Device => Rendered::Device(DeviceFrame {
                buffer: target,
                readback: frame.readback.clone(),
                width: settings.width,
                height: settings.height,
            }),
        };
        let download_ms = ms(download_start);
        let (rays, status) = read_counters(&frame.counters_readback)?;
        let kernels = schedule.kernels();
        let invocations = kernels
            .iter()
            .zip(recorded.invocations)
            .map(|(&k, n)| (k.name(), n + schedule.indirect_invocations(k, &rays)))
            .collect();
        let launches = kernels
            .iter()
            .map(|k| k.name())
            .zip(recorded.launches)
            .collect();
        let info = &self.ctx.info;
        let profile = FrameProfile {
            device: info.name.clone(),
            driver: format!("{} {}", info.driver_name, info.driver_info)
                .trim()
                .to_owned(),
            schedule: schedule.name(),
            frame_ms,
            dispatches,
            launches,
            invocations,
            ray_kernel: schedule.ray_kernel().name(),
            plan: attempt.plan.clone(),
            download_ms,
            host_ms: ms(attempt.host_start),
            ray_counting: options.count_rays,
            numerics: options.numerics,
            precision: frame_spec.precision,
            accel: frame_spec.accel,
            bvh: prepared.bvh,
            samples: frame_spec.samples,
            features: frame_spec.features,
            lights: frame_spec.lights,
            rays,
            regrown: attempt.regrown,
            instead_of: None,
        };
        Ok((image, profile, status))
    }
}

/// A frame the GPU is done with: its resources, launches, timestamps and pixels.
struct Finished {
    index: usize,
    recorded: RecordedFrame,
    /// The timestamps opening and closing the frame.
    span: Option<(u32, u32)>,
    target: Arc<Buffer>,
}

/// What a frame is recorded with, besides the schedule and its plan.
struct Recording<'a> {
    set: &'a Arc<DescriptorSet>,
    /// Where the schedule's copies put the finished pixels.
    target: &'a Arc<Buffer>,
    pipelines: Vec<(&'static KernelDecl, Arc<ComputePipeline>)>,
    /// The frame's constants.
    params: &'a [u8],
}

impl FrameResources {
    /// Where the schedule's copies put the finished pixels.
    fn target(&self, destination: Destination) -> Arc<Buffer> {
        match destination {
            Destination::Host => self.readback.clone(),
            Destination::Device => self
                .device_frame
                .clone()
                .expect("made with the resources for device frames"),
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
}

enum Rendered {
    Host(Image),
    Device(DeviceFrame),
}

/// A frame left in device memory by `render_on_device`: `width * height` pixels of three
/// float32 channels (linear), row 0 at the top, in `buffer` (a storage buffer). The next
/// frame of the same plan reuses the buffer, so it holds this frame until then.
pub struct DeviceFrame {
    pub buffer: Arc<Buffer>,
    readback: Arc<Buffer>,
    pub width: u32,
    pub height: u32,
}

/// One try at rendering a frame: the plan, how many larger plans came before it, and when
/// the frame's host work began (its profile's `host_ms` spans every try).
struct Attempt<'a> {
    plan: &'a FramePlan,
    regrown: u32,
    host_start: Instant,
    destination: Destination,
}

/// The bindings a prepared scene provides.
fn is_scene_binding(b: Binding) -> bool {
    matches!(
        b,
        Binding::Spheres
            | Binding::Triangles
            | Binding::Materials
            | Binding::Lights
            | Binding::BvhNodes
            | Binding::BvhObjects
    )
}

fn read_timings(
    t: &TimestampPool,
    frame: Option<(u32, u32)>,
    marks: &[Mark],
) -> Result<(Option<f64>, Vec<DispatchTiming>)> {
    let values = t.read()?;
    let frame_ms = frame.map(|(a, b)| t.elapsed_ms(&values, a, b));
    let dispatches = marks
        .iter()
        .filter_map(|m| {
            m.span.map(|(a, b)| DispatchTiming {
                kernel: m.kernel,
                level: m.label.level,
                tile: m.label.tile,
                start_ms: frame.map_or(0.0, |(f, _)| t.elapsed_ms(&values, f, a)),
                ms: t.elapsed_ms(&values, a, b),
            })
        })
        .collect();
    Ok((frame_ms, dispatches))
}

fn read_image(readback: &Buffer, settings: &RenderSettings) -> Result<Image> {
    let floats: &[f32] = bytemuck::try_cast_slice(readback.read()?)
        .map_err(|e| Error::Gpu(format!("reading the frame back: {e}")))?;
    Ok(Image {
        width: settings.width,
        height: settings.height,
        pixels: floats
            .chunks_exact(3)
            .take(settings.pixel_count())
            .map(|p| [p[0], p[1], p[2]])
            .collect(),
    })
}

/// The ray counts by level and kind, and the status word.
fn read_counters(readback: &Buffer) -> Result<(RayStats, u32)> {
    let words: &[u32] = bytemuck::try_cast_slice(&readback.read()?[..RAY_COUNTER_BYTES as usize])
        .map_err(|e| Error::Gpu(format!("reading the ray counters: {e}")))?;
    let levels = (0..RAY_LEVELS as usize)
        .map(|level| {
            let count = |k: RayKind| {
                let i = 2 * (level * RAY_KINDS as usize + k as usize);
                u64::from(words[i]) | (u64::from(words[i + 1]) << 32)
            };
            RayCounts {
                primary: count(RayKind::Primary),
                shadow: count(RayKind::Shadow),
                reflected: count(RayKind::Reflected),
                refracted: count(RayKind::Refracted),
            }
        })
        .collect();
    Ok((RayStats { levels }.trimmed(), words[STATUS_WORD as usize]))
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
