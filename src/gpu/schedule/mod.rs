//! What a schedule is, and everything it works with: a schedule names its kernels
//! ([`KernelDecl`], with the resources each touches), plans a frame's memory ([`tiles`]: the
//! tiles and the buffers they need) and records its dispatches into a [`FrameRecording`],
//! which places the barriers the kernels' accesses call for. The engine does the rest
//! (pipelines, scene and frame buffers, timestamps, ray counters, submission, readback).
//!
//! This module sits below the schedules (`gpu::schedules`), which import it and nothing of
//! each other's; the registry that constructs them sits above them.

mod kernel;
mod recording;
pub mod tiles;

pub use kernel::KernelDecl;
pub use recording::{
    FramePipelines, FrameRecording, LaunchLabel, Mark, Quantizer, RecordedFrame, TileOutput,
};

use super::layout::{Binding, Precision};
use crate::constants::{MAX_STREAM_DEPTH, SHADOWS_BESIDE_MOST_PIXELS};
use crate::render::RayStats;
use crate::scene::{Features, RenderSettings};
use crate::vk::DeviceInfo;
use crate::{Error, Result};

/// A frame-owned buffer the schedule needs, bound at `binding`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PlannedBuffer {
    pub binding: Binding,
    pub bytes: u64,
}

/// What one frame is asked to do: the settings, the effects its scene calls for at them
/// (with the effective depth, which schedules trace to, and the cutoff), the lights, the
/// precision the kernels compute in and the samples per pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameSpec {
    pub settings: RenderSettings,
    pub features: Features,
    pub lights: u32,
    /// Spheres and triangles of the scene.
    pub objects: u32,
    pub precision: Precision,
    /// Samples per pixel: every schedule records each tile's work once per sample, and
    /// the pixel's writer adds the sample in (`store_sample` in camera.glsl).
    pub samples: u32,
    /// How rays find what they meet: the scene was prepared with it.
    pub accel: crate::bvh::Accel,
    /// Nodes of the scene's BVH (0 without one), for bounds on a search's loop turns.
    pub bvh_nodes: u64,
    /// The shapes of loop and kernel the kernels take.
    pub shape: KernelShape,
    /// Where the kernels read the scene's arrays, and so how they read the queues.
    pub memory: crate::gpu::SceneMemory,
}

/// The shapes of loop and kernel that suit how a device runs a subgroup's lanes: the same
/// work, the same bits, in the order the device pays least for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum KernelShape {
    /// A CPU driver (llvmpipe) runs a subgroup as one SIMD vector and pays, every turn of a
    /// loop, for all of its body whichever lanes take it: the BVH's walk takes a loop per
    /// kind of step (`SPEC_WALK_BY_STEPS`), the wavefront sorts the few shadow rays that
    /// need it in a kernel of its own (`SPEC_SHADOWS_SORTED_APART`), and the thesis
    /// schedule launches a node only where it has rays (`SPEC_LIVE_GROUPS`).
    Cpu,
    /// A GPU skips what no lane of a warp takes and pays for more loops and launches
    /// instead: one loop for the walk, `shadow` sorts its own rays' crossings and runs
    /// beside the next level's `trace` (`SPEC_SHADOWS_BESIDE_TRACE`), and the thesis
    /// schedule launches every node for every pixel.
    Gpu,
}

impl KernelShape {
    pub const ALL: [KernelShape; 2] = [KernelShape::Cpu, KernelShape::Gpu];

    /// The shape that suits `device`.
    pub fn of(device: &DeviceInfo) -> KernelShape {
        if device.is_cpu() {
            KernelShape::Cpu
        } else {
            KernelShape::Gpu
        }
    }

    /// The BVH's walk takes a loop per kind of step (`SPEC_WALK_BY_STEPS`), else one loop.
    pub fn walks_by_steps(self) -> bool {
        self == KernelShape::Cpu
    }

    /// The wavefront walks again the shadow rays whose crossings must be sorted in
    /// `shadow_sorted`, launched after every `shadow` (`SPEC_SHADOWS_SORTED_APART`), else
    /// `shadow` does.
    pub fn sorts_shadows_apart(self) -> bool {
        self == KernelShape::Cpu
    }

    /// The wavefront traces each level's shadow rays in the launch that traces the next
    /// level's rays (`SPEC_SHADOWS_BESIDE_TRACE`, wavefront/trace_shadow.comp), else in a
    /// launch of their own after the level's: a GPU keeps both kinds of work side by side,
    /// where a CPU driver gives each thread a fixed half of a launch and gains nothing.
    pub fn traces_shadows_beside(self) -> bool {
        self == KernelShape::Gpu
    }

    /// The thesis schedule launches each node below the root of its walk only for the
    /// workgroups where the node's ray was spawned in some pixel (`SPEC_LIVE_GROUPS`, by
    /// indirect dispatch), else for every pixel of the tile, as the thesis did: on a CPU
    /// driver a slot without a ray costs its invocation what a traced one does.
    pub fn launches_live_groups(self) -> bool {
        self == KernelShape::Cpu
    }

    pub fn name(self) -> &'static str {
        match self {
            KernelShape::Cpu => "cpu",
            KernelShape::Gpu => "gpu",
        }
    }
}

impl std::str::FromStr for KernelShape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        KernelShape::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("`{s}` is not a kernel shape: cpu or gpu"))
    }
}

impl FrameSpec {
    /// The depth the schedule traces: the deepest level a ray can reach.
    pub fn traced_depth(&self) -> u32 {
        self.features.effective_depth
    }

    pub fn pixels(&self) -> u64 {
        self.settings.pixel_count() as u64
    }

    /// Whether the wavefront traces shadow rays beside the next level's rays
    /// (`SPEC_SHADOWS_BESIDE_TRACE`): where the shape does (`KernelShape`) and the frame
    /// has at most `SHADOWS_BESIDE_MOST_PIXELS` pixels. Past that its launches are long
    /// enough that the barriers between them cost less than the two kernels lose sharing
    /// one launch (docs/BENCHMARKS.md, "A level's shadow rays beside the next level's
    /// rays").
    pub fn traces_shadows_beside(&self) -> bool {
        self.shape.traces_shadows_beside() && self.pixels() <= SHADOWS_BESIDE_MOST_PIXELS
    }
}

/// How a frame is cut into tiles and what memory each tile uses; frames with equal plans
/// reuse the same buffers.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FramePlan {
    /// Pixels per tile (the last tile may have fewer), in row-major order.
    pub tile_pixels: u64,
    pub tiles: u64,
    /// The per-tile buffers (stacks, queues, the tile's frame buffer).
    pub buffers: Vec<PlannedBuffer>,
    /// Kernel launches the whole frame records, every sample's (sizes its timestamp pool).
    pub launches: u64,
    /// Entries per pixel of the tile in each ray queue (0: the schedule has none).
    pub queue_rays_per_pixel: u64,
}

impl FramePlan {
    /// Bytes planned for `binding` (0 when the schedule does not use it).
    pub fn bytes(&self, binding: Binding) -> u64 {
        self.buffers
            .iter()
            .filter(|b| b.binding == binding)
            .map(|b| b.bytes)
            .sum()
    }

    /// Every tile of a frame of `pixels`: its number, its first pixel and its pixels.
    pub fn tile_spans(&self, pixels: u64) -> impl Iterator<Item = (u32, u64, u64)> + '_ {
        (0..self.tiles).map(move |tile| {
            let start = tile * self.tile_pixels;
            (tile as u32, start, self.tile_pixels.min(pixels - start))
        })
    }

    /// Bytes of every per-tile buffer together.
    pub fn tile_bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.bytes).sum()
    }
}

/// Refuses depths past what the stack and queue schedules keep counters for.
pub fn check_stream_depth(frame: &FrameSpec, schedule: &str) -> Result<()> {
    if frame.traced_depth() > MAX_STREAM_DEPTH {
        return Err(Error::Invalid(format!(
            "depth {}: the {schedule} schedule accepts depths up to {MAX_STREAM_DEPTH}",
            frame.traced_depth()
        )));
    }
    Ok(())
}

/// What a frame's kernels counted: its rays, and the workgroups the thesis schedule
/// launched from its lists of live workgroups below the root of its walk (at the tree's
/// inner nodes and at its leaves), whose sizes only the GPU knew.
#[derive(Debug, Clone, Copy)]
pub struct FrameCounts<'a> {
    pub rays: &'a RayStats,
    pub inner_groups: u64,
    pub leaf_groups: u64,
}

/// A way to organise a frame's work into kernel launches.
pub trait Schedule {
    /// The name `--schedule` takes.
    fn name(&self) -> &'static str;

    /// Its kernels, in the order reports list them: the engine makes a pipeline for each
    /// that the frame launches ([`Schedule::launches`]), and the recording finds it by the
    /// kernel's declaration.
    fn kernels(&self) -> &'static [&'static KernelDecl];

    /// Whether recording `frame` launches `kernel`, one of [`Schedule::kernels`]: a
    /// pipeline no launch uses is not made (on lavapipe a large kernel's pipeline takes
    /// tens of milliseconds to make). The schedule's `record` asks the same.
    fn launches(&self, _kernel: &'static KernelDecl, _frame: &FrameSpec) -> bool {
        true
    }

    /// The kernel that traces the schedule's rays: its invocations against the rays
    /// traced say how much of the launched work was useful.
    fn ray_kernel(&self) -> &'static KernelDecl;

    /// Whether each invocation of [`Schedule::ray_kernel`] traces at most one ray (a
    /// slot that holds a ray or idles), so that rays over invocations is a share of the
    /// work; false where one invocation traces a pixel's whole tree.
    fn one_ray_per_invocation(&self) -> bool {
        true
    }

    /// The memory plan of a frame on `device`, within `budget` bytes of per-tile buffers
    /// (default: the schedule's own share of device memory); an error when the frame is
    /// beyond what the schedule can do.
    fn plan(
        &self,
        device: &DeviceInfo,
        frame: &FrameSpec,
        budget: Option<u64>,
    ) -> Result<FramePlan>;

    /// Records the frame's work: every tile's dispatches and barriers, and the copy of
    /// each tile's pixels into the frame's readback buffer.
    fn record(
        &self,
        recording: &mut FrameRecording<'_>,
        frame: &FrameSpec,
        plan: &FramePlan,
    ) -> Result<()>;

    /// A plan with more room, after a frame with `plan` raised the overflow flag (its
    /// queues could not hold the rays); `None` when the schedule has no larger plan.
    fn grow(
        &self,
        _device: &DeviceInfo,
        _frame: &FrameSpec,
        _budget: Option<u64>,
        _plan: &FramePlan,
    ) -> Option<Result<FramePlan>> {
        None
    }

    /// The schedule to render a frame with again when the driver cut this one's loops
    /// short (its cap on an invocation's loop turns): one that does less in each
    /// invocation, by the name the registry (`gpu::schedules`) knows it by. `None` where
    /// each invocation already traces one ray, so no schedule could do less.
    fn within_loop_cap(&self) -> Option<&'static str> {
        None
    }

    /// Invocations of `kernel` in its launches whose sizes the GPU wrote (indirect
    /// dispatches), from what the frame's kernels counted; 0 for the others.
    fn indirect_invocations(
        &self,
        _kernel: &'static KernelDecl,
        _counts: &FrameCounts,
        _frame: &FrameSpec,
    ) -> u64 {
        0
    }

    /// The invocations of `frame` that held a ray to trace or idled in its place (slots of
    /// [`Schedule::ray_kernel`]), given the invocations `ray_kernel` launched; rays over
    /// slots is the share of the launched work that was useful.
    fn ray_slots(
        &self,
        ray_kernel_invocations: u64,
        _counts: &FrameCounts,
        _frame: &FrameSpec,
    ) -> u64 {
        ray_kernel_invocations
    }
}
