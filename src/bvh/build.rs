//! The binned surface-area-heuristic builder (Wald 2007), in f64 over the objects' boxes.
//! Deterministic: the same boxes in the same order give the same tree, on every run and
//! every machine, so the CPU reference and the GPU trace the very same nodes.

use glam::DVec3;

use super::Aabb;

/// Bins per axis in the SAH sweep.
const BINS: usize = 32;
/// Cost of visiting a node against testing one object, in the SAH.
const TRAVERSAL_COST: f64 = 1.0;
const INTERSECT_COST: f64 = 1.0;
/// A leaf holds at most this many objects, unless they cannot be told apart (equal
/// centroids), when it holds up to [`MAX_EQUAL_LEAF`].
pub const MAX_LEAF: usize = 4;
/// The most objects any leaf holds.
pub const MAX_EQUAL_LEAF: usize = 16;
/// From this depth on, nodes are split at the median object, which halves them: with at
/// most 2^27 objects (a storage buffer's worth) no path is longer than 59 nodes, within
/// the traversal stack (`BVH_STACK_SIZE`).
pub const MEDIAN_FROM_DEPTH: u32 = 32;

/// A node of the tree under construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum BuildNode {
    /// `count` objects from `first` in the build's order.
    Leaf {
        bounds: Aabb,
        first: u32,
        count: u32,
    },
    Interior {
        bounds: Aabb,
        children: [u32; 2],
    },
}

impl BuildNode {
    pub(super) fn bounds(&self) -> Aabb {
        match *self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Interior { bounds, .. } => bounds,
        }
    }
}

/// The built tree: nodes (the root first) and the objects in leaf order.
pub(super) struct Built {
    pub nodes: Vec<BuildNode>,
    pub order: Vec<u32>,
    pub depth: u32,
}

/// Subtrees over more objects than this are built on two threads (rayon); the result is
/// the same tree as one thread builds, node for node.
const PARALLEL_FROM: usize = 8192;

struct Builder<'a> {
    boxes: &'a [Aabb],
    centroids: Vec<DVec3>,
    /// Objects below this number are spheres, the rest triangles.
    spheres: u32,
}

/// Builds the tree over `boxes` (one per object, in object order, the first `spheres` of
/// them spheres). No leaf holds both kinds: the kernels' walk tests each kind in a loop of
/// its own (glsl/common/bvh.glsl).
pub(super) fn build(boxes: &[Aabb], spheres: usize) -> Built {
    let builder = Builder {
        boxes,
        centroids: boxes.iter().map(Aabb::centroid).collect(),
        spheres: spheres.min(boxes.len()) as u32,
    };
    let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
    let (nodes, depth) = if boxes.is_empty() {
        (Vec::new(), 0)
    } else {
        builder.subtree(&mut order, 0, 1)
    };
    Built {
        nodes,
        order,
        depth,
    }
}

/// Where a node is split: the axis and the bin boundary (objects in bins below it go
/// left), and the SAH cost.
#[derive(Debug, Clone, Copy)]
struct Split {
    axis: usize,
    bin: usize,
    cost: f64,
}

impl Builder<'_> {
    fn bounds(&self, order: &[u32]) -> Aabb {
        order
            .iter()
            .map(|&i| self.boxes[i as usize])
            .fold(Aabb::EMPTY, Aabb::union)
    }

    fn centroid_bounds(&self, order: &[u32]) -> Aabb {
        order
            .iter()
            .map(|&i| self.centroids[i as usize])
            .fold(Aabb::EMPTY, |b, c| b.union(Aabb { lo: c, hi: c }))
    }

    /// The subtree over `order` (whose first object stands at `base` in the whole order)
    /// at `depth` (the root is 1), its root first and its nodes in preorder, and its
    /// depth. Large subtrees build their two halves in parallel and are joined here.
    fn subtree(&self, order: &mut [u32], base: usize, depth: u32) -> (Vec<BuildNode>, u32) {
        if order.len() < PARALLEL_FROM {
            let mut nodes = Vec::with_capacity(order.len() / 2 + 1);
            let deepest = self.fill(order, base, depth, &mut nodes);
            return (nodes, deepest);
        }
        let Some((bounds, mid)) = self.split_or_sort(order, depth) else {
            let mut nodes = Vec::new();
            let deepest = self.fill(order, base, depth, &mut nodes);
            return (nodes, deepest);
        };
        let (left, right) = order.split_at_mut(mid);
        let ((left, left_depth), (right, right_depth)) = rayon::join(
            || self.subtree(left, base, depth + 1),
            || self.subtree(right, base + mid, depth + 1),
        );
        // Preorder: the root, the left subtree, the right one; child numbers shift with
        // where each subtree lands.
        let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
        let right_at = 1 + left.len() as u32;
        nodes.push(BuildNode::Interior {
            bounds,
            children: [1, right_at],
        });
        let shifted = |n: BuildNode, by: u32| match n {
            BuildNode::Interior { bounds, children } => BuildNode::Interior {
                bounds,
                children: children.map(|c| c + by),
            },
            leaf => leaf,
        };
        nodes.extend(left.into_iter().map(|n| shifted(n, 1)));
        nodes.extend(right.into_iter().map(|n| shifted(n, right_at)));
        (nodes, left_depth.max(right_depth))
    }

    /// Builds the subtree over `order` into `nodes` on this thread (preorder); returns its
    /// depth.
    fn fill(&self, order: &mut [u32], base: usize, depth: u32, nodes: &mut Vec<BuildNode>) -> u32 {
        let index = nodes.len();
        let Some((bounds, mid)) = self.split_or_sort(order, depth) else {
            nodes.push(BuildNode::Leaf {
                bounds: self.bounds(order),
                first: base as u32,
                count: order.len() as u32,
            });
            return depth;
        };
        nodes.push(BuildNode::Interior {
            bounds,
            children: [0, 0],
        });
        let (left, right) = order.split_at_mut(mid);
        let left_at = nodes.len() as u32;
        let left_depth = self.fill(left, base, depth + 1, nodes);
        let right_at = nodes.len() as u32;
        let right_depth = self.fill(right, base + mid, depth + 1, nodes);
        nodes[index] = BuildNode::Interior {
            bounds,
            children: [left_at, right_at],
        };
        left_depth.max(right_depth)
    }

    /// [`Builder::split`], and a would-be leaf that holds both spheres and triangles split
    /// into its spheres and its triangles.
    fn split_or_sort(&self, order: &mut [u32], depth: u32) -> Option<(Aabb, usize)> {
        if let Some(split) = self.split(order, depth) {
            return Some(split);
        }
        let spheres = order.iter().filter(|&&o| o < self.spheres).count();
        if spheres == 0 || spheres == order.len() {
            return None;
        }
        // Object order puts the spheres first.
        order.sort_unstable();
        Some((self.bounds(order), spheres))
    }

    /// Whether and where the node over `order` at `depth` splits: its bounds and the
    /// number of objects that go left (`order` is reordered to match), or `None` for a
    /// leaf.
    fn split(&self, order: &mut [u32], depth: u32) -> Option<(Aabb, usize)> {
        let count = order.len();
        if count == 1 {
            return None;
        }
        let bounds = self.bounds(order);
        let centroids = self.centroid_bounds(order);
        let extent = centroids.hi - centroids.lo;
        let mid = if depth >= MEDIAN_FROM_DEPTH || !(extent.max_element() > 0.0) {
            if !(extent.max_element() > 0.0) && count <= MAX_EQUAL_LEAF {
                return None;
            }
            self.median(order, extent)
        } else {
            let split = self.best_split(order, &bounds, &centroids);
            let leaf_cost = count as f64 * INTERSECT_COST;
            match split {
                Some(s) if count > MAX_LEAF || s.cost < leaf_cost => {
                    let mid = self.partition(order, &centroids, s);
                    // Binning can put every object in one side when centroids crowd a
                    // bin's edge; the median always divides.
                    if mid == 0 || mid == count {
                        self.median(order, extent)
                    } else {
                        mid
                    }
                }
                _ if count <= MAX_LEAF => return None,
                _ => self.median(order, extent),
            }
        };
        Some((bounds, mid))
    }

    /// The cheapest binned split of `order`, if any axis has extent.
    fn best_split(&self, order: &[u32], bounds: &Aabb, centroids: &Aabb) -> Option<Split> {
        let parent_area = bounds.half_area();
        let mut best: Option<Split> = None;
        for axis in 0..3 {
            let lo = centroids.lo[axis];
            let extent = centroids.hi[axis] - lo;
            if !(extent > 0.0) {
                continue;
            }
            let mut counts = [0usize; BINS];
            let mut boxes = [Aabb::EMPTY; BINS];
            for &i in order {
                let b = bin_of(self.centroids[i as usize][axis], lo, extent);
                counts[b] += 1;
                boxes[b] = boxes[b].union(self.boxes[i as usize]);
            }
            // Areas and counts of everything right of each boundary, swept from the right.
            let mut right_area = [0.0; BINS];
            let mut right_count = [0usize; BINS];
            let (mut acc, mut n) = (Aabb::EMPTY, 0);
            for b in (1..BINS).rev() {
                acc = acc.union(boxes[b]);
                n += counts[b];
                right_area[b] = acc.half_area();
                right_count[b] = n;
            }
            let (mut acc, mut n) = (Aabb::EMPTY, 0);
            for b in 1..BINS {
                acc = acc.union(boxes[b - 1]);
                n += counts[b - 1];
                if n == 0 || right_count[b] == 0 {
                    continue;
                }
                let cost = TRAVERSAL_COST
                    + INTERSECT_COST
                        * (acc.half_area() * n as f64 + right_area[b] * right_count[b] as f64)
                        / parent_area.max(f64::MIN_POSITIVE);
                if best.is_none_or(|s| cost < s.cost) {
                    best = Some(Split { axis, bin: b, cost });
                }
            }
        }
        best
    }

    /// Moves the objects left of the split to the front; returns how many there are.
    fn partition(&self, order: &mut [u32], centroids: &Aabb, split: Split) -> usize {
        let lo = centroids.lo[split.axis];
        let extent = centroids.hi[split.axis] - lo;
        let (mut i, mut j) = (0, order.len());
        while i < j {
            let c = self.centroids[order[i] as usize][split.axis];
            if bin_of(c, lo, extent) < split.bin {
                i += 1;
            } else {
                j -= 1;
                order.swap(i, j);
            }
        }
        i
    }

    /// Splits at the median object along the widest centroid axis (object index breaks
    /// ties, so the order is total and the result the same everywhere).
    fn median(&self, order: &mut [u32], extent: DVec3) -> usize {
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        let centroids = &self.centroids;
        order.select_nth_unstable_by(mid, |&a, &b| {
            let (ca, cb) = (centroids[a as usize][axis], centroids[b as usize][axis]);
            ca.total_cmp(&cb).then(a.cmp(&b))
        });
        mid
    }
}

fn bin_of(c: f64, lo: f64, extent: f64) -> usize {
    let b = ((c - lo) / extent * BINS as f64) as usize;
    b.min(BINS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two threads build the very tree one thread builds: the same nodes in the same
    /// order, the same object order.
    #[test]
    fn the_parallel_build_is_the_sequential_one() {
        let boxes: Vec<Aabb> = (0..3 * PARALLEL_FROM)
            .map(|i| {
                let t = i as f64 * 0.37;
                let c = DVec3::new(
                    t.sin() * 40.0,
                    (t * 1.7).cos() * 25.0,
                    (t * 0.13).sin() * 9.0,
                );
                Aabb {
                    lo: c - DVec3::splat(0.2),
                    hi: c + DVec3::splat(0.3 + (i % 7) as f64 * 0.1),
                }
            })
            .collect();
        let spheres = boxes.len() / 3;
        let parallel = build(&boxes, spheres);
        let builder = Builder {
            boxes: &boxes,
            centroids: boxes.iter().map(Aabb::centroid).collect(),
            spheres: spheres as u32,
        };
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = Vec::new();
        let depth = builder.fill(&mut order, 0, 1, &mut nodes);
        assert_eq!(parallel.order, order);
        assert_eq!(parallel.depth, depth);
        assert!(parallel.nodes == nodes, "the trees differ");
    }
}
