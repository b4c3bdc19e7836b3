// Thesis step 1, kernel primRays: the primary ray of every pixel of the tile.
// Reads: frame (camera). Writes: hit-stack slot 0 (ray, weight 1); with LIVE_GROUPS, the
// walk's empty lists of live workgroups (live_groups.glsl).
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/camera.glsl"
#include "live_groups.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    real3 direction = primary_direction(step.tile_start + i);
    nodes[node_index(0u, i)] = ray_node(frame.origin.xyz, direction, 1.0, NO_OBJECT);
    clear_live_groups(i);
}
