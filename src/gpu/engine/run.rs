//! One frame on the engine: planned (pipelines, resources, descriptor set), recorded,
//! submitted, and collected into an image and a profile.

use std::sync::Arc;
use std::time::Instant;

use super::resources::FrameResources;
use super::{ms, Attempt, Destination, GpuEngine, Rendered};
use crate::constants::{INNER_GROUPS_WORD, LEAF_GROUPS_WORD, RAY_KINDS, RAY_LEVELS, STATUS_WORD};
use crate::gpu::frame::{DeviceFrame, DispatchTiming, FrameOptions, FrameProfile};
use crate::gpu::kernels::kernel;
use crate::gpu::layout::{
    kernel_variant, Binding, RayKind, SceneMemory, PIXEL_BYTES, RAY_COUNTER_BYTES,
};
use crate::gpu::prepared::PreparedScene;
use crate::gpu::schedule::{
    FrameCounts, FramePipelines, FramePlan, FrameRecording, FrameSpec, Mark, RecordedFrame,
    Schedule, TileOutput,
};
use crate::gpu::schedules::frugal_loops;
use crate::image::Image;
use crate::render::{RayCounts, RayStats};
use crate::scene::RenderSettings;
use crate::vk::{vk, Access, Buffer, DescriptorSet, Specialization, TimestampPool};
use crate::{Error, Result};

impl GpuEngine {
    /// One submission of `frame` with the attempt's plan: the image, its profile and the
    /// frame's status word. Planned (pipelines, resources, descriptor set), recorded,
    /// submitted, and collected.
    pub(super) fn run_frame<'f>(
        &mut self,
        prepared: &PreparedScene,
        frame_spec: &FrameSpec,
        schedule: &dyn Schedule,
        attempt: Attempt<'_>,
        options: FrameOptions,
        progress: Option<&mut (dyn FnMut(u64, u64) + 'f)>,
    ) -> Result<(Rendered, FrameProfile, u32)> {
        let spec = Self::specialization(frame_spec, &options, self.ctx.info.is_cpu());
        let variant = kernel_variant(
            frame_spec.precision,
            prepared.memory,
            frugal_loops(frame_spec, self.loop_cap.turns),
        );
        let pipelines =
            self.pipelines_for(schedule, frame_spec, variant, prepared.memory, &spec)?;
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
                target: target.as_ref(),
                pipelines,
                params: &params,
                destination: attempt.destination,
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

    /// The pipelines of `schedule`'s kernels in `variant` (`kernel_variant`) with the scene
    /// in `memory`, specialized by `spec`, in the schedule's order: none for a kernel the
    /// frame does not launch.
    fn pipelines_for(
        &mut self,
        schedule: &dyn Schedule,
        frame_spec: &FrameSpec,
        variant: &str,
        memory: SceneMemory,
        spec: &[Specialization],
    ) -> Result<FramePipelines> {
        let launched: Vec<bool> = schedule
            .kernels()
            .iter()
            .map(|&k| schedule.launches(k, frame_spec))
            .collect();
        let compiled = schedule
            .kernels()
            .iter()
            .zip(&launched)
            .filter(|(_, &launched)| launched)
            .map(|(k, _)| {
                kernel(k.path, variant).ok_or_else(|| {
                    Error::Gpu(format!(
                        "kernel {} (variant `{variant}`) was not built",
                        k.path
                    ))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        // Made in the schedule's order, so the launched kernels take them in turn.
        let mut made = self.pipelines(&compiled, memory, spec)?.into_iter();
        Ok(schedule
            .kernels()
            .iter()
            .zip(launched)
            .map(|(&k, launched)| (k, launched.then(|| made.next()).flatten()))
            .collect())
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
        let output = match (with.destination, &frame.rgb8, &self.rgb8, with.target) {
            (Destination::HostRgb8, Some(buffers), Some(kernel), _) => {
                buffers.zero_count(recorder)?;
                buffers.tile_output(kernel)
            }
            (Destination::HostRgb8, ..) => {
                return Err(Error::Gpu("an 8-bit frame without its kernel".into()))
            }
            (_, _, _, Some(target)) => TileOutput::Floats(target),
            _ => return Err(Error::Gpu("a float frame without its target".into())),
        };
        // The kernels read the frame's constants and count into zeroed counters.
        recorder.barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE)?;
        let mut recording = FrameRecording::new(
            recorder,
            with.set,
            with.pipelines,
            frame.timestamps.as_ref(),
            &frame.buffers,
            output,
        );
        let frame_start = recording.stamp()?;
        schedule.record(&mut recording, frame_spec, plan)?;
        let (recorder, recorded) = recording.finish();
        // The host reads the frame once the copies are done (and, for a PNG, the count of
        // non-finite values once the kernels have added to it).
        recorder.barrier(Access::TRANSFER_WRITE, Access::HOST_READ)?;
        if with.destination == Destination::HostRgb8 {
            recorder.barrier(Access::COMPUTE_READ_WRITE, Access::HOST_READ)?;
        }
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
        let (image, readback_bytes) = read_frame(frame, attempt.destination, settings, target)?;
        let download_ms = ms(download_start);
        let (rays, status, [inner_groups, leaf_groups]) = read_counters(&frame.counters_readback)?;
        let counts = FrameCounts {
            rays: &rays,
            inner_groups,
            leaf_groups,
        };
        let (invocations, ray_slots) =
            kernel_invocations(schedule, recorded.invocations, &counts, frame_spec);
        let launches = schedule
            .kernels()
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
            ray_slots,
            one_ray_per_invocation: schedule.one_ray_per_invocation(),
            plan: attempt.plan.clone(),
            download_ms,
            readback_bytes,
            host_ms: ms(attempt.host_start),
            ray_counting: options.count_rays,
            numerics: options.numerics,
            precision: frame_spec.precision,
            accel: frame_spec.accel,
            scene_memory: prepared.memory,
            kernel_shape: frame_spec.shape,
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

/// Each of `schedule`'s kernels with its invocations in the frame (`recorded` by the host,
/// plus those of launches the GPU sized), and the ray slots among them
/// (`Schedule::ray_slots`).
fn kernel_invocations(
    schedule: &dyn Schedule,
    recorded: Vec<u64>,
    counts: &FrameCounts,
    frame_spec: &FrameSpec,
) -> (Vec<(&'static str, u64)>, u64) {
    let invocations: Vec<(&'static str, u64)> = schedule
        .kernels()
        .iter()
        .zip(recorded)
        .map(|(&k, n)| {
            (
                k.name(),
                n + schedule.indirect_invocations(k, counts, frame_spec),
            )
        })
        .collect();
    let ray_kernel = schedule.ray_kernel().name();
    let ray_kernel_invocations = invocations
        .iter()
        .find(|(k, _)| *k == ray_kernel)
        .map_or(0, |&(_, n)| n);
    let ray_slots = schedule.ray_slots(ray_kernel_invocations, counts, frame_spec);
    (invocations, ray_slots)
}

/// A frame the GPU is done with: its resources, launches, timestamps and pixels.
struct Finished {
    index: usize,
    recorded: RecordedFrame,
    /// The timestamps opening and closing the frame.
    span: Option<(u32, u32)>,
    target: Option<Arc<Buffer>>,
}

/// What a frame is recorded with, besides the schedule and its plan.
struct Recording<'a> {
    set: &'a Arc<DescriptorSet>,
    /// Where the schedule's copies put the finished floats (none for a PNG's bytes).
    target: Option<&'a Arc<Buffer>>,
    pipelines: FramePipelines,
    /// The frame's constants.
    params: &'a [u8],
    /// Where the frame's pixels end up.
    destination: Destination,
}

/// The frame where `destination` puts it, and the bytes of it the host read back.
fn read_frame(
    frame: &FrameResources,
    destination: Destination,
    settings: &RenderSettings,
    target: Option<Arc<Buffer>>,
) -> Result<(Rendered, u64)> {
    let pixels = settings.pixel_count() as u64;
    Ok(match destination {
        Destination::Host => (
            Rendered::Host(read_image(&*float_readback(frame)?, settings)?),
            pixels * PIXEL_BYTES,
        ),
        Destination::HostRgb8 => {
            let buffers = frame
                .rgb8
                .as_ref()
                .ok_or_else(|| Error::Gpu("an 8-bit frame without its buffers".into()))?;
            let (image, non_finite) = buffers.read(settings.width, settings.height)?;
            (Rendered::HostRgb8(image, non_finite), 3 * pixels)
        }
        Destination::Device => (
            Rendered::Device(DeviceFrame {
                buffer: target
                    .ok_or_else(|| Error::Gpu("a device frame without its buffer".into()))?,
                readback: float_readback(frame)?,
                width: settings.width,
                height: settings.height,
            }),
            0,
        ),
    })
}

/// The frame's float readback, which frames read back as floats or left on the device have.
fn float_readback(frame: &FrameResources) -> Result<Arc<Buffer>> {
    frame
        .readback
        .clone()
        .ok_or_else(|| Error::Gpu("a float frame without its readback".into()))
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

pub(super) fn read_image(readback: &Buffer, settings: &RenderSettings) -> Result<Image> {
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

/// The ray counts by level and kind, the status word, and the workgroups launched from
/// lists of live workgroups at inner nodes and at leaves (`FrameCounts`).
fn read_counters(readback: &Buffer) -> Result<(RayStats, u32, [u64; 2])> {
    let words: &[u32] = bytemuck::try_cast_slice(&readback.read()?[..RAY_COUNTER_BYTES as usize])
        .map_err(|e| Error::Gpu(format!("reading the ray counters: {e}")))?;
    // A 64-bit count as the kernels keep it: low word at i, high word at i + 1.
    let wide = |i: usize| u64::from(words[i]) | (u64::from(words[i + 1]) << 32);
    let levels = (0..RAY_LEVELS as usize)
        .map(|level| {
            let count = |k: RayKind| wide(2 * (level * RAY_KINDS as usize + k as usize));
            RayCounts {
                primary: count(RayKind::Primary),
                shadow: count(RayKind::Shadow),
                reflected: count(RayKind::Reflected),
                refracted: count(RayKind::Refracted),
            }
        })
        .collect();
    Ok((
        RayStats { levels }.trimmed(),
        words[STATUS_WORD as usize],
        [
            wide(INNER_GROUPS_WORD as usize),
            wide(LEAF_GROUPS_WORD as usize),
        ],
    ))
}
