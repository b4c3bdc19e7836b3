// Thesis step 2, kernel findIntersection: the nearest object along the ray in the given
// hit-stack slot, and the normal there. Runs for every pixel; a ray of weight 0 (one that
// its parent did not spawn) is marked as hitting nothing without being traced.
// Reads: hit-stack slot `step.slot` (ray), spheres, triangles. Writes: the same node (t,
// normal, object), the counter of the ray's kind.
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
    int object = NO_OBJECT;
    float best = FAR;
    vec3 normal = vec3(0.0);
    if (n.origin_weight.w > 0.0) {
        count_rays(step.ray_kind, 1u);
        vec3 origin = n.origin_weight.xyz;
        vec3 direction = n.direction_t.xyz;
        // On equal t the first object wins: spheres, then triangles, in file order.
        for (uint s = 0u; s < frame.size.z; ++s) {
            float t = sphere_nearest(origin, direction, spheres[s].center_radius);
            if (t > 0.0 && t < best) {
                best = t;
                object = int(s);
            }
        }
        for (uint j = 0u; j < frame.size.w; ++j) {
            float t = triangle_hit(origin, direction, triangles[j]);
            if (t > 0.0 && t < best) {
                best = t;
                object = int(frame.size.z + j);
            }
        }
        if (object >= 0) {
            if (uint(object) < frame.size.z) {
                vec4 cr = spheres[object].center_radius;
                // Renormalised: in float32 the hit point is a little off the surface.
                normal = normalize(origin + best * direction - cr.xyz);
            } else {
                normal = triangles[uint(object) - frame.size.z].plane.xyz;
            }
        }
    }
    n.direction_t.w = best;
    n.normal = normal;
    n.object = object;
    nodes[k] = n;
}
