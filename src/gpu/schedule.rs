//! What a schedule is: the way a frame's rays are organised into kernel launches. A
//! schedule names its kernels, plans a frame's memory (tiles and the buffers it needs),
//! and records its dispatches into a [`FrameRecording`]; the engine does the rest
//! (pipelines, scene and frame buffers, timestamps, ray counters, submission, readback).
//! Nothing outside a schedule's module knows its kernel names.

use super::engine::FrameRecording;
use super::layout::{Binding, Precision};
use super::megakernel::MegakernelSchedule;
use super::thesis::ThesisSchedule;
use super::wavefront::WavefrontSchedule;
use crate::constants::{
    LOOP_GUARD_TURNS, MAX_SORTED_CROSSINGS, MAX_STREAM_DEPTH, OBJECTS_PER_TURN,
};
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
}

impl FrameSpec {
    /// The depth the schedule traces: the deepest level a ray can reach.
    pub fn traced_depth(&self) -> u32 {
        self.features.effective_depth
    }

    pub fn pixels(&self) -> u64 {
        self.settings.pixel_count() as u64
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

    /// Bytes of every per-tile buffer together.
    pub fn tile_bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.bytes).sum()
    }
}

/// Pixels per tile for a frame of `pixels` whose tiles may hold at most `limit`: the whole
/// frame when it fits, else the largest multiple of `group` (the kernels' workgroup width)
/// within the limit; 0 when not even one group fits.
pub fn tile_pixels(pixels: u64, limit: u64, group: u64) -> u64 {
    if pixels <= limit {
        pixels
    } else {
        limit / group * group
    }
}

/// The bytes of per-tile buffers a frame may use when the caller sets no budget: half of
/// what the device may use (its reported memory budget, else its largest device-local
/// heap), which leaves the rest to the scene, the frame's readback and other programs.
pub fn default_tile_budget(device: &DeviceInfo) -> u64 {
    device.usable_bytes() / 2
}

/// The refusal of a frame whose smallest tile (`group` pixels, each with `per_pixel`
/// bytes in each of the tile's buffers, of `what`) fits neither `budget` nor the device's
/// largest storage buffer: the request is too large for this device, whatever the tiling,
/// and says so with numbers.
pub(super) fn no_tile_fits(
    device: &DeviceInfo,
    what: &str,
    per_pixel: &[(Binding, u64)],
    group: u64,
    budget: u64,
) -> Error {
    let all: u64 = per_pixel.iter().map(|(_, b)| b).sum();
    let largest = per_pixel.iter().map(|(_, b)| *b).max().unwrap_or(0);
    let smallest = group * all;
    let range = u64::from(device.max_storage_buffer_range);
    let why = if smallest > budget {
        format!("the memory budget of {budget} bytes")
    } else {
        format!(
            "the largest storage buffer of {} ({range} bytes; one of its buffers takes {} \
             bytes)",
            device.name,
            group * largest
        )
    };
    Error::TooLarge(format!(
        "one pixel's {what} take {all} bytes, and the smallest tile ({group} pixels) \
         {smallest} bytes, more than {why}; lower the depth (or the lights, for queues), raise \
         --tile-budget, or use another device"
    ))
}

/// Refuses depths past what the stack and queue schedules keep counters for.
pub(super) fn check_stream_depth(frame: &FrameSpec, schedule: &str) -> Result<()> {
    if frame.traced_depth() > MAX_STREAM_DEPTH {
        return Err(Error::Invalid(format!(
            "depth {}: the {schedule} schedule accepts depths up to {MAX_STREAM_DEPTH}",
            frame.traced_depth()
        )));
    }
    Ok(())
}

/// A way to organise a frame's work into kernel launches.
pub trait Schedule {
    /// The name `--schedule` takes.
    fn name(&self) -> &'static str;

    /// The folder under `glsl/` that holds its kernels: by default its name.
    fn kernel_folder(&self) -> &'static str {
        self.name()
    }

    /// Its kernels (file names in `kernel_folder`), in the order reports list them.
    fn kernels(&self) -> &'static [&'static str];

    /// The kernel with one invocation per ray the schedule may trace: its invocations
    /// against the rays traced say how much of the launched work was useful.
    fn ray_kernel(&self) -> &'static str;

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
    /// invocation. `None` where each invocation already traces one ray, so no schedule
    /// could do less.
    fn within_loop_cap(&self) -> Option<&'static str> {
        None
    }

    /// Invocations of `kernel` in a frame that traced `rays`, for kernels whose sizes the
    /// GPU wrote (indirect dispatches); 0 for the others.
    fn indirect_invocations(&self, _kernel: &str, _rays: &RayStats) -> u64 {
        0
    }
}

/// The names `--schedule` accepts; `auto` picks one of the others for each frame
/// ([`pick`]).
pub const SCHEDULES: [&str; 4] = ["auto", "megakernel", "wavefront", "thesis"];

/// The schedule `auto` picks for a frame, by the rule docs/gpu.md gives with its
/// measurements (docs/BENCHMARKS.md): the wavefront where a hit can spawn two rays,
/// secondary rays exist (effective depth 1 or more) and each ray has enough objects to
/// test to outweigh the queues' launches and traffic, since its queues keep the
/// invocations that still have rays together while the megakernel's idle beside the
/// busiest pixel of their group; the megakernel otherwise (ray casting, one ray per
/// level, a handful of objects), where it is one launch with no queue traffic, and on a
/// device without the subgroup operations the wavefront needs.
///
/// On a driver that caps an invocation's loop turns (`loop_cap`, llvmpipe's 65 535:
/// `gpu::loop_cap`), the megakernel is picked only where a bound on one invocation's
/// turns ([`megakernel_turns`]) is within the cap: else the wavefront, whose invocations
/// trace one ray each.
///
/// `subgroups`: the device has the subgroup operations (`DeviceInfo::subgroup_arithmetic`).
pub fn pick(frame: &FrameSpec, subgroups: bool, loop_cap: Option<u32>) -> &'static str {
    if !subgroups {
        return "megakernel";
    }
    let branching_work = frame.features.branching
        && frame.traced_depth() >= AUTO_WAVEFRONT_DEPTH
        && frame.objects >= AUTO_WAVEFRONT_OBJECTS;
    let past_the_cap = loop_cap.is_some_and(|cap| {
        megakernel_turns(frame, frugal_loops(frame, loop_cap))
            .saturating_add(u64::from(LOOP_GUARD_TURNS))
            > u64::from(cap)
    });
    if branching_work || past_the_cap {
        "wavefront"
    } else {
        "megakernel"
    }
}

/// Objects from which, on a driver that caps loop turns, the searches spend as few turns
/// as they can ([`frugal_loops`]): below it a search takes at most this many turns, a
/// quarter of llvmpipe's cap, and the longer loop bodies would cost more than they save
/// (12% on the knot's 4355 objects by brute force on lavapipe, docs/BENCHMARKS.md).
pub const FRUGAL_FROM_OBJECTS: u32 = 16_384;

/// Whether `frame`'s kernels are specialized to spend as few loop turns as they can
/// (`SPEC_FRUGAL_LOOPS`): on a driver that caps them, for scenes of
/// [`FRUGAL_FROM_OBJECTS`] objects or more.
pub fn frugal_loops(frame: &FrameSpec, loop_cap: Option<u32>) -> bool {
    loop_cap.is_some() && frame.objects >= FRUGAL_FROM_OBJECTS
}

/// Loop turns of the f64 highlight's power by squaring (up to 2^16), with the turn that
/// finds it done.
const POWER_TURNS: u64 = 17 + 1;

/// Loop turns a BVH walk may take per node it visits: the node's own turn, and for each of
/// its two children a leaf loop of up to `bvh::MAX_EQUAL_LEAF` objects and the turn
/// that ends it, each object with an insertion of up to `MAX_SORTED_CROSSINGS` shadow-ray
/// crossings and the turn that ends it.
const TURNS_PER_NODE: u64 = {
    let leaf = crate::bvh::MAX_EQUAL_LEAF as u64;
    1 + 2 * (leaf + 1) + 2 * leaf * (MAX_SORTED_CROSSINGS as u64 + 1)
};

/// An upper bound on the loop turns one megakernel invocation takes for `frame` (one
/// pixel's whole tree). A search by brute force takes the same turns for every ray: one
/// per object, or with `frugal` loops `objects / OBJECTS_PER_TURN` batches and at most
/// `OBJECTS_PER_TURN - 1` single objects. A BVH walk visits each node at most once in every
/// lane of a SIMD vector, and the vector takes a turn while any lane has a node to visit,
/// so its turns are at most the nodes times [`TURNS_PER_NODE`]: loose, and tight enough for
/// small trees. Every loop also takes one turn more than it counts, the turn that finds
/// it done (a SIMD vector runs it with every lane masked off; `gpu::loop_cap` measures it).
pub fn megakernel_turns(frame: &FrameSpec, frugal: bool) -> u64 {
    let objects = u64::from(frame.objects);
    let search = match frame.accel {
        crate::bvh::Accel::Bvh => frame
            .bvh_nodes
            .saturating_mul(TURNS_PER_NODE)
            .saturating_add(1),
        crate::bvh::Accel::None if frugal => {
            let batch = u64::from(OBJECTS_PER_TURN);
            (objects / batch + 1) + batch
        }
        crate::bvh::Accel::None => objects + 1,
    };
    let depth = frame.traced_depth();
    let rays = if frame.features.branching {
        1u64.checked_shl(depth + 1).map_or(u64::MAX, |n| n - 1)
    } else {
        u64::from(depth) + 1
    };
    let lights = u64::from(frame.lights);
    // The stack loop's turn, the ray's search, the lights loop, and each light's search
    // and highlight; saturating throughout, since a bound past u64 is past every cap.
    let per_ray = search
        .saturating_add(lights + 2)
        .saturating_add(lights.saturating_mul(search.saturating_add(POWER_TURNS)));
    rays.saturating_mul(per_ray).saturating_add(1)
}

/// The objects from which `auto` picks the wavefront for branching trees: the thesis's
/// example (3 objects) ran 2.4x faster as a megakernel on the H100, every thesis scene of
/// 50 objects or more 1.2-1.5x faster as a wavefront.
pub const AUTO_WAVEFRONT_OBJECTS: u32 = 16;

/// The effective depth from which `auto` picks the wavefront for branching trees.
pub const AUTO_WAVEFRONT_DEPTH: u32 = 1;

/// The schedule called `name` (not `auto`, which the renderer resolves per frame).
pub fn schedule(name: &str) -> Result<Box<dyn Schedule>> {
    match name {
        "thesis" => Ok(Box::new(ThesisSchedule)),
        "megakernel" => Ok(Box::new(MegakernelSchedule)),
        "wavefront" => Ok(Box::new(WavefrontSchedule)),
        _ => Err(Error::Invalid(format!(
            "unknown schedule `{name}`; the schedules are {}",
            SCHEDULES.join(", ")
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(branching: bool, effective_depth: u32, objects: u32) -> FrameSpec {
        FrameSpec {
            settings: RenderSettings {
                width: 8,
                height: 8,
                depth: 4,
            },
            features: Features {
                reflection: true,
                refraction: branching,
                shadows: true,
                specular: true,
                branching,
                depth: 4,
                effective_depth,
                cutoff: 0.0,
            },
            lights: 1,
            objects,
            accel: crate::bvh::Accel::Bvh,
            precision: Precision::F32,
            samples: 1,
            bvh_nodes: 3,
        }
    }

    #[test]
    fn auto_picks_the_wavefront_only_for_branching_trees_of_enough_objects() {
        assert_eq!(pick(&frame(true, 4, 111), true, None), "wavefront");
        assert_eq!(
            pick(&frame(true, 4, 111), false, None),
            "megakernel",
            "no subgroups"
        );
        assert_eq!(
            pick(&frame(false, 4, 111), true, None),
            "megakernel",
            "one ray per level"
        );
        assert_eq!(
            pick(&frame(true, 0, 111), true, None),
            "megakernel",
            "ray casting"
        );
        assert_eq!(
            pick(&frame(true, 4, 3), true, None),
            "megakernel",
            "a handful of objects"
        );
    }

    #[test]
    fn under_a_loop_cap_auto_picks_the_megakernel_only_within_its_bound() {
        let brute = |branching, depth, objects| FrameSpec {
            accel: crate::bvh::Accel::None,
            ..frame(branching, depth, objects)
        };
        // One ray per level, 4 levels, 30 000 objects and 1 light, frugal: searches of
        // 7501 + 4 turns, 4 * (1 + 7505 + 2 + (7505 + 18)) + 1.
        assert!(frugal_loops(&brute(false, 3, 30_000), Some(65_535)));
        assert_eq!(megakernel_turns(&brute(false, 3, 30_000), true), 60_125);
        let picked = |objects, cap| pick(&brute(false, 3, objects), true, Some(cap));
        assert_eq!(picked(30_000, 65_535), "megakernel");
        assert_eq!(picked(30_000, 60_126), "wavefront");
        assert_eq!(picked(30_000, 60_127), "megakernel");
        // Fewer than FRUGAL_FROM_OBJECTS: one turn per object, 4 * (1 + 301 + 2 + 319) + 1.
        assert!(!frugal_loops(&brute(false, 3, 300), Some(65_535)));
        assert!(
            !frugal_loops(&brute(false, 3, 30_000), None),
            "no cap, no frugality"
        );
        assert_eq!(megakernel_turns(&brute(false, 3, 300), false), 2493);
        assert_eq!(picked(300, 2_494), "wavefront");
        assert_eq!(picked(300, 2_495), "megakernel");
        // Branching at depth 64: no bound fits in a u64, and none overflows.
        assert_eq!(megakernel_turns(&brute(true, 64, 3000), true), u64::MAX);
        assert_eq!(
            pick(&brute(true, 64, 3000), true, Some(65_535)),
            "wavefront"
        );
        // Through a BVH of 3 nodes, ray casting with 1 light: 1 * (1 + s + 2 + (s + 18)) + 1,
        // with s = 3 * 323 + 1.
        let s = 3 * TURNS_PER_NODE + 1;
        assert_eq!(megakernel_turns(&frame(false, 0, 4), false), 22 + 2 * s);
        assert_eq!(pick(&frame(false, 0, 4), true, Some(65_535)), "megakernel");
        let big_tree = FrameSpec {
            bvh_nodes: 1000,
            ..frame(false, 0, 4)
        };
        assert_eq!(pick(&big_tree, true, Some(65_535)), "wavefront");
        assert_eq!(pick(&big_tree, true, None), "megakernel");
        // Without subgroups there is no wavefront, and the guard refuses a cut frame.
        assert_eq!(pick(&frame(false, 0, 4), false, Some(65_535)), "megakernel");
        for name in SCHEDULES.iter().filter(|&&n| n != "auto") {
            let s = schedule(name).unwrap();
            assert_eq!(
                s.within_loop_cap(),
                (*name == "megakernel").then_some("wavefront"),
                "only the megakernel traces more than a ray per invocation"
            );
            assert_eq!(schedule(name).unwrap().name(), *name);
        }
        assert!(schedule("auto").is_err() && schedule("nonesuch").is_err());
    }
}
