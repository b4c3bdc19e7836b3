// Direct light, shadows and ray offsets as docs/shading.md defines them: the float32 twin
// of the CPU reference in src/trace/mod.rs.

#ifndef PAPRSEK_SHADING_GLSL
#define PAPRSEK_SHADING_GLSL

#include "intersect.glsl"

// Distance a ray starts off the surface at p: 1e-4 max(1, |p|_inf).
float ray_offset(vec3 p) {
    vec3 a = abs(p);
    return 1e-4 * max(1.0, max(a.x, max(a.y, a.z)));
}

struct Surface {
    vec3 color;
    uint material;
};

Surface surface_of(int object) {
    uint sphere_count = frame.size.z;
    if (uint(object) < sphere_count) {
        return Surface(spheres[object].color, spheres[object].material);
    }
    Triangle tri = triangles[uint(object) - sphere_count];
    return Surface(tri.color, tri.material);
}

// Share of light that travels `reach` along the ray: every surface crossed keeps its
// material's refracted weight.
float transmission(vec3 origin, vec3 direction, float reach) {
    float kept = 1.0;
    for (uint s = 0u; s < frame.size.z; ++s) {
        int crossings = sphere_crossings(origin, direction, spheres[s].center_radius, reach);
        if (crossings > 0) {
            float wt = materials[spheres[s].material].weights.z;
            kept *= crossings == 2 ? wt * wt : wt;
            if (kept == 0.0) return 0.0;
        }
    }
    for (uint k = 0u; k < frame.size.w; ++k) {
        float t = triangle_hit(origin, direction, triangles[k]);
        if (t > 0.0 && t < reach) {
            kept *= materials[triangles[k].material].weights.z;
            if (kept == 0.0) return 0.0;
        }
    }
    return kept;
}

// wl (ambient + diffuse) + specular at point p, facing normal f, for a ray along `incoming`.
// Counts the shadow rays it traces in `shadow_rays`.
vec3 local_color(vec3 p, vec3 f, vec3 incoming, Surface surface, inout uint shadow_rays) {
    Material m = materials[surface.material];
    vec3 mirrored = reflect(incoming, f);
    vec3 origin = p + ray_offset(p) * f;
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    for (uint j = 0u; j < frame.counts.x; ++j) {
        vec3 to_light = lights[j].position.xyz - p;
        float distance = length(to_light);
        if (!(distance > 0.0)) continue;
        vec3 l = to_light / distance;
        float cosine = dot(f, l);
        if (cosine <= 0.0) continue;
        shadow_rays += 1u;
        float reach = length(lights[j].position.xyz - origin) - ray_offset(lights[j].position.xyz);
        float kept = transmission(origin, l, reach);
        if (kept == 0.0) continue;
        vec3 light_color = lights[j].color.rgb;
        diffuse += kept * cosine * surface.color * light_color;
        float highlight = dot(mirrored, l);
        if (m.weights.w > 0.0 && highlight > 0.0) {
            specular += kept * m.weights.w * pow(highlight, m.optics.x) * light_color;
        }
    }
    float ambient = frame.constants.x;
    return m.weights.x * (ambient * surface.color + diffuse) + specular;
}

#endif
