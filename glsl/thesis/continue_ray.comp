// Thesis step 4, kernel continueRay: the reflected and the refracted ray from the hit in
// the given slot. The reflected ray goes to slot + 1; the refracted ray replaces the
// parent in its own slot, whose hit is no longer needed (SPEC section 2, Table 5.1).
// A child's weight is its weight along the path; a ray the material does not call for, or
// that the cutoff stops, gets weight 0. Total internal reflection sends the refracted share
// along the mirror direction.
// With LIVE_GROUPS it puts its workgroup on the list of each child it spawned a ray for in
// some pixel (live_groups.glsl).
// Reads: hit-stack slot `step.slot`, scene. Writes: slots `step.slot` and `step.slot + 1`,
// LiveGroups, the counts of launched workgroups.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/trace.glsl"
#include "live_groups.glsl"

void main() {
    uint i = launched_pixel();
    if (i >= step.tile_pixels) return;
    Node n = node_at(node_index(step.slot, i));
    int object = n.object;
    Node reflected = empty_node();
    Node refracted = empty_node();
    if (object >= 0) {
        real3 direction = n.direction_t.xyz;
        real3 p = n.origin_weight.xyz;  // the hit point (find_intersection)
        float path = float(n.origin_weight.w);
        Material m = materials[surface_of(object).material];
        float wr = REFLECTION ? traced_weight(path, m.weights.y) : 0.0;
        float wt = REFRACTION ? traced_weight(path, m.weights.z) : 0.0;
        real3 origin, dir;
        Shade s = shade_at(object, p, direction, facing_normal(direction, n.normal));
        if (wr > 0.0) {
            reflected_ray(p, direction, s, origin, dir);
            reflected = ray_node(origin, dir, wr, object);
            if (LIVE_GROUPS) spawn_in_group(RAY_REFLECTED, i / WORKGROUP_WIDTH);
        }
        if (wt > 0.0) {
            refracted_ray(p, direction, n.normal, m.optics.y, s, origin, dir);
            refracted = ray_node(origin, dir, wt, object);
            if (LIVE_GROUPS) spawn_in_group(RAY_REFRACTED, i / WORKGROUP_WIDTH);
        }
    }
    nodes[node_index(step.slot + 1u, i)] = reflected;
    nodes[node_index(step.slot, i)] = refracted;
}
