// Wavefront step 1, per tile: the queue state zeroed, with level 0's dispatch size (one
// invocation per pixel of the tile: level 0's trace makes the primary rays itself).
// Writes: QueueState.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "wavefront.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= QUEUE_STATE_WORDS) return;
    uint word = i % 8u;
    uint value = 0u;
    if (i == trace_args(0u)) {
        value = (step.tile_pixels + WORKGROUP_WIDTH - 1u) / WORKGROUP_WIDTH;
    }
    if (i == ray_count_word(0u)) value = step.tile_pixels;
    // The y and z of every dispatch size.
    if (word == 1u || word == 2u || word == 5u || word == 6u) value = 1u;
    queue_state[i] = value;
}
