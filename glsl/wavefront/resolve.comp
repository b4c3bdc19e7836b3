// Wavefront step 4, per tile: the pixels' fixed-point sums as linear real colours in the
// tile's frame buffer.
// Reads: Accumulator. Writes: frame buffer.
// variants: render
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
