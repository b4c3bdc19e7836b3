//! The wavefront schedule (after pbrt-v4's GPU wavefront): the rays of one tree level at a
//! time, in queues. Per tile, `generate` zeroes the queue state; then for each level
//! `trace` intersects every queued ray (at level 0, every pixel's primary ray, made in
//! place rather than queued), adds its ambient light to its
//! pixel, queues its shadow rays and the reflected and refracted rays its material and the
//! cutoff call for into the next level's queue; `shadow` traces the shadow rays and adds
//! what reaches each light. `resolve` turns the pixels' sums into colours.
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

use super::engine::{FrameRecording, LaunchLabel};
use super::layout::{Binding, StepParams, ACCUMULATOR_PIXEL_BYTES, PIXEL_BYTES};
use super::schedule::{
    check_stream_depth, default_tile_budget, no_tile_fits, tile_pixels, FramePlan, FrameSpec,
    PlannedBuffer, Schedule,
};
use crate::constants::{QUEUE_STATE_WORDS, RAY_LEVELS};
use crate::render::RayStats;
use crate::vk::{Access, DeviceInfo};
use crate::{Error, Result};

/// The wavefront schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct WavefrontSchedule;

const GENERATE: &str = "generate";
const TRACE: &str = "trace";
const SHADOW: &str = "shadow";
const RESOLVE: &str = "resolve";
const KERNELS: [&str; 4] = [GENERATE, TRACE, SHADOW, RESOLVE];

/// Invocations per workgroup (`WAVEFRONT_GROUP`); tiles are multiples of it.
const GROUP: u64 = 64;
/// Bytes of the queue state, which does not grow with the tile.
const QUEUE_STATE_BYTES: u64 = 4 * QUEUE_STATE_WORDS as u64;

/// Word offsets in the queue state of a level's indirect dispatch sizes
/// (glsl/wavefront/wavefront.glsl).
fn trace_args(level: u32) -> u64 {
    8 * u64::from(level)
}

fn shadow_args(level: u32) -> u64 {
    8 * u64::from(level) + 4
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
        let per_pixel = [
            (
                Binding::RayQueues,
                2 * rays_per_pixel * frame.precision.queued_ray_bytes(),
            ),
            (
                Binding::ShadowQueue,
                shadows_per_pixel * frame.precision.shadow_ray_bytes(),
            ),
            (Binding::Accumulator, ACCUMULATOR_PIXEL_BYTES),
            (Binding::FrameBuffer, PIXEL_BYTES),
        ];
        let all: u64 = per_pixel.iter().map(|(_, b)| b).sum();
        let range = u64::from(device.max_storage_buffer_range);
        let budget = budget.unwrap_or_else(|| default_tile_budget(device));
        // Queue capacities travel as u32 push constants.
        let capacity_limit = u64::from(u32::MAX) / shadows_per_pixel;
        let limit = per_pixel
            .iter()
            .map(|(_, b)| range / b)
            .chain([
                budget.saturating_sub(QUEUE_STATE_BYTES) / all,
                u64::from(device.max_workgroup_count_x) * GROUP,
                capacity_limit,
            ])
            .min()
            .unwrap_or(0);
        let pixels = frame.pixels();
        let tile_pixels = tile_pixels(pixels, limit, GROUP);
        if tile_pixels == 0 {
            return Err(no_tile_fits(
                device,
                &format!("ray queues ({rays_per_pixel} rays)"),
                &per_pixel,
                GROUP,
                budget,
            ));
        }
        let tiles = pixels.div_ceil(tile_pixels);
        let mut buffers: Vec<PlannedBuffer> = per_pixel
            .iter()
            .map(|&(binding, bytes)| PlannedBuffer {
                binding,
                bytes: tile_pixels * bytes,
            })
            .collect();
        buffers.push(PlannedBuffer {
            binding: Binding::QueueState,
            bytes: QUEUE_STATE_BYTES,
        });
        let levels = u64::from(frame.traced_depth()) + 1;
        let shadow_launches = if frame.features.shadows { levels } else { 0 };
        Ok(FramePlan {
            tile_pixels,
            tiles,
            buffers,
            launches: tiles * u64::from(frame.samples) * (2 + levels + shadow_launches),
            queue_rays_per_pixel: rays_per_pixel,
        })
    }
}

impl Schedule for WavefrontSchedule {
    fn name(&self) -> &'static str {
        "wavefront"
    }

    fn kernels(&self) -> &'static [&'static str] {
        &KERNELS
    }

    fn ray_kernel(&self) -> &'static str {
        TRACE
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

    fn indirect_invocations(&self, kernel: &str, rays: &RayStats) -> u64 {
        let r = rays.total();
        match kernel {
            TRACE => r.primary + r.reflected + r.refracted,
            SHADOW => r.shadow,
            _ => 0,
        }
    }

    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()> {
        let pixels = frame.pixels();
        let capacity = |n: u64| u32::try_from(n).map_err(|_| Error::Gpu(format!("{n} rays")));
        for tile in 0..plan.tiles {
            let tile_start = tile * plan.tile_pixels;
            let tile_pixels = plan.tile_pixels.min(pixels - tile_start);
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
            let label = |level: u32| LaunchLabel {
                level,
                tile: tile as u32,
            };
            let after_write = |r: &mut FrameRecording<'_>| -> Result<()> {
                r.barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
                r.barrier(Access::COMPUTE_READ_WRITE, Access::INDIRECT_READ)
            };
            for sample in 0..frame.samples {
                // `generate` zeroes the queue state, one invocation per word.
                let generate = u64::from(QUEUE_STATE_WORDS);
                recording.dispatch(GENERATE, &push(0, sample)?, generate, label(0))?;
                after_write(recording)?;
                for level in 0..=frame.traced_depth() {
                    recording.dispatch_indirect(
                        TRACE,
                        &push(level, sample)?,
                        Binding::QueueState,
                        4 * trace_args(level),
                        label(level),
                    )?;
                    after_write(recording)?;
                    if frame.features.shadows {
                        recording.dispatch_indirect(
                            SHADOW,
                            &push(level, sample)?,
                            Binding::QueueState,
                            4 * shadow_args(level),
                            label(level),
                        )?;
                        after_write(recording)?;
                    }
                }
                recording.dispatch(RESOLVE, &push(0, sample)?, tile_pixels, label(0))?;
                // The next sample's `generate` rewrites what this one's indirect
                // dispatches read, and its `resolve` adds to this one's pixels.
                recording.barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
                recording.barrier(Access::INDIRECT_READ, Access::COMPUTE_READ_WRITE)?;
            }
            recording.copy_tile_to_readback(tile_start, tile_pixels)?;
        }
        Ok(())
    }
}
