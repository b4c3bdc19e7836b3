//! The bounding volume hierarchy that every renderer shares: built once on the host over
//! a scene's objects (spheres, then the triangles that can be hit, in file order: the
//! object numbers every tracer uses), flattened into the layout the kernels traverse
//! (`glsl/common/bvh.glsl`), and traversed here in f64 by the CPU reference over the same
//! nodes. Brute force (`Accel::None`) is kept for comparison.
//!
//! The picture never depends on the tree: nearest hits are decided by (t, object number),
//! as brute force decides them, boxes are never pruned at equal distance, and a shadow
//! ray's crossings are multiplied in object order (docs/bvh.md).

mod build;

use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

use crate::scene::Scene;

pub use build::{MAX_EQUAL_LEAF, MAX_LEAF, MEDIAN_FROM_DEPTH};

/// Entries of the traversal stack, on the CPU and in the kernels.
pub const STACK_SIZE: usize = crate::constants::BVH_STACK_SIZE as usize;

/// How a renderer finds what a ray meets.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Accel {
    /// The bounding volume hierarchy.
    #[default]
    Bvh,
    /// Every object for every ray: the thesis's brute force.
    None,
}

impl Accel {
    pub fn name(self) -> &'static str {
        match self {
            Accel::Bvh => "bvh",
            Accel::None => "none",
        }
    }
}

impl std::fmt::Display for Accel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An axis-aligned box in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: DVec3,
    pub hi: DVec3,
}

impl Aabb {
    /// Contains nothing; the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        lo: DVec3::splat(f64::INFINITY),
        hi: DVec3::splat(f64::NEG_INFINITY),
    };

    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub fn centroid(&self) -> DVec3 {
        0.5 * (self.lo + self.hi)
    }

    /// Half the surface area: what the SAH compares.
    pub fn half_area(&self) -> f64 {
        let e = (self.hi - self.lo).max(DVec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    /// The box grown by [`PAD`] of its largest coordinate magnitude on every side.
    fn padded(self) -> Aabb {
        let pad = PAD * self.lo.abs().max(self.hi.abs()).max_element();
        Aabb {
            lo: self.lo - DVec3::splat(pad),
            hi: self.hi + DVec3::splat(pad),
        }
    }
}

/// How much an object's box is grown, relative to its largest coordinate magnitude, before
/// it is stored: 2^-18, 64 float32 units. A float32 intersection test may report a hit a
/// few units of its coordinates off the exact surface; the box must still hold it, or the
/// tree would lose a hit that brute force finds.
pub const PAD: f64 = 1.0 / 262_144.0;

/// One node of the flattened tree, as the kernels read it (`BvhNode`, std430): the boxes of
/// both children, so that one fetch decides which to visit. A child with `count > 0` is a
/// leaf: `count` entries of [`Bvh::objects`] from `child`. With `count == 0` it is the node
/// at index `child`, or nothing when `child` is 0 (the root is nobody's child). Bounds are
/// float32, rounded outward from the f64 boxes, in both precisions.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Node {
    pub lo_a: [f32; 3],
    pub child_a: u32,
    pub hi_a: [f32; 3],
    pub count_a: u32,
    pub lo_b: [f32; 3],
    pub child_b: u32,
    pub hi_b: [f32; 3],
    pub count_b: u32,
}

/// One child of a [`Node`], unpacked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Child {
    pub lo: DVec3,
    pub hi: DVec3,
    pub child: u32,
    pub count: u32,
}

impl Child {
    pub fn is_empty(&self) -> bool {
        self.count == 0 && self.child == 0
    }
}

impl Node {
    pub fn children(&self) -> [Child; 2] {
        let v = |a: [f32; 3]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
        [
            Child {
                lo: v(self.lo_a),
                hi: v(self.hi_a),
                child: self.child_a,
                count: self.count_a,
            },
            Child {
                lo: v(self.lo_b),
                hi: v(self.hi_b),
                child: self.child_b,
                count: self.count_b,
            },
        ]
    }
}

/// The flattened tree: nodes (the root first, then depth first) and the object numbers its
/// leaves refer to.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    pub objects: Vec<u32>,
    pub stats: BvhStats,
}

/// What the build made and cost.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BvhStats {
    pub objects: u64,
    pub nodes: u64,
    pub leaves: u64,
    /// Nodes on the longest path from the root to a leaf, the root included.
    pub depth: u32,
    /// Bytes of the tree as the GPU reads it: its nodes and an entry per object of its
    /// leaves, 64 bytes each (`gpu::prepared::walk_entries`).
    pub bytes: u64,
    /// Host wall time of the build, flattening included.
    pub build_ms: f64,
    /// The SAH cost of the tree per ray (node visits plus object tests, relative to the
    /// root's area): a size-free measure of its quality.
    pub sah_cost: f64,
}

/// One line on how a frame finds its hits: the tree's size and build time, or brute force
/// when there is no tree.
pub fn describe(bvh: Option<&BvhStats>) -> String {
    match bvh {
        Some(b) => format!(
            "bvh: {} object{}, {} node{}, depth {}, {:.2} MiB, built in {:.1} ms on the host",
            b.objects,
            if b.objects == 1 { "" } else { "s" },
            b.nodes,
            if b.nodes == 1 { "" } else { "s" },
            b.depth,
            b.bytes as f64 / (1024.0 * 1024.0),
            b.build_ms
        ),
        None => "accel: none (every object for every ray)".to_owned(),
    }
}

/// The next float32 above finite `f` (`f32::next_up`, which the crate's minimum Rust
/// lacks).
fn f32_above(f: f32) -> f32 {
    if f == 0.0 {
        f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

/// Rounds `x` down (`up = false`) or up to a float32, so that the float32 box holds the
/// f64 one.
fn round_f32(x: f64, up: bool) -> f32 {
    let f = x as f32;
    let back = f64::from(f);
    if up && back < x {
        f32_above(f)
    } else if !up && back > x {
        -f32_above(-f)
    } else {
        f
    }
}

fn outward(b: Aabb) -> ([f32; 3], [f32; 3]) {
    (
        b.lo.to_array().map(|x| round_f32(x, false)),
        b.hi.to_array().map(|x| round_f32(x, true)),
    )
}

/// The boxes of `scene`'s objects in object order: spheres, then the triangles that can be
/// hit (degenerate ones are never hit, and every tracer leaves them out). `scene` is the
/// one the tracer traces, rebased on the camera.
pub fn object_boxes(scene: &Scene) -> Vec<Aabb> {
    let spheres = scene.spheres.iter().map(|s| Aabb {
        lo: s.center - DVec3::splat(s.radius),
        hi: s.center + DVec3::splat(s.radius),
    });
    let triangles = scene
        .triangles
        .iter()
        .filter(|t| !t.is_degenerate())
        .map(|t| {
            let [a, b, c] = t.vertices;
            Aabb {
                lo: a.min(b).min(c),
                hi: a.max(b).max(c),
            }
        });
    spheres.chain(triangles).collect()
}

impl Bvh {
    /// Builds the tree over `boxes`, one per object in object order, the first `spheres`
    /// of them spheres and the rest triangles; no leaf holds both.
    pub fn build(boxes: &[Aabb], spheres: usize) -> Bvh {
        let start = Instant::now();
        let padded: Vec<Aabb> = boxes.iter().map(|b| b.padded()).collect();
        let built = build::build(&padded, spheres);
        let mut nodes = Vec::with_capacity(built.nodes.len() / 2 + 1);
        let mut leaves = 0;
        nodes.push(Node::zeroed());
        let root = built.nodes.first().copied();
        match root {
            None => {}
            Some(build::BuildNode::Leaf { .. }) => {
                let child = flatten_child(&built.nodes, 0, &mut nodes, &mut leaves);
                set_children(&mut nodes[0], [child, empty_child()]);
            }
            Some(build::BuildNode::Interior { children, .. }) => {
                let a = flatten_child(&built.nodes, children[0], &mut nodes, &mut leaves);
                let b = flatten_child(&built.nodes, children[1], &mut nodes, &mut leaves);
                set_children(&mut nodes[0], [a, b]);
            }
        }
        let sah_cost = sah_cost(&built.nodes);
        let bytes = ((nodes.len() + built.order.len()) * std::mem::size_of::<Node>()) as u64;
        Bvh {
            stats: BvhStats {
                objects: boxes.len() as u64,
                nodes: nodes.len() as u64,
                leaves,
                depth: built.depth,
                bytes,
                build_ms: start.elapsed().as_secs_f64() * 1e3,
                sah_cost,
            },
            nodes,
            objects: built.order,
        }
    }

    /// The tree over `scene`'s objects (rebased on the camera, as tracers see it).
    pub fn of_scene(scene: &Scene) -> Bvh {
        Bvh::build(&object_boxes(scene), scene.spheres.len())
    }

    /// Calls `visit(object, &mut limit)` for every object in a leaf whose box the segment
    /// `t` in `(0, limit]` of `ray` may cross, nearest box first; `visit` may shorten
    /// `limit` (to the nearest hit so far). A box is skipped only when it lies wholly
    /// beyond `limit`, so objects at exactly `limit` are still visited (ties).
    pub fn traverse(&self, ray: &BoxRay, mut limit: f64, mut visit: impl FnMut(u32, &mut f64)) {
        let mut stack = [0u32; STACK_SIZE];
        let mut top = 0;
        let mut node = 0u32;
        loop {
            let [a, b] = self.nodes[node as usize].children();
            let ta = if a.is_empty() {
                None
            } else {
                ray.enter(a.lo, a.hi, limit)
            };
            let tb = if b.is_empty() {
                None
            } else {
                ray.enter(b.lo, b.hi, limit)
            };
            // Nearest first: the farther child waits on the stack.
            let (first, second) = match (ta, tb) {
                (Some(x), Some(y)) if y < x => (Some(b), Some(a)),
                (Some(_), Some(_)) => (Some(a), Some(b)),
                (Some(_), None) => (Some(a), None),
                (None, Some(_)) => (Some(b), None),
                (None, None) => (None, None),
            };
            let mut next = None;
            for c in [first, second].into_iter().flatten() {
                if c.count > 0 {
                    for &o in &self.objects[c.child as usize..(c.child + c.count) as usize] {
                        visit(o, &mut limit);
                    }
                } else if next.is_none() {
                    next = Some(c.child);
                } else {
                    stack[top] = c.child;
                    top += 1;
                }
            }
            // A leaf's visit may have shortened the limit: the far child is tested again
            // when popped.
            match next {
                Some(n) => node = n,
                None if top == 0 => return,
                None => {
                    top -= 1;
                    node = stack[top];
                }
            }
        }
    }
}

/// A child as it is stored: low and high corner, `child`, `count` (see [`Node`]).
type FlatChild = ([f32; 3], [f32; 3], u32, u32);

fn empty_child() -> FlatChild {
    ([0.0; 3], [0.0; 3], 0, 0)
}

fn set_children(node: &mut Node, c: [FlatChild; 2]) {
    (node.lo_a, node.hi_a, node.child_a, node.count_a) = c[0];
    (node.lo_b, node.hi_b, node.child_b, node.count_b) = c[1];
}

/// The flat child for build node `index`: a leaf's range, or the index of the flat node
/// made for it (depth first, so a subtree's nodes lie together).
fn flatten_child(
    built: &[build::BuildNode],
    index: u32,
    nodes: &mut Vec<Node>,
    leaves: &mut u64,
) -> FlatChild {
    let node = built[index as usize];
    let (lo, hi) = outward(node.bounds());
    match node {
        build::BuildNode::Leaf { first, count, .. } => {
            *leaves += 1;
            (lo, hi, first, count)
        }
        build::BuildNode::Interior { children, .. } => {
            let at = nodes.len();
            nodes.push(Node::zeroed());
            let a = flatten_child(built, children[0], nodes, leaves);
            let b = flatten_child(built, children[1], nodes, leaves);
            set_children(&mut nodes[at], [a, b]);
            (lo, hi, at as u32, 0)
        }
    }
}

/// The SAH cost of the built tree relative to its root's area.
fn sah_cost(nodes: &[build::BuildNode]) -> f64 {
    let Some(root) = nodes.first() else {
        return 0.0;
    };
    let root_area = root.bounds().half_area().max(f64::MIN_POSITIVE);
    nodes
        .iter()
        .map(|n| match *n {
            build::BuildNode::Leaf { bounds, count, .. } => {
                bounds.half_area() / root_area * f64::from(count)
            }
            build::BuildNode::Interior { bounds, .. } => bounds.half_area() / root_area,
        })
        .sum()
}

/// 1 + 2 gamma(3), gamma the relative error bound of three roundings (Pharr, Jakob,
/// Humphreys): a box's far distance is grown by it so that no rounding of the slab test
/// loses a box the segment touches (Ize, "Robust BVH Ray Traversal", 2013). The kernels
/// have their own for each precision (`FAR_SCALE` in glsl/common/bvh.glsl).
const FAR_SCALE: f64 = {
    let e = f64::EPSILON / 2.0;
    1.0 + 2.0 * (3.0 * e) / (1.0 - 3.0 * e)
};

/// A ray prepared for box tests: its origin, reciprocal direction, and which axes it does
/// not move along (a zero component, where the slab test would form 0 * inf).
#[derive(Debug, Clone, Copy)]
pub struct BoxRay {
    origin: DVec3,
    inverse: DVec3,
    still: [bool; 3],
}

impl BoxRay {
    pub fn new(origin: DVec3, direction: DVec3) -> BoxRay {
        let still = direction.to_array().map(|d| d == 0.0);
        let safe = DVec3::from_array(direction.to_array().map(|d| if d == 0.0 { 1.0 } else { d }));
        BoxRay {
            origin,
            inverse: safe.recip(),
            still,
        }
    }

    /// The distance at which the segment `(0, limit]` enters the box, or `None` when it
    /// misses it (conservatively: a touch counts).
    pub fn enter(&self, lo: DVec3, hi: DVec3, limit: f64) -> Option<f64> {
        let mut near = 0.0f64;
        let mut far = f64::INFINITY;
        for axis in 0..3 {
            let o = self.origin[axis];
            if self.still[axis] {
                if o < lo[axis] || o > hi[axis] {
                    return None;
                }
                continue;
            }
            let t0 = (lo[axis] - o) * self.inverse[axis];
            let t1 = (hi[axis] - o) * self.inverse[axis];
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        (near <= far.min(limit) * FAR_SCALE).then_some(near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let c = DVec3::new(
                    rng.random_range(-10.0..10.0),
                    rng.random_range(-10.0..10.0),
                    rng.random_range(-10.0..10.0),
                );
                let e = DVec3::new(
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                );
                Aabb {
                    lo: c - e,
                    hi: c + e,
                }
            })
            .collect()
    }

    /// Every object in exactly one leaf; every child's box holds its subtree's objects; no
    /// leaf holds both spheres (objects below `spheres`) and triangles, and a node's two
    /// leaves lie side by side in the object list (the kernels join them).
    fn check_structure(bvh: &Bvh, boxes: &[Aabb], spheres: usize) {
        let mut seen = vec![0u32; boxes.len()];
        for &o in &bvh.objects {
            seen[o as usize] += 1;
        }
        assert!(seen.iter().all(|&n| n == 1), "every object once");
        for node in &bvh.nodes {
            let [a, b] = node.children();
            if a.count > 0 && b.count > 0 {
                assert_eq!(a.child + a.count, b.child, "a node's leaves side by side");
            }
            for c in [a, b].iter().filter(|c| c.count > 0) {
                let leaf = &bvh.objects[c.child as usize..(c.child + c.count) as usize];
                let kinds = leaf.iter().filter(|&&o| (o as usize) < spheres).count();
                assert!(
                    kinds == 0 || kinds == leaf.len(),
                    "a leaf of one kind: {leaf:?}"
                );
            }
        }
        fn walk(bvh: &Bvh, node: u32, boxes: &[Aabb], depth: u32) -> u32 {
            let mut deepest = depth;
            for c in bvh.nodes[node as usize].children() {
                if c.is_empty() {
                    continue;
                }
                let inside = |b: &Aabb| b.lo.cmpge(c.lo).all() && b.hi.cmple(c.hi).all();
                if c.count > 0 {
                    for &o in &bvh.objects[c.child as usize..(c.child + c.count) as usize] {
                        assert!(inside(&boxes[o as usize]), "object {o} outside its leaf");
                    }
                } else {
                    assert!(c.child > node, "children follow their parent");
                    deepest = deepest.max(walk(bvh, c.child, boxes, depth + 1));
                    for g in bvh.nodes[c.child as usize].children() {
                        if !g.is_empty() {
                            assert!(g.lo.cmpge(c.lo).all() && g.hi.cmple(c.hi).all());
                        }
                    }
                }
            }
            deepest
        }
        let depth = walk(bvh, 0, boxes, 1);
        assert!((depth as usize) < STACK_SIZE);
    }

    #[test]
    fn the_tree_holds_every_object_once_inside_its_boxes() {
        for n in [0, 1, 2, 3, 5, 17, 1000] {
            let boxes = random_boxes(n, n as u64);
            // All triangles, all spheres, and a third of them spheres.
            for spheres in [0, n, n / 3] {
                let bvh = Bvh::build(&boxes, spheres);
                check_structure(&bvh, &boxes, spheres);
                assert_eq!(bvh.stats.objects, n as u64);
            }
        }
    }

    #[test]
    fn equal_and_exponentially_spaced_objects_keep_the_tree_shallow() {
        let same = vec![
            Aabb {
                lo: DVec3::ZERO,
                hi: DVec3::ONE
            };
            5000
        ];
        // Objects that cannot be told apart share a leaf, but for their kind.
        let bvh = Bvh::build(&same, 2500);
        check_structure(&bvh, &same, 2500);
        let bvh = Bvh::build(&same[..12], 5);
        check_structure(&bvh, &same[..12], 5);
        assert_eq!(bvh.stats.leaves, 2, "the spheres' leaf and the triangles'");
        let spread: Vec<Aabb> = (0..2000)
            .map(|i| {
                let x = 1.01f64.powi(i);
                Aabb {
                    lo: DVec3::splat(x),
                    hi: DVec3::splat(x * 1.001),
                }
            })
            .collect();
        let bvh = Bvh::build(&spread, 0);
        check_structure(&bvh, &spread, 0);
    }

    #[test]
    fn the_build_is_the_same_every_time() {
        let boxes = random_boxes(3000, 7);
        assert_eq!(Bvh::build(&boxes, 0).nodes, Bvh::build(&boxes, 0).nodes);
    }

    #[test]
    fn outward_rounding_holds_the_f64_box() {
        for x in [0.1, -0.1, 1e-30, -1e-50, 1e-50, -3.3e20, 1.0 / 3.0, 0.0] {
            let (down, up) = (
                f64::from(round_f32(x, false)),
                f64::from(round_f32(x, true)),
            );
            assert!(down <= x && x <= up, "{x}: {down} {up}");
            // One float32 apart at most.
            assert!(
                round_f32(x, false) == round_f32(x, true)
                    || f32_above(round_f32(x, false)) == round_f32(x, true)
            );
        }
    }

    #[test]
    fn traversal_visits_every_box_a_ray_crosses() {
        let boxes = random_boxes(2000, 3);
        let bvh = Bvh::build(&boxes, 0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for k in 0..300 {
            let origin = DVec3::new(
                rng.random_range(-15.0..15.0),
                rng.random_range(-15.0..15.0),
                rng.random_range(-15.0..15.0),
            );
            let mut d = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            // Axis-aligned rays too: their zero components take the still-axis path.
            if k % 3 == 0 {
                d.y = 0.0;
            }
            if k % 5 == 0 {
                d.x = 0.0;
                d.z = 0.0;
            }
            if d == DVec3::ZERO {
                continue;
            }
            let ray = BoxRay::new(origin, d);
            let mut visited = vec![false; boxes.len()];
            bvh.traverse(&ray, f64::INFINITY, |o, _| visited[o as usize] = true);
            for (i, b) in boxes.iter().enumerate() {
                if ray.enter(b.lo, b.hi, f64::INFINITY).is_some() {
                    assert!(visited[i], "ray {k} crosses box {i} but never visits it");
                }
            }
        }
    }
}
