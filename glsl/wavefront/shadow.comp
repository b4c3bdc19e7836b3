// Wavefront step 3, per level: one invocation per queued shadow ray. What reaches the light
// through the scene's surfaces (transmission) scales the light's share, which goes to the
// ray's pixel.
// Reads: the shadow queue, QueueState, scene. Writes: Accumulator.
// variant f64: PRECISION_F64
// variant uniform: SCENE_IN_UNIFORMS
// variant f64_uniform: PRECISION_F64 SCENE_IN_UNIFORMS
// variant frugal: FRUGAL_SEARCHES
// variant f64_frugal: PRECISION_F64 FRUGAL_SEARCHES
#version 450
#extension GL_GOOGLE_include_directive : require
#define SUBGROUP_KERNEL
#include "../common/kernel.glsl"
#include "../common/shading.glsl"
#include "wavefront.glsl"

void trace_shadow_ray() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= min(queue_state[shadow_count_word(step.level)], step.shadow_capacity)) return;
    ShadowRay s = shadows[i];
    real kept = transmission(s.origin_reach.xyz, s.direction, s.origin_reach.w, s.leaving);
    if (kept > 0.0) accumulate(s.pixel, kept * s.contribution);
}

void main() {
    trace_shadow_ray();
    check_loops();
}
