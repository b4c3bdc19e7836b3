//! The megakernel schedule: one dispatch per tile, in which every invocation traces its
//! pixel's whole ray tree depth first with a small stack of the rays still to trace
//! (`glsl/megakernel/megakernel.comp`). Nothing but the tile's frame buffer lives in
//! device memory, and an invocation stops where the weights end, so the cost follows the
//! rays traced, not the full tree.

use bytemuck::Zeroable;

use super::engine::{FrameRecording, LaunchLabel};
use super::layout::{Binding, StepParams, PIXEL_BYTES};
use super::schedule::{
    check_stream_depth, default_tile_budget, no_tile_fits, tile_pixels, FramePlan, FrameSpec,
    PlannedBuffer, Schedule,
};
use crate::vk::{Access, DeviceInfo};
use crate::Result;

/// The megakernel schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct MegakernelSchedule;

const KERNEL: &str = "megakernel";

/// Pixels per workgroup (the kernel's `local_size_x`); tiles are multiples of it.
const GROUP: u64 = 64;

impl Schedule for MegakernelSchedule {
    fn name(&self) -> &'static str {
        "megakernel"
    }

    fn kernels(&self) -> &'static [&'static str] {
        &[KERNEL]
    }

    fn ray_kernel(&self) -> &'static str {
        KERNEL
    }

    /// A pixel's whole tree in one invocation can pass a driver's cap on loop turns where
    /// one ray's search does not: the wavefront traces one ray per invocation.
    fn within_loop_cap(&self) -> Option<&'static str> {
        Some("wavefront")
    }

    fn plan(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
    ) -> Result<FramePlan> {
        check_stream_depth(frame, "megakernel")?;
        let budget = budget.unwrap_or_else(|| default_tile_budget(device));
        let limit = [
            u64::from(device.max_storage_buffer_range) / PIXEL_BYTES,
            budget / PIXEL_BYTES,
            u64::from(device.max_workgroup_count_x) * GROUP,
        ]
        .into_iter()
        .min()
        .unwrap_or(0);
        let pixels = frame.pixels();
        let tile_pixels = tile_pixels(pixels, limit, GROUP);
        if tile_pixels == 0 {
            return Err(no_tile_fits(
                device,
                "frame-buffer values",
                &[(Binding::FrameBuffer, PIXEL_BYTES)],
                GROUP,
                budget,
            ));
        }
        let tiles = pixels.div_ceil(tile_pixels);
        Ok(FramePlan {
            tile_pixels,
            tiles,
            buffers: vec![PlannedBuffer {
                binding: Binding::FrameBuffer,
                bytes: tile_pixels * PIXEL_BYTES,
            }],
            launches: tiles * u64::from(frame.samples),
            queue_rays_per_pixel: 0,
        })
    }

    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()> {
        let pixels = frame.pixels();
        for tile in 0..plan.tiles {
            let tile_start = tile * plan.tile_pixels;
            let tile_pixels = plan.tile_pixels.min(pixels - tile_start);
            let label = LaunchLabel {
                level: 0,
                tile: tile as u32,
            };
            for sample_index in 0..frame.samples {
                let push = StepParams {
                    tile_start: tile_start as u32,
                    tile_pixels: tile_pixels as u32,
                    sample_index,
                    ..StepParams::zeroed()
                };
                recording.dispatch(KERNEL, &push, tile_pixels, label)?;
                // The next sample adds to what this one wrote.
                recording.barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
            }
            recording.copy_tile_to_readback(tile_start, tile_pixels)?;
        }
        Ok(())
    }
}
