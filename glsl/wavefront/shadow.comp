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
#include "../common/shading.glsl"
#include "wavefront.glsl"

void trace_shadow_ray() {
    uint i = gl_GlobalInvocationID.x;
    uint capacity = step.shadow_capacity;
    // Invocations without a ray stay to the end: the list's entries are taken by the
    // whole subgroup together (take_block).
    bool has_ray = i < min(queue_state[shadow_count_word(step.level)], capacity);
    bool sorts = false;
    if (has_ray) {
        ShadowRay s = shadow_ray(i);
        real kept;
        sorts = !transmission_in_order(s.origin_reach.xyz, s.direction, s.origin_reach.w,
                                       s.leaving, kept);
        if (sorts && !SHADOWS_SORTED_APART) {
            kept = transmission_sorted(s.origin_reach.xyz, s.direction, s.origin_reach.w,
                                       s.leaving);
            sorts = false;
        }
        if (!sorts && kept > 0.0) accumulate(s.pixel, kept * s.contribution);
    }
    if (!SHADOWS_SORTED_APART) return;
    uint first = take_block(sorted_count_word(step.level), sorted_args(step.level), capacity,
                            subgroupAdd(sorts ? 1u : 0u));
    uint listed;
    uint entry = run_entry(first, sorts, listed);
    if (sorts && entry < capacity) to_sort[entry] = i;
}

void main() {
    trace_shadow_ray();
    check_loops();
}
