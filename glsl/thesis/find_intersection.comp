// Thesis step 2, kernel findIntersection: the nearest object along the ray in the given
// hit-stack slot, and the normal there. Runs for every pixel; a ray of weight 0 (one that
// its parent did not spawn) is marked as hitting nothing without being traced.
// Reads: hit-stack slot `step.slot` (ray), spheres, triangles. Writes: the same node (hit
// point in place of the origin, t, normal, object), the counter of the ray's kind.
// INTERSECT_ROBUST picks the robust tests and corrected hit points (intersect.glsl).
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/trace.glsl"
#include "live_groups.glsl"

void find_intersection() {
    uint i = launched_pixel();
    if (i >= step.tile_pixels) return;
    uint k = node_index(step.slot, i);
    Node n = node_at(k);
    // Before the search, the node's object is the one the ray leaves.
    Hit hit = Hit(NO_OBJECT, FAR, real3(0.0), real3(0.0));
    if (n.origin_weight.w > 0.0) {
        count_rays(step.ray_kind, step.level, 1u);
        hit = nearest_hit(n.origin_weight.xyz, n.direction_t.xyz, n.object);
        if (hit.object >= 0) n.origin_weight.xyz = hit.point;
    }
    n.direction_t.w = hit.t;
    n.normal = hit.normal;
    n.object = hit.object;
    nodes[k] = n;
}

void main() {
    find_intersection();
    check_loops();
}
