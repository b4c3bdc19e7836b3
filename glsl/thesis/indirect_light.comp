// Thesis step 6 (one node), kernel indirectLight: once both children of a node have
// final colours, the node's final colour is its direct light plus the reflected and the
// refracted colour, each already weighted along its path (direct_light). The three
// entries at color_pos, +1, +2 become one at color_pos.
// With LIVE_GROUPS a child that did not run in this workgroup spawned no ray in any of its
// pixels: its final colour is what the full walk gives a node without a ray (direct_light's
// weight 0 times the background, and so its children's), not what its entry holds.
// Reads and writes: colour-stack entries `step.color_pos` .. `step.color_pos + 2`. Reads:
// LiveGroups.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "live_groups.glsl"

void main() {
    uint i = launched_pixel();
    if (i >= step.tile_pixels) return;
    real4 own = color_at(color_index(step.color_pos, i));
    uint group = i / WORKGROUP_WIDTH;
    real3 none = real(0.0) * frame.constants.yzw;
    real3 reflected =
        child_ran(RAY_REFLECTED, group) ? color_at(color_index(step.color_pos + 1u, i)).rgb : none;
    real3 refracted =
        child_ran(RAY_REFRACTED, group) ? color_at(color_index(step.color_pos + 2u, i)).rgb : none;
    colors[color_index(step.color_pos, i)] = real4(own.rgb + reflected + refracted, own.w);
}
