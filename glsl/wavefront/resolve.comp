// Wavefront step 4, per tile: the pixels' fixed-point sums as linear float colours in the
// tile's frame buffer.
// Reads: Accumulator. Writes: frame buffer.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/layout.glsl"
#include "wavefront.glsl"
layout(local_size_x = WAVEFRONT_GROUP) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    vec3 c;
    for (uint ch = 0u; ch < 3u; ++ch) {
        uint base = 8u * i + 2u * ch;
        c[ch] = float(sums[base + 1u]) + float(sums[base]) * (1.0 / 4294967296.0);
    }
    write_pixel(i, c);
}
