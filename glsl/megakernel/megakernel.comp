// The megakernel schedule: one invocation per pixel traces the pixel's whole ray tree,
// depth first, with a small explicit stack of the rays still to trace. Each ray adds its
// direct light times its weight along the path to the pixel at once, so no colour stack
// is needed, and a ray is pushed only when its material and the cutoff call for it: the
// invocation stops where the weights end.
// Reads: frame, scene. Writes: the tile's frame buffer, the ray counters.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/camera.glsl"
#include "../common/trace.glsl"

// SPEC_STACK_SIZE: the effective depth + 1, which depth-first order never exceeds (below
// the ray being traced, at most one ray waits per level, and a hit pushes two).
layout(constant_id = 7) const uint STACK_SIZE = RAY_LEVELS;

struct PendingRay {
    real4 origin_weight;  // origin, float32 weight along the path
    real3 direction;
    int leaving;         // the object the ray leaves
    uint level;
    uint kind;           // RAY_*
};

PendingRay stack[STACK_SIZE];

void trace_pixel() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    uint depth = frame.counts.y;
    real3 background = frame.constants.yzw;
    real3 color = real3(0.0);
    stack[0] = PendingRay(real4(frame.origin.xyz, 1.0), primary_direction(step.tile_start + i),
                          NO_OBJECT, 0u, RAY_PRIMARY);
    uint top = 1u;
    while (top > 0u) {
        PendingRay ray = stack[--top];
        float path = float(ray.origin_weight.w);
        count_rays(ray.kind, ray.level, 1u);
        Hit hit = nearest_hit(ray.origin_weight.xyz, ray.direction, ray.leaving);
        if (hit.object < 0) {
            color += path * background;
            continue;
        }
        Shade s = shade_at(hit.object, hit.point, ray.direction,
                           facing_normal(ray.direction, hit.normal));
        uint shadow_rays = 0u;
        color += path * local_color(s, ray.direction, hit.object, shadow_rays);
        count_rays(RAY_SHADOW, ray.level, shadow_rays);
        if (ray.level >= depth || !(REFLECTION || REFRACTION)) continue;
        Material m = materials[surface_of(hit.object).material];
        float wr = REFLECTION ? traced_weight(path, m.weights.y) : 0.0;
        float wt = REFRACTION ? traced_weight(path, m.weights.z) : 0.0;
        real3 origin, direction;
        // Depth-first order cannot fill the stack; if it ever did, the host hears of it.
        if ((wt > 0.0 ? 1u : 0u) + (wr > 0.0 ? 1u : 0u) > STACK_SIZE - top) {
            raise_status(STATUS_QUEUE_OVERFLOW);
            continue;
        }
        // The refracted ray waits below the reflected one, which is traced first.
        if (wt > 0.0) {
            refracted_ray(hit.point, ray.direction, hit.normal, m.optics.y, s, origin,
                          direction);
            stack[top++] = PendingRay(real4(origin, wt), direction, hit.object, ray.level + 1u,
                                      RAY_REFRACTED);
        }
        if (wr > 0.0) {
            reflected_ray(hit.point, ray.direction, s, origin, direction);
            stack[top++] = PendingRay(real4(origin, wr), direction, hit.object, ray.level + 1u,
                                      RAY_REFLECTED);
        }
    }
    store_sample(i, step.tile_start + i, color);
}

void main() {
    trace_pixel();
    check_loops();
}
