// Wavefront step 4, per tile: the pixels' fixed-point sums as linear real colours in the
// tile's frame buffer.
// Reads: Accumulator. Writes: frame buffer.
// variant f64: PRECISION_F64
// variant uniform: SCENE_IN_UNIFORMS
// variant f64_uniform: PRECISION_F64 SCENE_IN_UNIFORMS
// variant frugal: FRUGAL_SEARCHES
// variant f64_frugal: PRECISION_F64 FRUGAL_SEARCHES
// variant uniform_frugal: SCENE_IN_UNIFORMS FRUGAL_SEARCHES
// variant f64_uniform_frugal: PRECISION_F64 SCENE_IN_UNIFORMS FRUGAL_SEARCHES
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "../common/camera.glsl"
#include "wavefront.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    real3 c;
    for (uint ch = 0u; ch < 3u; ++ch) {
        uint base = ACCUMULATOR_PIXEL_WORDS * i + 2u * ch;
        c[ch] = real(sums[base + 1u]) + real(sums[base]) * (1.0 / 4294967296.0);
    }
    store_sample(i, step.tile_start + i, c);
}
