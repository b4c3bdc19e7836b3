// Thesis step 6 (one node), kernel indirectLight: once both children of a node have
// final colours, the node's final colour is its direct light plus the reflected and the
// refracted colour, each already weighted along its path (direct_light). The three
// entries at color_pos, +1, +2 become one at color_pos.
// Reads and writes: colour-stack entries `step.color_pos` .. `step.color_pos + 2`.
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

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    real4 own = color_at(color_index(step.color_pos, i));
    real3 reflected = color_at(color_index(step.color_pos + 1u, i)).rgb;
    real3 refracted = color_at(color_index(step.color_pos + 2u, i)).rgb;
    colors[color_index(step.color_pos, i)] = real4(own.rgb + reflected + refracted, own.w);
}
