// Wavefront step 3b, per level: one invocation per shadow ray that `shadow` listed in
// ShadowsToSort, whose crossings it walks again, keeping them to multiply in object order
// (transmission_sorted); what reaches the light goes to the ray's pixel, as in `shadow`.
// Reads: ShadowsToSort, the shadow queue, QueueState, scene. Writes: Accumulator.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "../common/shading.glsl"
#include "wavefront.glsl"

void trace_sorted_shadow_ray() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= min(queue_state[sorted_count_word(step.level)], step.shadow_capacity)) return;
    ShadowRay s = shadow_ray(shadow_slot(step.level, to_sort[i]));
    real kept = transmission_sorted(s.origin_reach.xyz, s.direction, s.origin_reach.w,
                                    s.leaving);
    if (kept > 0.0) accumulate(s.pixel, kept * s.contribution);
}

void main() {
    trace_sorted_shadow_ray();
    check_loops();
}
