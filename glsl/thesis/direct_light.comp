// Thesis step 3, kernel directLight: the colour the lights give the hit in the given slot
// (ambient, diffuse and specular with hard shadows; no reflection or refraction), times
// the node's weight along its path, pushed on the colour stack. Weighting by the path
// weight here lets indirect_light simply add a node's three entries.
// Reads: hit-stack slot `step.slot`, scene. Writes: colour-stack entry `step.color_pos`,
// the shadow-ray counter.
// variants: render
#version 450
#extension GL_GOOGLE_include_directive : require
#include "../common/kernel.glsl"
#include "../common/shading.glsl"
#include "live_groups.glsl"

void direct_light() {
    uint i = launched_pixel();
    if (i >= step.tile_pixels) return;
    Node n = node_at(node_index(step.slot, i));
    float weight = float(n.origin_weight.w);
    int object = n.object;
    real3 local = frame.constants.yzw;  // background
    if (object >= 0) {
        real3 direction = n.direction_t.xyz;
        real3 p = n.origin_weight.xyz;  // the hit point (find_intersection)
        real3 normal = n.normal;
        real3 facing = dot(direction, normal) < 0.0 ? normal : -normal;
        uint shadow_rays = 0u;
        local = local_color(shade_at(object, p, direction, facing), direction, object,
                            shadow_rays);
        count_rays(RAY_SHADOW, step.level, shadow_rays);
    }
    // A node without a ray (weight 0) adds nothing.
    colors[color_index(step.color_pos, i)] = real4(weight * local, weight);
}

void main() {
    direct_light();
    check_loops();
}
