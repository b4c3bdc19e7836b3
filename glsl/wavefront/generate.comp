// Wavefront step 1, per tile: the primary rays into level 0's queue, zeroed pixel sums and
// queue state, and level 0's dispatch size.
// Writes: RayQueues (level 0), Accumulator, QueueState.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/layout.glsl"
#include "../common/camera.glsl"
#include "wavefront.glsl"
layout(local_size_x = WAVEFRONT_GROUP) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < QUEUE_STATE_WORDS) {
        uint word = i % 8u;
        uint value = 0u;
        // Level 0: every pixel's primary ray, and dispatch sizes' y and z of every level.
        if (i == trace_args(0u)) value = (step.tile_pixels + uint(WAVEFRONT_GROUP) - 1u) / uint(WAVEFRONT_GROUP);
        if (i == ray_count_word(0u)) value = step.tile_pixels;
        if (word == 1u || word == 2u || word == 5u || word == 6u) value = 1u;
        queue_state[i] = value;
    }
    if (i >= step.tile_pixels) return;
    vec3 direction = primary_direction(step.tile_start + i);
    queued[queue_slot(0u, i)] = QueuedRay(vec4(frame.origin.xyz, 1.0), direction, NO_OBJECT, i,
                                          RAY_PRIMARY, uint[2](0u, 0u));
    for (uint w = 0u; w < 8u; ++w) sums[8u * i + w] = 0u;
}
