//! The thesis schedule (SPEC section 2, Table 5.1): six kernels, per-pixel hit and colour
//! stacks in place of recursion, and the host walking the full ray tree of depth `d` in
//! preorder, one launch per step for every pixel of a tile, with a barrier between
//! launches.

mod tiles;
pub mod walk;

use super::engine::{FrameRecording, LaunchLabel};
use super::layout::{Binding, StepParams, PIXEL_BYTES};
use super::schedule::{FramePlan, Schedule};
use crate::scene::RenderSettings;
use crate::vk::{Access, DeviceInfo};
use crate::{Error, Result};
pub use tiles::{bytes_per_pixel, launches_per_tile, plan_tiles, MAX_THESIS_DEPTH};
use walk::{thesis_walk, ThesisKernel};

/// The thesis's schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThesisSchedule;

const KERNELS: [&str; 6] = [
    ThesisKernel::PrimRays.name(),
    ThesisKernel::FindIntersection.name(),
    ThesisKernel::DirectLight.name(),
    ThesisKernel::ContinueRay.name(),
    ThesisKernel::IndirectLight.name(),
    ThesisKernel::FinalColor.name(),
];

impl Schedule for ThesisSchedule {
    fn name(&self) -> &'static str {
        "thesis"
    }

    fn kernel_folder(&self) -> &'static str {
        "thesis"
    }

    fn kernels(&self) -> &'static [&'static str] {
        &KERNELS
    }

    fn ray_kernel(&self) -> &'static str {
        ThesisKernel::FindIntersection.name()
    }

    fn plan(
        &self,
        device: &DeviceInfo,
        settings: &RenderSettings,
        budget: Option<u64>,
    ) -> Result<FramePlan> {
        if settings.depth > MAX_THESIS_DEPTH {
            return Err(Error::Invalid(format!(
                "depth {}: the thesis schedule walks the full ray tree ({} kernel launches per \
                 tile) and accepts depths up to {MAX_THESIS_DEPTH}",
                settings.depth,
                launches_per_tile(settings.depth)
            )));
        }
        plan_tiles(
            device,
            settings.pixel_count() as u64,
            settings.depth,
            budget,
        )
    }

    fn record(
        &self,
        frame: &mut FrameRecording<'_>,
        settings: &RenderSettings,
        plan: &FramePlan,
    ) -> Result<()> {
        let pixels = settings.pixel_count() as u64;
        let walk = thesis_walk(settings.depth);
        for tile in 0..plan.tiles {
            let tile_start = tile * plan.tile_pixels;
            let tile_pixels = plan.tile_pixels.min(pixels - tile_start);
            for launch in &walk {
                let push = StepParams {
                    slot: launch.slot,
                    color_pos: launch.color_pos,
                    tile_start: tile_start as u32,
                    tile_pixels: tile_pixels as u32,
                    leaf: u32::from(launch.leaf),
                    ray_kind: launch.ray as u32,
                };
                let label = LaunchLabel {
                    level: launch.level,
                    tile: tile as u32,
                };
                frame.dispatch(launch.kernel.name(), &push, tile_pixels, label)?;
                // Every launch reads what the one before it wrote (stacks, frame buffer).
                frame.barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
            }
            // final_color's tile goes to its place in the host-visible frame ...
            frame.barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)?;
            frame.copy_to_readback(
                Binding::FrameBuffer,
                0,
                tile_start * PIXEL_BYTES,
                tile_pixels * PIXEL_BYTES,
            )?;
            // ... before the next tile's final_color overwrites the tile frame buffer.
            frame.barrier(Access::TRANSFER_READ, Access::COMPUTE_READ_WRITE)?;
        }
        Ok(())
    }
}
