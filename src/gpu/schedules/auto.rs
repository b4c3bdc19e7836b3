//! How `auto` picks a schedule for a frame, and the bounds on loop turns the pick and the
//! kernels' specialization rest on.

use crate::constants::{LOOP_GUARD_TURNS, OBJECTS_PER_TURN};
use crate::gpu::schedule::{FrameSpec, KernelShape};

/// The schedule `auto` picks for a frame, by the rule docs/gpu.md gives with its
/// measurements (docs/BENCHMARKS.md): the wavefront where a hit can spawn two rays,
/// secondary rays exist (effective depth 1 or more) and each ray has enough objects to
/// test to outweigh the queues' launches and traffic, since its queues keep the
/// invocations that still have rays together while the megakernel's idle beside the
/// busiest pixel of their group; the megakernel otherwise (ray casting, one ray per
/// level, a handful of objects), where it is one launch with no queue traffic, and on a
/// device without the subgroup operations the wavefront needs. In the CPU shape
/// (`KernelShape::Cpu`) a handful of objects is no reason for the megakernel: a
/// driver that runs both sides of every branch (llvmpipe) pays in the megakernel for every
/// lane's place in its ray tree, and the thesis's 3-object example ran 2x faster as a
/// wavefront on lavapipe.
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
        && (frame.shape == KernelShape::Cpu || frame.objects >= AUTO_WAVEFRONT_OBJECTS);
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
/// (the `frugal` kernel variants): on a driver that caps them, for scenes of
/// [`FRUGAL_FROM_OBJECTS`] objects or more.
pub fn frugal_loops(frame: &FrameSpec, loop_cap: Option<u32>) -> bool {
    loop_cap.is_some() && frame.objects >= FRUGAL_FROM_OBJECTS
}

/// Loop turns of the f64 highlight's power by squaring (up to 2^16), with the turn that
/// finds it done.
const POWER_TURNS: u64 = 17 + 1;

/// An upper bound on the loop turns of one BVH walk through a tree of `nodes` nodes by a
/// SIMD vector of rays (glsl/common/bvh.glsl, `walk_bvh`). Each turn of the walk's outer
/// loop opens at least one node in every lane still walking, and a lane opens a node at most
/// once, so there are at most `nodes` of them; within each, the node loop takes at most
/// `nodes` turns, and each of the sphere and the triangle loop at most a node's two leaves,
/// `2 * bvh::MAX_EQUAL_LEAF` objects (one turn when none). Loose, and tight enough for
/// small trees. The frugal variants' walk, one loop of a node or an object a turn, takes at
/// most `nodes + objects` turns, within it.
fn walk_turns(nodes: u64) -> u64 {
    let leaves = 2 * crate::bvh::MAX_EQUAL_LEAF as u64;
    nodes.saturating_mul(nodes.saturating_add(1 + 2 * leaves))
}

/// An upper bound on the loop turns one megakernel invocation takes for `frame` (one
/// pixel's whole tree). A search by brute force takes the same turns for every ray: one
/// per object in a loop over the spheres and one over the triangles, or with `frugal`
/// loops `OBJECTS_PER_TURN` objects a turn and at most `OBJECTS_PER_TURN - 1` single ones
/// of each kind. Through the BVH a ray's search is a walk ([`walk_turns`]), and a shadow
/// ray's up to two (the second keeps its crossings to sort them). Every loop also takes one
/// turn more than it counts, the turn that finds it done (a SIMD vector runs it with every
/// lane masked off; `gpu::loop_cap` measures it), but a do-while, as the walk's are.
pub fn megakernel_turns(frame: &FrameSpec, frugal: bool) -> u64 {
    let objects = u64::from(frame.objects);
    let (search, shadow_search) = match frame.accel {
        crate::bvh::Accel::Bvh => {
            let walk = walk_turns(frame.bvh_nodes);
            (walk, walk.saturating_mul(2))
        }
        crate::bvh::Accel::None if frugal => {
            let batch = u64::from(OBJECTS_PER_TURN);
            let turns = objects / batch + 2 + 2 * batch;
            (turns, turns)
        }
        crate::bvh::Accel::None => (objects + 2, objects + 2),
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
        .saturating_add(lights.saturating_mul(shadow_search.saturating_add(POWER_TURNS)));
    rays.saturating_mul(per_ray).saturating_add(1)
}

/// The objects from which `auto` picks the wavefront for branching trees: the thesis's
/// example (3 objects) ran 2.4x faster as a megakernel on the H100, every thesis scene of
/// 50 objects or more 1.2-1.5x faster as a wavefront.
pub const AUTO_WAVEFRONT_OBJECTS: u32 = 16;

/// The effective depth from which `auto` picks the wavefront for branching trees.
pub const AUTO_WAVEFRONT_DEPTH: u32 = 1;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::Precision;
    use crate::gpu::schedules::{schedule, SCHEDULES};
    use crate::scene::{Features, RenderSettings};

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
                smooth: false,
                shadows_cross: branching,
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
            shape: KernelShape::Gpu,
            memory: crate::gpu::SceneMemory::Storage,
        }
    }

    fn on_cpu(frame: FrameSpec) -> FrameSpec {
        FrameSpec {
            shape: KernelShape::Cpu,
            ..frame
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
        assert_eq!(
            pick(&on_cpu(frame(true, 4, 3)), true, Some(65_535)),
            "wavefront",
            "a handful of objects on a CPU device"
        );
        assert_eq!(
            pick(&on_cpu(frame(false, 4, 3)), true, Some(65_535)),
            "megakernel",
            "one ray per level on a CPU device"
        );
    }

    #[test]
    fn under_a_loop_cap_auto_picks_the_megakernel_only_within_its_bound() {
        let brute = |branching, depth, objects| FrameSpec {
            accel: crate::bvh::Accel::None,
            ..frame(branching, depth, objects)
        };
        // One ray per level, 4 levels, 30 000 objects and 1 light, frugal: searches of
        // 7500 + 2 + 8 turns, 4 * (1 + 7510 + 2 + (7510 + 18)) + 1.
        assert!(frugal_loops(&brute(false, 3, 30_000), Some(65_535)));
        assert_eq!(megakernel_turns(&brute(false, 3, 30_000), true), 60_165);
        let picked = |objects, cap| pick(&brute(false, 3, objects), true, Some(cap));
        assert_eq!(picked(30_000, 65_535), "megakernel");
        assert_eq!(picked(30_000, 60_166), "wavefront");
        assert_eq!(picked(30_000, 60_167), "megakernel");
        // Fewer than FRUGAL_FROM_OBJECTS: one turn per object and one per loop (the
        // spheres' and the triangles'), 4 * (1 + 302 + 2 + 320) + 1.
        assert!(!frugal_loops(&brute(false, 3, 300), Some(65_535)));
        assert!(
            !frugal_loops(&brute(false, 3, 30_000), None),
            "no cap, no frugality"
        );
        assert_eq!(megakernel_turns(&brute(false, 3, 300), false), 2501);
        assert_eq!(picked(300, 2_502), "wavefront");
        assert_eq!(picked(300, 2_503), "megakernel");
        // Branching at depth 64: no bound fits in a u64, and none overflows.
        assert_eq!(megakernel_turns(&brute(true, 64, 3000), true), u64::MAX);
        assert_eq!(
            pick(&brute(true, 64, 3000), true, Some(65_535)),
            "wavefront"
        );
        // Through a BVH of 3 nodes, ray casting with 1 light: 1 * (1 + w + 2 + (2w + 18)) + 1,
        // with w = 3 * (3 + 1 + 64) turns a walk.
        let w = walk_turns(3);
        assert_eq!(w, 204);
        assert_eq!(megakernel_turns(&frame(false, 0, 4), false), 22 + 3 * w);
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
