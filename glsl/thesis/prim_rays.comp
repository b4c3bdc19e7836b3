// Thesis step 1, kernel primRays: the primary ray of every pixel of the tile.
// Reads: frame (camera). Writes: hit-stack slot 0 (ray, weight 1); with LIVE_GROUPS, the
// walk's empty lists of live workgroups (live_groups.glsl).
// variant f64: PRECISION_F64
// variant uniform: SCENE_IN_UNIFORMS
// variant f64_uniform: PRECISION_F64 SCENE_IN_UNIFORMS
// variant frugal: FRUGAL_SEARCHES
// variant f64_frugal: PRECISION_F64 FRUGAL_SEARCHES
// variant uniform_frugal: SCENE_IN_UNIFORMS FRUGAL_SEARCHES
// variant f64_uniform_frugal: PRECISION_F64 SCENE_IN_UNIFORMS FRUGAL_SEARCHES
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
