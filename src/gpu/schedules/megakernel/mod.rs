//! The megakernel schedule: one dispatch per tile, in which every invocation traces its
//! pixel's whole ray tree depth first with a small stack of the rays still to trace
//! (`glsl/megakernel/megakernel.comp`). Nothing but the tile's frame buffer lives in
//! device memory, and an invocation stops where the weights end, so the cost follows the
//! rays traced, not the full tree.

use bytemuck::Zeroable;

use crate::gpu::layout::{Binding, StepParams, PIXEL_BYTES};
use crate::gpu::schedule::tiles::{plan_tiles, TileNeeds};
use crate::gpu::schedule::{
    check_stream_depth, FramePlan, FrameRecording, FrameSpec, KernelDecl, LaunchLabel, Schedule,
};
use crate::vk::DeviceInfo;
use crate::Result;

/// The megakernel schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct MegakernelSchedule;

static MEGAKERNEL: KernelDecl = KernelDecl {
    path: "megakernel/megakernel",
    reads: &[],
    writes: &[Binding::FrameBuffer, Binding::RayCounters],
    indirect: None,
};

static KERNELS: [&KernelDecl; 1] = [&MEGAKERNEL];

impl Schedule for MegakernelSchedule {
    fn name(&self) -> &'static str {
        "megakernel"
    }

    fn kernels(&self) -> &'static [&'static KernelDecl] {
        &KERNELS
    }

    fn ray_kernel(&self) -> &'static KernelDecl {
        &MEGAKERNEL
    }

    /// One invocation traces a pixel's whole tree.
    fn one_ray_per_invocation(&self) -> bool {
        false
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
        let needs = TileNeeds {
            what: "frame-buffer values",
            per_pixel: &[(Binding::FrameBuffer, PIXEL_BYTES)],
            fixed: &[],
            most_pixels: u64::MAX,
            texel_reads: false,
        };
        let tiling = plan_tiles(device, frame.pixels(), budget, needs)?;
        Ok(FramePlan {
            launches: tiling.tiles * u64::from(frame.samples),
            queue_rays_per_pixel: 0,
            tile_pixels: tiling.tile_pixels,
            tiles: tiling.tiles,
            buffers: tiling.buffers,
        })
    }

    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()> {
        for (tile, tile_start, tile_pixels) in plan.tile_spans(frame.pixels()) {
            let label = LaunchLabel { level: 0, tile };
            for sample_index in 0..frame.samples {
                let push = StepParams {
                    tile_start: tile_start as u32,
                    tile_pixels: tile_pixels as u32,
                    sample_index,
                    ..StepParams::zeroed()
                };
                recording.dispatch(&MEGAKERNEL, &push, tile_pixels, label)?;
            }
            recording.copy_tile_to_readback(tile_start, tile_pixels)?;
        }
        Ok(())
    }
}
