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
const MAX_EQUAL_LEAF: usize = 16;
/// From this depth on, nodes are split at the median object, which halves them: with at
/// most 2^27 objects (a storage buffer's worth) no path is longer than 59 nodes, within
/// the traversal stack (`BVH_STACK_SIZE`).
pub const MEDIAN_FROM_DEPTH: u32 = 32;

/// A node of the tree under construction.
#[derive(Debug, Clone, Copy)]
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

struct Builder<'a> {
    boxes: &'a [Aabb],
    centroids: Vec<DVec3>,
    order: Vec<u32>,
    nodes: Vec<BuildNode>,
    depth: u32,
}

/// Builds the tree over `boxes` (one per object, in object order).
pub(super) fn build(boxes: &[Aabb]) -> Built {
    let mut builder = Builder {
        boxes,
        centroids: boxes.iter().map(Aabb::centroid).collect(),
        order: (0..boxes.len() as u32).collect(),
        nodes: Vec::with_capacity(boxes.len().max(1) * 2 / MAX_LEAF.max(1) + 1),
        depth: 0,
    };
    if !boxes.is_empty() {
        builder.node(0, boxes.len(), 1);
    }
    Built {
        nodes: builder.nodes,
        order: builder.order,
        depth: builder.depth,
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
    fn bounds(&self, start: usize, end: usize) -> Aabb {
        self.order[start..end]
            .iter()
            .map(|&i| self.boxes[i as usize])
            .fold(Aabb::EMPTY, Aabb::union)
    }

    fn centroid_bounds(&self, start: usize, end: usize) -> Aabb {
        self.order[start..end]
            .iter()
            .map(|&i| self.centroids[i as usize])
            .fold(Aabb::EMPTY, |b, c| b.union(Aabb { lo: c, hi: c }))
    }

    /// Builds the node over `order[start..end]` at `depth` (the root is 1); returns its
    /// index.
    fn node(&mut self, start: usize, end: usize, depth: u32) -> u32 {
        self.depth = self.depth.max(depth);
        let bounds = self.bounds(start, end);
        let index = self.nodes.len() as u32;
        let count = end - start;
        let leaf = BuildNode::Leaf {
            bounds,
            first: start as u32,
            count: count as u32,
        };
        self.nodes.push(leaf);
        if count == 1 {
            return index;
        }
        let centroids = self.centroid_bounds(start, end);
        let extent = centroids.hi - centroids.lo;
        let mid = if depth >= MEDIAN_FROM_DEPTH || !(extent.max_element() > 0.0) {
            if !(extent.max_element() > 0.0) && count <= MAX_EQUAL_LEAF {
                return index;
            }
            self.median(start, end, extent)
        } else {
            let split = self.best_split(start, end, &centroids);
            let leaf_cost = count as f64 * INTERSECT_COST;
            match split {
                Some(s) if count > MAX_LEAF || s.cost < leaf_cost => {
                    let mid = self.partition(start, end, &centroids, s);
                    // Binning can put every object in one side when centroids crowd a
                    // bin's edge; the median always divides.
                    if mid == start || mid == end {
                        self.median(start, end, extent)
                    } else {
                        mid
                    }
                }
                _ if count <= MAX_LEAF => return index,
                _ => self.median(start, end, extent),
            }
        };
        let left = self.node(start, mid, depth + 1);
        let right = self.node(mid, end, depth + 1);
        self.nodes[index as usize] = BuildNode::Interior {
            bounds,
            children: [left, right],
        };
        index
    }

    /// The cheapest binned split of `order[start..end]`, if any axis has extent.
    fn best_split(&self, start: usize, end: usize, centroids: &Aabb) -> Option<Split> {
        let parent_area = self.bounds(start, end).half_area();
        let mut best: Option<Split> = None;
        for axis in 0..3 {
            let lo = centroids.lo[axis];
            let extent = centroids.hi[axis] - lo;
            if !(extent > 0.0) {
                continue;
            }
            let mut counts = [0usize; BINS];
            let mut boxes = [Aabb::EMPTY; BINS];
            for &i in &self.order[start..end] {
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

    /// Moves the objects left of the split to the front; returns where the right side
    /// starts.
    fn partition(&mut self, start: usize, end: usize, centroids: &Aabb, split: Split) -> usize {
        let lo = centroids.lo[split.axis];
        let extent = centroids.hi[split.axis] - lo;
        let (mut i, mut j) = (start, end);
        while i < j {
            let c = self.centroids[self.order[i] as usize][split.axis];
            if bin_of(c, lo, extent) < split.bin {
                i += 1;
            } else {
                j -= 1;
                self.order.swap(i, j);
            }
        }
        i
    }

    /// Splits at the median object along the widest centroid axis (object index breaks
    /// ties, so the order is total and the result the same everywhere).
    fn median(&mut self, start: usize, end: usize, extent: DVec3) -> usize {
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = start + (end - start) / 2;
        let centroids = &self.centroids;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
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
