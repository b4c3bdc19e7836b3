// Wavefront step 3, per level: one invocation per queued shadow ray. What reaches the light
// through the scene's surfaces (transmission) scales the light's share, which goes to the
// ray's pixel. A ray whose crossings did not come in an order the first walk can multiply
// in is walked again to sort them: here on a GPU, or, on a CPU driver
// (SHADOWS_SORTED_APART), listed for `shadow_sorted`, which does it.
// Reads: the shadow queue, QueueState, scene. Writes: Accumulator, ShadowsToSort,
// QueueState.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "shadow.glsl"

void main() {
    trace_shadow_ray(gl_GlobalInvocationID.x, step.level);
    check_loops();
}
