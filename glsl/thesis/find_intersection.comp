// Thesis step 2, kernel findIntersection: the nearest object along the ray in the given
// hit-stack slot, and the normal there. Runs for every pixel; a ray of weight 0 (one that
// its parent did not spawn) is marked as hitting nothing without being traced.
// Reads: hit-stack slot `step.slot` (ray), spheres, triangles. Writes: the same node (hit
// point in place of the origin, t, normal, object), the counter of the ray's kind.
// INTERSECT_ROBUST picks the robust tests and corrected hit points (intersect.glsl).
#version 450
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "../common/layout.glsl"
#include "../common/intersect.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= step.tile_pixels) return;
    uint k = node_index(step.slot, i);
    Node n = nodes[k];
    // Before the search, the node's object is the one the ray leaves.
    int leaving = n.object;
    int object = NO_OBJECT;
    float best = FAR;
    vec3 normal = vec3(0.0);
    if (n.origin_weight.w > 0.0) {
        count_rays(step.ray_kind, 1u);
        vec3 origin = n.origin_weight.xyz;
        vec3 direction = n.direction_t.xyz;
        // On equal t the first object wins: spheres, then triangles, in file order.
        for (uint s = 0u; s < frame.size.z; ++s) {
            float t = INTERSECT_ROBUST && int(s) == leaving
                ? sphere_left_again(origin, direction, spheres[s].center_radius)
                : sphere_nearest_any(origin, direction, spheres[s].center_radius);
            if (t > 0.0 && t < best) {
                best = t;
                object = int(s);
            }
        }
        for (uint j = 0u; j < frame.size.w; ++j) {
            // A ray never meets the plane it leaves again.
            if (INTERSECT_ROBUST && int(frame.size.z + j) == leaving) continue;
            float t = triangle_any(origin, direction, triangles[j]);
            if (t > 0.0 && t < best) {
                best = t;
                object = int(frame.size.z + j);
            }
        }
        if (object >= 0) {
            vec3 p = origin + best * direction;
            if (uint(object) < frame.size.z) {
                vec4 cr = spheres[object].center_radius;
                if (INTERSECT_ROBUST) p = sphere_point(origin, direction, best, cr);
                // Renormalised: in float32 the hit point is a little off the surface.
                normal = normalize(p - cr.xyz);
            } else {
                Triangle tri = triangles[uint(object) - frame.size.z];
                if (INTERSECT_ROBUST) {
                    vec3 w;
                    triangle_watertight(origin, direction, tri, w);
                    p = w.x * tri.a.xyz + w.y * tri.b.xyz + w.z * tri.c.xyz;
                }
                normal = tri.plane.xyz;
            }
            n.origin_weight.xyz = p;
        }
    }
    n.direction_t.w = best;
    n.normal = normal;
    n.object = object;
    nodes[k] = n;
}
