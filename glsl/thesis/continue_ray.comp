// Thesis step 4, kernel continueRay: the reflected and the refracted ray from the hit in
// the given slot. The reflected ray goes to slot + 1; the refracted ray replaces the
// parent in its own slot, whose hit is no longer needed (SPEC section 2, Table 5.1).
// A ray the material does not call for gets weight 0. Total internal reflection sends
// the refracted share along the mirror direction.
// Reads: hit-stack slot `step.slot`, scene. Writes: slots `step.slot` and `step.slot + 1`.
#version 450
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "../common/layout.glsl"
#include "../common/shading.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    Node n = nodes[node_index(step.slot, i)];
    int object = n.object;
    Node reflected = empty_node();
    Node refracted = empty_node();
    if (object >= 0) {
        vec3 direction = n.direction_t.xyz;
        vec3 p = n.origin_weight.xyz;  // the hit point (find_intersection)
        vec3 normal = n.normal;
        bool entering = dot(direction, normal) < 0.0;
        vec3 facing = entering ? normal : -normal;
        Material m = materials[surface_of(object).material];
        // New directions are renormalised, so float32 rounding cannot build up along a path.
        vec3 mirrored = normalize(reflect(direction, facing));
        if (m.weights.y > 0.0) {
            reflected = ray_node(leave(p, facing), mirrored, m.weights.y, object);
        }
        if (m.weights.z > 0.0) {
            float eta = entering ? 1.0 / m.optics.y : m.optics.y;
            float cos_i = -dot(direction, facing);
            // Robust: total internal reflection decided on sin^2 of the refracted angle,
            // every argument of sqrt kept at 0 or above (Vulkan need not keep NaN, so it
            // must never form).
            if (INTERSECT_ROBUST) cos_i = clamp(cos_i, -1.0, 1.0);
            float k = INTERSECT_ROBUST
                ? 1.0 - eta * eta * max(0.0, 1.0 - cos_i * cos_i)
                : 1.0 - eta * eta * (1.0 - cos_i * cos_i);
            bool total = INTERSECT_ROBUST ? !(k > 0.0) : k < 0.0;
            refracted = total
                ? ray_node(leave(p, facing), mirrored, m.weights.z, object)
                : ray_node(leave(p, -facing),
                           normalize(eta * direction + facing * (eta * cos_i - sqrt(max(k, 0.0)))),
                           m.weights.z, object);
        }
    }
    nodes[node_index(step.slot + 1u, i)] = reflected;
    nodes[node_index(step.slot, i)] = refracted;
}
