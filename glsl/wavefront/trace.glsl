// The wavefront's trace of one queued ray (at level 0, of a pixel's primary ray), for
// wavefront/trace.comp and wavefront/trace_shadow.comp: it finds the ray's nearest hit,
// adds the ambient light (or the background) to its pixel, queues one shadow ray per light
// that can light the hit, and queues the reflected and refracted rays that the material
// and the cutoff call for into the next level's queue.

#ifndef PAPRSEK_WAVEFRONT_TRACE_GLSL
#define PAPRSEK_WAVEFRONT_TRACE_GLSL

#include "../common/camera.glsl"
#include "../common/trace.glsl"
#include "wavefront.glsl"

// Traces entry `i` of level `level`'s ray queue.
void trace_queued_ray(uint i, uint level) {
    // Invocations without a ray stay to the end: the queues' entries are taken by the
    // whole subgroup together (take_block).
    bool has_ray = i < min(queue_state[ray_count_word(level)], step.queue_capacity);
    QueuedRay ray;
    Hit hit = Hit(NO_OBJECT, FAR, real3(0.0), real3(0.0));
    float path = 0.0;
    if (has_ray) {
        ray = level == 0u
            ? QueuedRay(real4(frame.origin.xyz, 1.0), primary_direction(step.tile_start + i),
                        NO_OBJECT, i, RAY_PRIMARY)
            : queued_ray(queue_slot(level, i));
        path = float(ray.origin_weight.w);
        hit = nearest_hit(ray.origin_weight.xyz, ray.direction, ray.leaving);
        if (hit.object < 0) {
            real3 background = path * frame.constants.yzw;
            if (level == 0u) {
                store_sums(ray.pixel, background);
            } else {
                accumulate(ray.pixel, background);
            }
        }
    }
    count_subgroup_rays(has_ray, has_ray ? ray.kind : RAY_KINDS, level);
    bool shaded = has_ray && hit.object >= 0;
    Shade s = flat_shade(real3(0.0), real3(0.0));
    Surface surface = Surface(real3(0.0), 0u);
    Material m = Material(real4(0.0), real4(0.0));
    if (shaded) {
        s = shade_at(hit.object, hit.point, ray.direction,
                     facing_normal(ray.direction, hit.normal));
        surface = surface_of(hit.object);
        m = materials[surface.material];
        real3 ambient = path * ambient_color(surface, m);
        if (level == 0u) {
            store_sums(ray.pixel, ambient);
        } else {
            accumulate(ray.pixel, ambient);
        }
    }

    if (SHADOWS) {
        // First count the lights that can light the hit, since the subgroup takes all its
        // entries at once; then visit them again, light by light, so that the subgroup's
        // shadow rays to one light lie side by side in the queue (run_entry). The second
        // visit redoes a few dot products per light instead of holding every light's
        // shadow ray, for any number of lights, in registers.
        real3 mirrored = shaded ? reflect(ray.direction, s.normal) : real3(0.0);
        real3 origin = shaded ? leave(s.light_point, s.facing) : real3(0.0);
        uint lit = 0u;
        if (shaded) {
            for (uint j = 0u; j < frame.counts.x; ++j) {
                real3 l, share;
                real reach;
                lit += light_share(s.light_point, s.normal, mirrored, origin, surface, m, j, l,
                                   reach, share) ? 1u : 0u;
            }
        }
        uint lit_in_subgroup = subgroupAdd(lit);
        if (subgroupElect()) count_rays(RAY_SHADOW, level, lit_in_subgroup);
        // Drained beside the next level's rays, by its launch of trace_shadow.comp, or by
        // a launch of `shadow` (shadows_beside).
        bool beside = shadows_beside(level);
        uint first = take_block(shadow_count_word(level),
                                beside ? trace_args(level + 1u) : shadow_args(level),
                                roles_beside(level), step.shadow_capacity, lit_in_subgroup);
        // Every invocation takes every turn (the ballots are the subgroup's), while any
        // of its shadow rays is still to be queued.
        for (uint j = 0u; j < frame.counts.x && lit_in_subgroup > 0u; ++j) {
            real3 l, share;
            real reach;
            bool to_light = shaded && light_share(s.light_point, s.normal, mirrored, origin,
                                                  surface, m, j, l, reach, share);
            uint queued_now;
            uint entry = run_entry(first, to_light, queued_now);
            if (to_light && entry < step.shadow_capacity) {
                shadows[shadow_slot(level, entry)] =
                    ShadowRay(real4(origin, reach), l, hit.object, path * share, ray.pixel);
            }
            first += queued_now;
            lit_in_subgroup -= queued_now;
        }
    }

    if (!(REFLECTION || REFRACTION)) return;
    bool spawns = shaded && level < frame.counts.y;
    float wr = spawns && REFLECTION ? traced_weight(path, m.weights.y) : 0.0;
    float wt = spawns && REFRACTION ? traced_weight(path, m.weights.z) : 0.0;
    uint next = level + 1u;
    // The subgroup's reflected rays side by side, then its refracted ones (run_entry).
    uint wanted = subgroupAdd((wr > 0.0 ? 1u : 0u) + (wt > 0.0 ? 1u : 0u));
    uint first = take_block(ray_count_word(next), trace_args(next), roles_beside(level),
                            step.queue_capacity, wanted);
    uint reflected;
    uint entry = run_entry(first, wr > 0.0, reflected);
    real3 origin, direction;
    if (wr > 0.0 && entry < step.queue_capacity) {
        reflected_ray(hit.point, ray.direction, s, origin, direction);
        queued[queue_slot(next, entry)] = QueuedRay(real4(origin, wr), direction, hit.object,
                                                   ray.pixel, RAY_REFLECTED);
    }
    uint refracted;
    entry = run_entry(first + reflected, wt > 0.0, refracted);
    if (wt > 0.0 && entry < step.queue_capacity) {
        refracted_ray(hit.point, ray.direction, hit.normal, m.optics.y, s, origin, direction);
        queued[queue_slot(next, entry)] = QueuedRay(real4(origin, wt), direction, hit.object,
                                                   ray.pixel, RAY_REFRACTED);
    }
}

#endif
