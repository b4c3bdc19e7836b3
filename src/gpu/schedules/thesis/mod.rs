//! The thesis schedule (SPEC section 2, Table 5.1): six kernels, per-pixel hit and colour
//! stacks in place of recursion, and the host walking the full ray tree of depth `d` in
//! preorder, one launch per step for every pixel of a tile, with a barrier between
//! launches. In the CPU shape a launch below the root covers only the workgroups where
//! its node has a ray, from lists the kernels keep (glsl/thesis/live_groups.glsl).

mod tiles;
pub mod walk;

use crate::gpu::layout::StepParams;
use crate::gpu::schedule::{
    FrameCounts, FramePlan, FrameRecording, FrameSpec, KernelDecl, LaunchLabel, Schedule,
};
use crate::vk::DeviceInfo;
use crate::{Error, Result};
pub use tiles::{bytes_per_pixel, launches_per_tile, plan_tiles, MAX_THESIS_DEPTH};
use walk::{thesis_walk, ThesisKernel};

/// The thesis's schedule.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThesisSchedule;

impl Schedule for ThesisSchedule {
    fn name(&self) -> &'static str {
        "thesis"
    }

    fn kernels(&self) -> &'static [&'static KernelDecl] {
        &walk::KERNELS
    }

    fn ray_kernel(&self) -> &'static KernelDecl {
        ThesisKernel::FindIntersection.decl()
    }

    fn plan(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
    ) -> Result<FramePlan> {
        let depth = frame.traced_depth();
        if depth > MAX_THESIS_DEPTH {
            return Err(Error::Invalid(format!(
                "depth {depth}: the thesis schedule walks the full ray tree ({} kernel \
                 launches per tile) and accepts depths up to {MAX_THESIS_DEPTH}; the \
                 megakernel and wavefront schedules go to 64",
                match launches_per_tile(depth) {
                    u64::MAX => "more than 2^64".to_owned(),
                    n => n.to_string(),
                }
            )));
        }
        let texel_reads = frame.memory == crate::gpu::SceneMemory::Uniform;
        let mut plan = plan_tiles(
            device,
            frame.pixels(),
            depth,
            frame.precision,
            budget,
            texel_reads,
            frame.shape.launches_live_groups(),
        )?;
        plan.launches *= u64::from(frame.samples);
        Ok(plan)
    }

    fn indirect_invocations(
        &self,
        kernel: &'static KernelDecl,
        counts: &FrameCounts,
        _frame: &FrameSpec,
    ) -> u64 {
        let group = u64::from(crate::constants::WORKGROUP_WIDTH);
        let (inner, leaf) = (counts.inner_groups, counts.leaf_groups);
        match ThesisKernel::ALL.into_iter().find(|k| k.decl().is(kernel)) {
            Some(ThesisKernel::FindIntersection | ThesisKernel::DirectLight) => {
                group * (inner + leaf)
            }
            Some(ThesisKernel::ContinueRay | ThesisKernel::IndirectLight) => group * inner,
            _ => 0,
        }
    }

    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()> {
        let walk = thesis_walk(frame.traced_depth());
        let live_groups = frame.shape.launches_live_groups();
        for (tile, tile_start, tile_pixels) in plan.tile_spans(frame.pixels()) {
            for sample_index in 0..frame.samples {
                for launch in &walk {
                    let push = StepParams {
                        slot: launch.slot,
                        color_pos: launch.color_pos,
                        tile_start: tile_start as u32,
                        tile_pixels: tile_pixels as u32,
                        level: launch.level,
                        ray_kind: launch.ray as u32,
                        queue_capacity: 0,
                        shadow_capacity: 0,
                        sample_index,
                        node: launch.node,
                        tree_depth: frame.traced_depth(),
                    };
                    let label = LaunchLabel {
                        level: launch.level,
                        tile,
                    };
                    let kernel = launch.kernel.decl();
                    if live_groups && launch.level > 0 {
                        // The workgroups on the node's list (glsl/thesis/live_groups.glsl).
                        let sizes = 4 * 3 * u64::from(launch.node);
                        recording.dispatch_indirect(kernel, &push, sizes, label)?;
                    } else {
                        recording.dispatch(kernel, &push, tile_pixels, label)?;
                    }
                }
            }
            recording.copy_tile_to_readback(tile_start, tile_pixels)?;
        }
        Ok(())
    }
}
