// The wavefront's trace of one queued shadow ray, for wavefront/shadow.comp and
// wavefront/trace_shadow.comp: what reaches the light through the scene's surfaces
// (transmission) scales the light's share, which goes to the ray's pixel. A ray whose
// crossings did not come in an order the first walk can multiply in is walked again to
// sort them: here on a GPU, or, on a CPU driver (SHADOWS_SORTED_APART), listed for
// `shadow_sorted`, which does it.

#ifndef PAPRSEK_WAVEFRONT_SHADOW_GLSL
#define PAPRSEK_WAVEFRONT_SHADOW_GLSL

#include "../common/shading.glsl"
#include "wavefront.glsl"

// Traces entry `i` of level `level`'s shadow queue.
void trace_shadow_ray(uint i, uint level) {
    uint capacity = step.shadow_capacity;
    // Invocations without a ray stay to the end: the list's entries are taken by the
    // whole subgroup together (take_block).
    bool has_ray = i < min(queue_state[shadow_count_word(level)], capacity);
    bool sorts = false;
    if (has_ray) {
        ShadowRay s = shadow_ray(shadow_slot(level, i));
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
    uint first = take_block(sorted_count_word(level), sorted_args(level), 1u, capacity,
                            subgroupAdd(sorts ? 1u : 0u));
    uint listed;
    uint entry = run_entry(first, sorts, listed);
    if (sorts && entry < capacity) to_sort[entry] = i;
}

#endif
