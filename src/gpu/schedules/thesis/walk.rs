//! The thesis's preorder walk of the full ray tree (SPEC section 2, Table 5.1), as the list
//! of kernel launches the host records: the thesis's `startRender`.
//!
//! Every pixel's tree is the same full binary tree of depth `d`, so the stack positions of
//! each step are known on the host and travel as push constants: no per-pixel stack
//! pointers. A node whose ray sits in hit-stack slot `s` sends its reflected child to slot
//! `s + 1` and its refracted child to slot `s` (replacing it), so slots never exceed the
//! level and `d + 1` slots suffice. Each node pushes one colour entry; when both subtrees
//! have left their final colour on top, `indirect_light` folds the three into one. The
//! colour stack then never holds more than `2 d + 1` entries.

use crate::gpu::layout::{Binding, RayKind};
use crate::gpu::schedule::KernelDecl;

/// The six kernels, named as in the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ThesisKernel {
    PrimRays,
    FindIntersection,
    DirectLight,
    ContinueRay,
    IndirectLight,
    FinalColor,
}

impl ThesisKernel {
    pub const ALL: [ThesisKernel; 6] = [
        ThesisKernel::PrimRays,
        ThesisKernel::FindIntersection,
        ThesisKernel::DirectLight,
        ThesisKernel::ContinueRay,
        ThesisKernel::IndirectLight,
        ThesisKernel::FinalColor,
    ];

    /// The kernel called `name` (as [`ThesisKernel::name`] gives it).
    pub fn from_name(name: &str) -> Option<ThesisKernel> {
        ThesisKernel::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its declaration: its compiled kernel and what it touches.
    pub fn decl(self) -> &'static KernelDecl {
        KERNELS[self as usize]
    }

    /// The name of the kernel file under `glsl/thesis/`.
    pub fn name(self) -> &'static str {
        self.decl().name()
    }
}

/// The six kernels, in the order of [`ThesisKernel`].
pub static KERNELS: [&KernelDecl; 6] = [
    &KernelDecl {
        path: "thesis/prim_rays",
        reads: &[],
        writes: &[Binding::HitStack, Binding::LiveGroups],
        indirect: None,
    },
    &KernelDecl {
        path: "thesis/find_intersection",
        reads: &[Binding::LiveGroups],
        writes: &[Binding::HitStack, Binding::RayCounters],
        indirect: Some(Binding::LiveGroups),
    },
    &KernelDecl {
        path: "thesis/direct_light",
        reads: &[Binding::HitStack, Binding::LiveGroups],
        writes: &[Binding::ColorStack, Binding::RayCounters],
        indirect: Some(Binding::LiveGroups),
    },
    &KernelDecl {
        path: "thesis/continue_ray",
        reads: &[],
        writes: &[Binding::HitStack, Binding::LiveGroups, Binding::RayCounters],
        indirect: Some(Binding::LiveGroups),
    },
    &KernelDecl {
        path: "thesis/indirect_light",
        reads: &[Binding::LiveGroups],
        writes: &[Binding::ColorStack],
        indirect: Some(Binding::LiveGroups),
    },
    &KernelDecl {
        path: "thesis/final_color",
        reads: &[Binding::ColorStack],
        writes: &[Binding::FrameBuffer],
        indirect: None,
    },
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Launch {
    pub kernel: ThesisKernel,
    /// Tree level of the node (0 = primary ray).
    pub level: u32,
    /// The node's place in the preorder of the full tree (0 = the root).
    pub node: u32,
    /// Hit-stack slot of the node's ray.
    pub slot: u32,
    /// Colour-stack position the launch writes (or, for indirect_light, folds into).
    pub color_pos: u32,
    /// The node is at the depth limit.
    pub leaf: bool,
    /// The kind of the node's ray.
    pub ray: RayKind,
}

/// Every launch for one tile at `depth`, in order.
pub fn thesis_walk(depth: u32) -> Vec<Launch> {
    let root = |kernel| Launch {
        kernel,
        level: 0,
        node: 0,
        slot: 0,
        color_pos: 0,
        leaf: false,
        ray: RayKind::Primary,
    };
    let mut walk = Walk {
        depth,
        top: 0,
        nodes: 0,
        out: vec![root(ThesisKernel::PrimRays)],
    };
    walk.visit(0, 0, RayKind::Primary);
    walk.out.push(root(ThesisKernel::FinalColor));
    walk.out
}

/// The walk being made: the colour stack's top, the nodes numbered so far and the
/// launches.
struct Walk {
    depth: u32,
    top: u32,
    nodes: u32,
    out: Vec<Launch>,
}

impl Walk {
    fn visit(&mut self, level: u32, slot: u32, ray: RayKind) {
        let leaf = level == self.depth;
        let pos = self.top;
        let node = self.nodes;
        self.nodes += 1;
        let at = |kernel| Launch {
            kernel,
            level,
            node,
            slot,
            color_pos: pos,
            leaf,
            ray,
        };
        self.out.push(at(ThesisKernel::FindIntersection));
        self.out.push(at(ThesisKernel::DirectLight));
        self.top += 1;
        if leaf {
            return;
        }
        self.out.push(at(ThesisKernel::ContinueRay));
        self.visit(level + 1, slot + 1, RayKind::Reflected); // reflected subtree first
        self.visit(level + 1, slot, RayKind::Refracted); // then the refracted one
        self.out.push(at(ThesisKernel::IndirectLight));
        self.top = pos + 1;
    }
}

/// How many times the walk launches `kernel` per tile at `depth` (`u64::MAX` past what a
/// u64 holds, for the message that refuses such a depth).
pub fn launches_per_tile(kernel: ThesisKernel, depth: u32) -> u64 {
    let full = |levels: u32| 1u64.checked_shl(levels).map_or(u64::MAX, |n| n - 1);
    let (nodes, inner) = (full(depth + 1), full(depth));
    match kernel {
        ThesisKernel::PrimRays | ThesisKernel::FinalColor => 1,
        ThesisKernel::FindIntersection | ThesisKernel::DirectLight => nodes,
        ThesisKernel::ContinueRay | ThesisKernel::IndirectLight => inner,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn launch_counts_past_a_u64_saturate_rather_than_wrap() {
        let k = ThesisKernel::FindIntersection;
        assert_eq!(launches_per_tile(k, 62), (1 << 63) - 1);
        assert_eq!(launches_per_tile(k, 63), u64::MAX);
        assert_eq!(launches_per_tile(k, 64), u64::MAX);
        assert_eq!(super::super::launches_per_tile(64), u64::MAX);
    }

    #[test]
    fn launch_counts_are_those_of_the_full_tree() {
        for depth in 0..=8 {
            let walk = thesis_walk(depth);
            for kernel in ThesisKernel::ALL {
                let n = walk.iter().filter(|l| l.kernel == kernel).count() as u64;
                assert_eq!(
                    n,
                    launches_per_tile(kernel, depth),
                    "{kernel:?} at depth {depth}"
                );
            }
            // find_intersection runs 2^(d+1) - 1 times.
            assert_eq!(
                launches_per_tile(ThesisKernel::FindIntersection, depth),
                (1 << (depth + 1)) - 1
            );
        }
    }

    #[test]
    fn stacks_stay_within_the_thesis_sizes() {
        for depth in 0..=10 {
            let walk = thesis_walk(depth);
            let max_slot = walk
                .iter()
                .map(|l| l.slot + u32::from(l.kernel == ThesisKernel::ContinueRay))
                .max()
                .unwrap();
            assert!(max_slot <= depth, "hit stack: depth + 1 slots");
            let max_color = walk
                .iter()
                .map(|l| {
                    l.color_pos
                        + if l.kernel == ThesisKernel::IndirectLight {
                            2
                        } else {
                            0
                        }
                })
                .max()
                .unwrap();
            assert!(max_color <= 2 * depth, "colour stack: 2 depth + 1 entries");
            if depth > 0 {
                assert_eq!(max_color, 2 * depth, "the bound is reached");
            }
        }
    }

    /// Runs the walk on a symbolic stack: each entry records which tree node's final colour
    /// it holds, so the test sees that every node folds exactly its own two children.
    #[test]
    fn the_walk_folds_each_node_with_its_own_children() {
        let depth = 4;
        // A node is named by its path: 'l' reflected, 'r' refracted.
        let mut slots: Vec<String> = vec![String::new(); depth as usize + 1];
        let mut colors: Vec<String> = vec![String::new(); 2 * depth as usize + 1];
        let mut finals = Vec::new();
        for l in thesis_walk(depth) {
            let (s, p) = (l.slot as usize, l.color_pos as usize);
            match l.kernel {
                ThesisKernel::PrimRays => slots[0] = "root".into(),
                ThesisKernel::FindIntersection => {}
                ThesisKernel::DirectLight => colors[p] = format!("direct({})", slots[s]),
                ThesisKernel::ContinueRay => {
                    let parent = slots[s].clone();
                    slots[s + 1] = format!("{parent}l");
                    slots[s] = format!("{parent}r");
                }
                ThesisKernel::IndirectLight => {
                    let own = colors[p].clone();
                    let node = own
                        .trim_start_matches("direct(")
                        .trim_end_matches(')')
                        .to_owned();
                    assert_eq!(colors[p + 1], format!("final({node}l)"));
                    assert_eq!(colors[p + 2], format!("final({node}r)"));
                    colors[p] = format!("final({node})");
                    finals.push(node);
                }
                ThesisKernel::FinalColor => assert_eq!(colors[0], "final(root)"),
            }
            if l.kernel == ThesisKernel::DirectLight && l.leaf {
                colors[p] = format!("final({})", slots[s]);
            }
        }
        assert_eq!(finals.len(), (1 << depth) - 1);
    }

    /// What glsl/thesis/live_groups.glsl assumes of the numbering: nodes are numbered in
    /// preorder, each once; a node's reflected child is the next number and its refracted
    /// child `2^(d - level)` on (`child_node`); and between a node's `continue_ray` and its
    /// `indirect_light` no other node of its level continues, so the lists and spawn words
    /// of the level below, which every node of a level reuses, stay its own.
    #[test]
    fn nodes_are_numbered_as_the_live_group_lists_assume() {
        for depth in 0..=6 {
            let walk = thesis_walk(depth);
            let mut numbers: Vec<u32> = walk
                .iter()
                .filter(|l| l.kernel == ThesisKernel::FindIntersection)
                .map(|l| l.node)
                .collect();
            assert!(numbers.windows(2).all(|w| w[1] == w[0] + 1), "preorder");
            numbers.dedup();
            assert_eq!(numbers.len() as u64, (1 << (depth + 1)) - 1);
            for (i, l) in walk.iter().enumerate() {
                if l.kernel != ThesisKernel::ContinueRay {
                    continue;
                }
                let children: Vec<&Launch> = walk[i + 1..]
                    .iter()
                    .filter(|c| c.kernel == ThesisKernel::FindIntersection)
                    .filter(|c| c.level == l.level + 1)
                    .take(2)
                    .collect();
                assert_eq!(children[0].ray, RayKind::Reflected);
                assert_eq!(children[0].node, l.node + 1);
                assert_eq!(children[1].ray, RayKind::Refracted);
                assert_eq!(children[1].node, l.node + (1 << (depth - l.level)));
                let fold = walk[i..]
                    .iter()
                    .position(|f| f.kernel == ThesisKernel::IndirectLight && f.node == l.node)
                    .unwrap();
                assert!(
                    walk[i + 1..i + fold].iter().all(|o| o.level > l.level),
                    "node {} at depth {depth}: only its subtree between",
                    l.node
                );
            }
        }
    }
}
