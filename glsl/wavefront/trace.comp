// Wavefront step 2, per level: one invocation per ray of the level's queue (at level 0, per
// pixel, making its primary ray). It finds the
// ray's nearest hit, adds the ambient light (or the background) to its pixel, queues one
// shadow ray per light that can light the hit, and queues the reflected and refracted
// rays that the material and the cutoff call for into the next level's queue.
// Reads: level `step.level`'s queue, scene. Writes: the next level's queue, the shadow
// queue, QueueState, Accumulator, the ray counters.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "trace.glsl"

void main() {
    trace_queued_ray(gl_GlobalInvocationID.x, step.level);
    check_loops();
}
