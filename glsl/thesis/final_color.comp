// Thesis kernel finalColor: the primary rays' final colours, from the bottom of the colour
// stack to the tile's frame buffer (linear RGBA real).
// Reads: colour-stack entry 0. Writes: frame buffer.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/camera.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    store_sample(i, step.tile_start + i, color_at(color_index(0u, i)).rgb);
}
