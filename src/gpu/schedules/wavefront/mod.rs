//! The wavefront schedule (after pbrt-v4's GPU wavefront): the rays of one tree level at a
//! time, in queues. Per tile, `generate` zeroes the queue state; then for each level
//! `trace` intersects every queued ray (at level 0, every pixel's primary ray, made in
//! place rather than queued), adds its ambient light to its
//! pixel, queues its shadow rays and the reflected and refracted rays its material and the
//! cutoff call for into the next level's queue; `shadow` traces the shadow rays and adds
//! what reaches each light, walking again the few whose transparent crossings must be
//! sorted to multiply (glsl/common/bvh.glsl, `Crossings`); in the CPU shape (`KernelShape`)
//! `shadow_sorted` does that instead, so that the others' SIMD lanes do not pay for that walk.
//! In the GPU shape, from `FIRST_LEVEL_BESIDE_SHADOWS` on and in frames of up to
//! `SHADOWS_BESIDE_MOST_PIXELS` pixels, `trace_shadow` traces a level's rays and the level
//! before's shadow rays in one launch (`FrameSpec::traces_shadows_beside`).
//! `resolve` turns the pixels' sums into colours.
//!
//! - Queues are compacted on the GPU (each spawned ray takes the next entry with an atomic
//!   counter), and the kernels that fill a queue also write the dispatch size that drains
//!   it, so the host records every level at once and never waits between them (indirect
//!   dispatch).
//! - There is no colour stack: every ray adds its weighted light to its pixel. The sums are
//!   64-bit fixed point, so they have the same bits whatever order the GPU adds them in.
//! - Queues are sized by the rays that can be alive at once, not by 2^depth: one per pixel
//!   where no hit spawns two rays (never more), else a guess that doubles each time a frame
//!   finds its queues too small (the kernels raise a flag, the engine renders the frame
//!   again with [`Schedule::grow`]'s plan).

use bytemuck::Zeroable;

use crate::constants::{
    FIRST_LEVEL_BESIDE_SHADOWS, QUEUE_LEVEL_WORDS, QUEUE_SHADOW_ARGS, QUEUE_SORTED_ARGS,
    QUEUE_STATE_WORDS, QUEUE_TRACE_ARGS, RAY_LEVELS,
};
use crate::gpu::layout::{Binding, SceneMemory, StepParams, ACCUMULATOR_PIXEL_BYTES, PIXEL_BYTES};
use crate::gpu::schedule::tiles::{plan_tiles, TileNeeds};
use crate::gpu::schedule::{
    check_stream_depth, FrameCounts, FramePlan, FrameRecording, FrameSpec, KernelDecl, LaunchLabel,
    Schedule,
};
use crate::render::RayCounts;
use crate::vk::DeviceInfo;
use crate::{Error, Result};

/// The wavefront schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct WavefrontSchedule;

static GENERATE: KernelDecl = KernelDecl {
    path: "wavefront/generate",
    reads: &[],
    writes: &[Binding::QueueState],
    indirect: None,
};
static TRACE: KernelDecl = KernelDecl {
    path: "wavefront/trace",
    reads: &[],
    writes: &[
        Binding::RayQueues,
        Binding::ShadowQueue,
        Binding::QueueState,
        Binding::Accumulator,
        Binding::RayCounters,
    ],
    indirect: Some(Binding::QueueState),
};
static TRACE_SHADOW: KernelDecl = KernelDecl {
    path: "wavefront/trace_shadow",
    reads: &[],
    writes: &[
        Binding::RayQueues,
        Binding::ShadowQueue,
        Binding::ShadowsToSort,
        Binding::QueueState,
        Binding::Accumulator,
        Binding::RayCounters,
    ],
    indirect: Some(Binding::QueueState),
};
static SHADOW: KernelDecl = KernelDecl {
    path: "wavefront/shadow",
    reads: &[Binding::ShadowQueue],
    writes: &[
        Binding::ShadowsToSort,
        Binding::QueueState,
        Binding::Accumulator,
        Binding::RayCounters,
    ],
    indirect: Some(Binding::QueueState),
};
static SHADOW_SORTED: KernelDecl = KernelDecl {
    path: "wavefront/shadow_sorted",
    reads: &[
        Binding::ShadowQueue,
        Binding::ShadowsToSort,
        Binding::QueueState,
    ],
    writes: &[Binding::Accumulator, Binding::RayCounters],
    indirect: Some(Binding::QueueState),
};
static RESOLVE: KernelDecl = KernelDecl {
    path: "wavefront/resolve",
    reads: &[Binding::Accumulator],
    writes: &[Binding::FrameBuffer],
    indirect: None,
};

static KERNELS: [&KernelDecl; 6] = [
    &GENERATE,
    &TRACE,
    &TRACE_SHADOW,
    &SHADOW,
    &SHADOW_SORTED,
    &RESOLVE,
];

/// Bytes of the queue state, which does not grow with the tile.
const QUEUE_STATE_BYTES: u64 = 4 * QUEUE_STATE_WORDS as u64;

/// Byte offsets in the queue state of a level's indirect dispatch sizes.
fn trace_args(level: u32) -> u64 {
    4 * u64::from(QUEUE_LEVEL_WORDS * level + QUEUE_TRACE_ARGS)
}

fn shadow_args(level: u32) -> u64 {
    4 * u64::from(QUEUE_LEVEL_WORDS * level + QUEUE_SHADOW_ARGS)
}

fn sorted_args(level: u32) -> u64 {
    4 * u64::from(QUEUE_LEVEL_WORDS * level + QUEUE_SORTED_ARGS)
}

/// Whether level `level`'s shadow rays are traced beside the next level's rays, in that
/// level's launch of `trace_shadow` (`FrameSpec::traces_shadows_beside`): where the frame
/// calls for it, there are shadow rays and a next level, and the next level is
/// `FIRST_LEVEL_BESIDE_SHADOWS` or deeper. The kernels size the launches by the same rule
/// (`shadows_beside` in glsl/wavefront/wavefront.glsl).
fn shadows_beside_at(frame: &FrameSpec, level: u32) -> bool {
    frame.traces_shadows_beside()
        && frame.features.shadows
        && level + 1 >= FIRST_LEVEL_BESIDE_SHADOWS
        && level < frame.traced_depth()
}

/// Whether level `level`'s rays are traced by `trace_shadow`, beside the level before's
/// shadow rays, rather than by `trace`.
fn traced_beside_shadows(frame: &FrameSpec, level: u32) -> bool {
    level > 0 && shadows_beside_at(frame, level - 1)
}

/// Whether some level of `frame` traces its rays beside shadow rays: then the shadow queue
/// has a half per level parity.
fn shadows_beside(frame: &FrameSpec) -> bool {
    (0..=frame.traced_depth()).any(|level| shadows_beside_at(frame, level))
}

impl WavefrontSchedule {
    /// The largest tiles whose queues, with `rays_per_pixel` entries per pixel in each ray
    /// queue, fit the device and `budget`.
    fn plan_with(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
        rays_per_pixel: u64,
    ) -> Result<FramePlan> {
        check_stream_depth(frame, "wavefront")?;
        if !device.subgroup_arithmetic {
            return Err(Error::Gpu(format!(
                "the wavefront schedule needs subgroup basic, ballot and arithmetic operations \
                 in compute shaders, which {} lacks; use --schedule megakernel",
                device.name
            )));
        }
        let shadows_per_pixel = rays_per_pixel * u64::from(frame.lights.max(1));
        // A half per level parity in the shape whose launches may read one level's shadow
        // rays while they queue the next level's (shadow_slot in
        // glsl/wavefront/wavefront.glsl, which takes the halves in that shape at any depth).
        let halves =
            frame.traces_shadows_beside() && frame.features.shadows && frame.traced_depth() >= 1;
        let shadow_halves = if halves { 2 } else { 1 };
        let per_pixel = [
            (
                Binding::RayQueues,
                2 * rays_per_pixel * frame.precision.queued_ray_bytes(),
            ),
            (
                Binding::ShadowQueue,
                shadow_halves * shadows_per_pixel * frame.precision.shadow_ray_bytes(),
            ),
            // One entry of the shadow queue, a u32, per shadow ray at most.
            (Binding::ShadowsToSort, shadows_per_pixel * 4),
            (Binding::Accumulator, ACCUMULATOR_PIXEL_BYTES),
            (Binding::FrameBuffer, PIXEL_BYTES),
        ];
        // Queue capacities travel as u32 push constants.
        let what = format!("ray queues ({rays_per_pixel} rays)");
        let needs = TileNeeds {
            what: &what,
            per_pixel: &per_pixel,
            fixed: &[(Binding::QueueState, QUEUE_STATE_BYTES)],
            most_pixels: u64::from(u32::MAX) / shadows_per_pixel,
            texel_reads: frame.memory == SceneMemory::Uniform,
        };
        let tiling = plan_tiles(device, frame.pixels(), budget, needs)?;
        let levels = u64::from(frame.traced_depth()) + 1;
        // `trace` or `trace_shadow` at every level; `shadow` at every level whose shadow
        // rays are not traced beside the next level's, and `shadow_sorted` after it where
        // the frame launches it.
        let shadow_kernels = [&SHADOW, &SHADOW_SORTED]
            .into_iter()
            .filter(|&k| self.launches(k, frame))
            .count() as u64;
        let levels_with_shadow_launches = (0..=frame.traced_depth())
            .filter(|&level| !shadows_beside_at(frame, level))
            .count() as u64;
        let shadow_launches = shadow_kernels * levels_with_shadow_launches;
        Ok(FramePlan {
            launches: tiling.tiles * u64::from(frame.samples) * (2 + levels + shadow_launches),
            queue_rays_per_pixel: rays_per_pixel,
            tile_pixels: tiling.tile_pixels,
            tiles: tiling.tiles,
            buffers: tiling.buffers,
        })
    }
}

impl Schedule for WavefrontSchedule {
    fn name(&self) -> &'static str {
        "wavefront"
    }

    fn kernels(&self) -> &'static [&'static KernelDecl] {
        &KERNELS
    }

    fn ray_kernel(&self) -> &'static KernelDecl {
        &TRACE
    }

    /// `shadow` where there are shadow rays; `shadow_sorted` after it where the shape sorts
    /// crossings apart (else `shadow` sorts its own) and a shadow ray can cross a surface
    /// and go on: where none can, its first crossing stops it and nothing is to be sorted;
    /// `trace_shadow` where the shape traces shadow rays beside the next level's rays.
    fn launches(&self, kernel: &'static KernelDecl, frame: &FrameSpec) -> bool {
        if kernel.is(&TRACE_SHADOW) {
            shadows_beside(frame)
        } else if kernel.is(&SHADOW) {
            frame.features.shadows
        } else if kernel.is(&SHADOW_SORTED) {
            // `shadows_cross` holds only where there are shadow rays.
            frame.features.shadows_cross && frame.shape.sorts_shadows_apart()
        } else {
            true
        }
    }

    fn plan(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
    ) -> Result<FramePlan> {
        // Without a hit that spawns two rays, each pixel has at most one ray per level.
        let rays_per_pixel = if frame.features.branching { 2 } else { 1 };
        self.plan_with(device, frame, budget, rays_per_pixel)
    }

    fn grow(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
        plan: &FramePlan,
    ) -> Option<Result<FramePlan>> {
        // A level holds at most 2^level rays per pixel: past that, more room cannot help.
        let most = 1u64 << frame.traced_depth().min(RAY_LEVELS - 2);
        (plan.queue_rays_per_pixel < most)
            .then(|| self.plan_with(device, frame, budget, plan.queue_rays_per_pixel * 2))
    }

    /// One invocation per ray and per shadow ray, of `trace` and `shadow` or, for the rays
    /// and shadow rays traced side by side, of `trace_shadow`.
    fn indirect_invocations(
        &self,
        kernel: &'static KernelDecl,
        counts: &FrameCounts,
        frame: &FrameSpec,
    ) -> u64 {
        let levels = counts.rays.levels.iter().zip(0u32..);
        let traced = |l: &RayCounts| l.primary + l.reflected + l.refracted;
        if kernel.is(&TRACE) {
            levels
                .filter(|&(_, level)| !traced_beside_shadows(frame, level))
                .map(|(l, _)| traced(l))
                .sum()
        } else if kernel.is(&TRACE_SHADOW) {
            levels
                .map(|(l, level)| {
                    let rays = if traced_beside_shadows(frame, level) {
                        traced(l)
                    } else {
                        0
                    };
                    let shadows = if shadows_beside_at(frame, level) {
                        l.shadow
                    } else {
                        0
                    };
                    rays + shadows
                })
                .sum()
        } else if kernel.is(&SHADOW) {
            levels
                .filter(|&(_, level)| !shadows_beside_at(frame, level))
                .map(|(l, _)| l.shadow)
                .sum()
        } else {
            0
        }
    }

    /// Every queued ray takes one invocation, of `trace` or of `trace_shadow`.
    fn ray_slots(&self, _trace_invocations: u64, counts: &FrameCounts, _frame: &FrameSpec) -> u64 {
        let r = counts.rays.total();
        r.primary + r.reflected + r.refracted
    }

    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()> {
        let capacity = |n: u64| u32::try_from(n).map_err(|_| Error::Gpu(format!("{n} rays")));
        for (tile, tile_start, tile_pixels) in plan.tile_spans(frame.pixels()) {
            let queue = tile_pixels * plan.queue_rays_per_pixel;
            let push = |level: u32, sample_index: u32| -> Result<StepParams> {
                Ok(StepParams {
                    tile_start: tile_start as u32,
                    tile_pixels: tile_pixels as u32,
                    level,
                    queue_capacity: capacity(queue)?,
                    shadow_capacity: capacity(queue * u64::from(frame.lights.max(1)))?,
                    sample_index,
                    ..StepParams::zeroed()
                })
            };
            let label = |level: u32| LaunchLabel { level, tile };
            for sample in 0..frame.samples {
                // `generate` zeroes the queue state, one invocation per word.
                let generate = u64::from(QUEUE_STATE_WORDS);
                recording.dispatch(&GENERATE, &push(0, sample)?, generate, label(0))?;
                for level in 0..=frame.traced_depth() {
                    let step = push(level, sample)?;
                    let tracer = if traced_beside_shadows(frame, level) {
                        &TRACE_SHADOW
                    } else {
                        &TRACE
                    };
                    recording.dispatch_indirect(tracer, &step, trace_args(level), label(level))?;
                    if shadows_beside_at(frame, level) {
                        // The next level's launch traces them.
                        continue;
                    }
                    if self.launches(&SHADOW, frame) {
                        let at = shadow_args(level);
                        recording.dispatch_indirect(&SHADOW, &step, at, label(level))?;
                    }
                    if self.launches(&SHADOW_SORTED, frame) {
                        let at = sorted_args(level);
                        recording.dispatch_indirect(&SHADOW_SORTED, &step, at, label(level))?;
                    }
                }
                recording.dispatch(&RESOLVE, &push(0, sample)?, tile_pixels, label(0))?;
            }
            recording.copy_tile_to_readback(tile_start, tile_pixels)?;
        }
        Ok(())
    }
}
