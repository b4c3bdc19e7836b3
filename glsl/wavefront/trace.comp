// Wavefront step 2, per level: one invocation per ray of the level's queue. It finds the
// ray's nearest hit, adds the ambient light (or the background) to its pixel, queues one
// shadow ray per light that can light the hit, and queues the reflected and refracted
// rays that the material and the cutoff call for into the next level's queue.
// Reads: level `step.level`'s queue, scene. Writes: the next level's queue, the shadow
// queue, QueueState, Accumulator, the ray counters.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/layout.glsl"
#include "../common/trace.glsl"
#include "wavefront.glsl"
layout(local_size_x = WAVEFRONT_GROUP) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint level = step.level;
    if (i >= min(queue_state[ray_count_word(level)], step.queue_capacity)) return;
    QueuedRay ray = queued[queue_slot(level, i)];
    float path = ray.origin_weight.w;
    count_rays(ray.kind, level, 1u);
    Hit hit = nearest_hit(ray.origin_weight.xyz, ray.direction, ray.leaving);
    if (hit.object < 0) {
        accumulate(ray.pixel, path * frame.constants.yzw);
        return;
    }
    vec3 facing = facing_normal(ray.direction, hit.normal);
    Surface surface = surface_of(hit.object);
    Material m = materials[surface.material];
    accumulate(ray.pixel, path * ambient_color(surface, m));
    if (SHADOWS) {
        vec3 mirrored = reflect(ray.direction, facing);
        vec3 origin = leave(hit.point, facing);
        uint shadow_rays = 0u;
        for (uint j = 0u; j < frame.counts.x; ++j) {
            vec3 l, share;
            float reach;
            if (!light_share(hit.point, facing, mirrored, origin, surface, m, j, l, reach, share)) {
                continue;
            }
            shadow_rays += 1u;
            uint entry;
            if (take_entry(shadow_count_word(level), shadow_args(level), step.shadow_capacity, entry)) {
                shadows[entry] = ShadowRay(vec4(origin, reach), l, hit.object, path * share,
                                           ray.pixel);
            }
        }
        count_rays(RAY_SHADOW, level, shadow_rays);
    }
    if (level >= frame.counts.y || !(REFLECTION || REFRACTION)) return;
    float wr = REFLECTION ? traced_weight(path, m.weights.y) : 0.0;
    float wt = REFRACTION ? traced_weight(path, m.weights.z) : 0.0;
    uint next = level + 1u;
    vec3 origin, direction;
    uint entry;
    if (wr > 0.0 && take_entry(ray_count_word(next), trace_args(next), step.queue_capacity, entry)) {
        reflected_ray(hit.point, ray.direction, hit.normal, origin, direction);
        queued[queue_slot(next, entry)] = QueuedRay(vec4(origin, wr), direction, hit.object,
                                                   ray.pixel, RAY_REFLECTED, uint[2](0u, 0u));
    }
    if (wt > 0.0 && take_entry(ray_count_word(next), trace_args(next), step.queue_capacity, entry)) {
        refracted_ray(hit.point, ray.direction, hit.normal, m.optics.y, origin, direction);
        queued[queue_slot(next, entry)] = QueuedRay(vec4(origin, wt), direction, hit.object,
                                                   ray.pixel, RAY_REFRACTED, uint[2](0u, 0u));
    }
}
