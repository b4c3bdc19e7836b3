// The thesis schedule's live workgroups (LIVE_GROUPS, set in the CPU shape). The walk
// launches every node of the full ray tree, but most nodes hold a ray in few pixels: the
// others' slots are empty, and llvmpipe pays for an empty invocation as for one that
// traces (it runs every branch). So below the root a node is launched, by indirect
// dispatch, only for the workgroups of the tile where its parent spawned a ray in some
// pixel; a workgroup left out holds no ray there in any of its pixels, and neither do the
// node's descendants. The kernels and their stacks are the thesis's; only the launches
// shrink, and every pixel gets the same bits as when every workgroup runs.
//
// LiveGroups, in words (G: the tile's workgroups, d: the tree's depth, N = 2^(d+1) - 1
// nodes, numbered in the walk's preorder, `step.node`):
//   [3n, 3n + 3)            node n's dispatch size (x, 1, 1): the workgroups on its list;
//   spawn_word(list, g)     the node whose list has workgroup g, among the nodes that use
//                           `list`: a list per level below the root and kind of ray
//                           (reflected, refracted), which every node of that level and kind
//                           reuses in its turn;
//   entry_word(list, j)     the list's j-th workgroup.
// prim_rays starts each walk with every size 0 and every spawn word 0 (no node is 0 but
// the root, which is on no list); continue_ray puts a workgroup on its children's lists;
// indirect_light reads from the spawn words which of its node's children ran there.

#ifndef PAPRSEK_LIVE_GROUPS_GLSL
#define PAPRSEK_LIVE_GROUPS_GLSL

uint tree_depth() { return step.tree_depth; }
uint tree_nodes() { return (2u << tree_depth()) - 1u; }
uint tile_groups() { return (step.tile_pixels + WORKGROUP_WIDTH - 1u) / WORKGROUP_WIDTH; }

// The list of the nodes at `level` (1 to the depth) whose ray is of `kind`.
uint list_of(uint level, uint kind) {
    return 2u * (level - 1u) + (kind == RAY_REFRACTED ? 1u : 0u);
}
uint spawn_word(uint list, uint group) {
    return 3u * tree_nodes() + list * tile_groups() + group;
}
uint entry_word(uint list, uint j) {
    return 3u * tree_nodes() + (2u * tree_depth() + list) * tile_groups() + j;
}
// Words of LiveGroups a walk uses for a tile of `step.tile_pixels`.
uint live_group_words() {
    return 3u * tree_nodes() + 4u * tree_depth() * tile_groups();
}

// The pixel of the tile this invocation works on: at the root every workgroup's own;
// below it, with LIVE_GROUPS, a workgroup from the node's list.
uint launched_pixel() {
    uint group = gl_WorkGroupID.x;
    if (LIVE_GROUPS && step.level > 0u) {
        group = live_groups[entry_word(list_of(step.level, step.ray_kind), group)];
    }
    return group * WORKGROUP_WIDTH + gl_LocalInvocationID.x;
}

// prim_rays, invocation i of the tile's: its share of making every list empty.
void clear_live_groups(uint i) {
    // A tree of depth 0 is its root alone, which is on no list (nor has the host any).
    if (!LIVE_GROUPS || tree_depth() == 0u) return;
    uint sizes = 3u * tree_nodes();
    for (uint w = i; w < live_group_words(); w += step.tile_pixels) {
        // Dispatch sizes (0, 1, 1); spawn words and entries 0.
        live_groups[w] = w < sizes && w % 3u != 0u ? 1u : 0u;
    }
}

// The preorder number of the node's child of `kind`: the reflected child comes right
// after it, the refracted one after the reflected child's subtree (2^(d - level) - 1
// nodes).
uint child_node(uint kind) {
    return kind == RAY_REFLECTED ? step.node + 1u : step.node + (1u << (tree_depth() - step.level));
}

// continue_ray, for a pixel of `group` that spawned a ray of `kind`: puts the group on that
// child's list, once (the first of its pixels to get here does), and counts the group's
// launches for the profile.
void spawn_in_group(uint kind, uint group) {
    uint child = child_node(kind);
    uint list = list_of(step.level + 1u, kind);
    if (atomicExchange(live_groups[spawn_word(list, group)], child) == child) return;
    uint j = atomicAdd(live_groups[3u * child], 1u);
    live_groups[entry_word(list, j)] = group;
    add_to_count(step.level + 1u == tree_depth() ? LEAF_GROUPS_WORD : INNER_GROUPS_WORD, 1u);
}

// indirect_light: whether the node's child of `kind` ran in `group` (was launched there),
// so that its final colour is on the colour stack. Without LIVE_GROUPS every node runs
// everywhere.
bool child_ran(uint kind, uint group) {
    if (!LIVE_GROUPS) return true;
    return live_groups[spawn_word(list_of(step.level + 1u, kind), group)] == child_node(kind);
}

#endif
