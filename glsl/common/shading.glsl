// Direct light, shadows and ray offsets as docs/shading.md defines them: the float32 twin
// of the CPU reference in src/trace/mod.rs.

#ifndef PAPRSEK_SHADING_GLSL
#define PAPRSEK_SHADING_GLSL

#include "intersect.glsl"

// The thesis's offset: distance a ray starts off the surface at p, 1e-4 max(1, |p|_inf).
float ray_offset(vec3 p) {
    vec3 a = abs(p);
    return 1e-4 * max(1.0, max(a.x, max(a.y, a.z)));
}

// The robust offset (Waechter and Binder, Ray Tracing Gems ch. 6): 256 units in the last
// place of each coordinate along the unit normal n, or n / 65536 near the origin.
vec3 offset_ray(vec3 p, vec3 n) {
    ivec3 ulps = ivec3(256.0 * n);
    vec3 moved = intBitsToFloat(floatBitsToInt(p) + ivec3(p.x < 0.0 ? -ulps.x : ulps.x,
                                                          p.y < 0.0 ? -ulps.y : ulps.y,
                                                          p.z < 0.0 ? -ulps.z : ulps.z));
    const float origin = 1.0 / 32.0;
    const float float_scale = 1.0 / 65536.0;
    return vec3(abs(p.x) < origin ? p.x + float_scale * n.x : moved.x,
                abs(p.y) < origin ? p.y + float_scale * n.y : moved.y,
                abs(p.z) < origin ? p.z + float_scale * n.z : moved.z);
}

// Where a ray leaving the surface at p towards the side n points to starts.
vec3 leave(vec3 p, vec3 n) {
    return OFFSET_ROBUST ? offset_ray(p, n) : p + ray_offset(p) * n;
}

// How far a shadow ray from `origin` goes towards the light at `light`: short of it by the
// thesis's offset there, or by a relative 1e-4 (SHADOW_EPSILON on the host).
float shadow_reach(vec3 origin, vec3 light) {
    float distance = length(light - origin);
    return OFFSET_ROBUST ? distance * (1.0 - 1e-4) : distance - ray_offset(light);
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
// `leaving`: the object the shadow ray starts on; with the robust methods it is crossed
// only where geometry allows (once, for a ray leaving a sphere inwards).
float transmission(vec3 origin, vec3 direction, float reach, int leaving) {
    float kept = 1.0;
    for (uint s = 0u; s < frame.size.z; ++s) {
        int crossings;
        if (INTERSECT_ROBUST && int(s) == leaving) {
            float t = sphere_left_again(origin, direction, spheres[s].center_radius);
            crossings = int(t > 0.0 && t < reach);
        } else {
            crossings = sphere_crossings_any(origin, direction, spheres[s].center_radius, reach);
        }
        if (crossings > 0) {
            float wt = materials[spheres[s].material].weights.z;
            kept *= crossings == 2 ? wt * wt : wt;
            if (kept == 0.0) return 0.0;
        }
    }
    for (uint k = 0u; k < frame.size.w; ++k) {
        if (INTERSECT_ROBUST && int(frame.size.z + k) == leaving) continue;
        float t = triangle_any(origin, direction, triangles[k]);
        if (t > 0.0 && t < reach) {
            kept *= materials[triangles[k].material].weights.z;
            if (kept == 0.0) return 0.0;
        }
    }
    return kept;
}

// What light j gives the point p (facing normal f, seen along `incoming`, reflected
// direction `mirrored`) if nothing stops its light: wl times the diffuse share plus the
// highlight. False when the light cannot light p (behind the surface, or at p). `l` and
// `reach`: the shadow ray from `origin` that decides.
bool light_share(vec3 p, vec3 f, vec3 mirrored, vec3 origin, Surface surface, Material m,
                 uint j, out vec3 l, out float reach, out vec3 share) {
    l = vec3(0.0);
    reach = 0.0;
    share = vec3(0.0);
    vec3 to_light = lights[j].position.xyz - p;
    float distance = length(to_light);
    if (!(distance > 0.0)) return false;
    l = to_light / distance;
    float cosine = dot(f, l);
    if (cosine <= 0.0) return false;
    reach = shadow_reach(origin, lights[j].position.xyz);
    vec3 light_color = lights[j].color.rgb;
    share = m.weights.x * cosine * surface.color * light_color;
    float highlight = dot(mirrored, l);
    if (SPECULAR && m.weights.w > 0.0 && highlight > 0.0) {
        share += m.weights.w * pow(highlight, m.optics.x) * light_color;
    }
    return true;
}

// The ambient share of the surface's own colour: wl * ambient * colour.
vec3 ambient_color(Surface surface, Material m) {
    return m.weights.x * frame.constants.x * surface.color;
}

// wl (ambient + diffuse) + specular at point p, facing normal f, for a ray along `incoming`
// (docs/shading.md), with the shadow rays traced here. Counts them in `shadow_rays`.
vec3 local_color(vec3 p, vec3 f, vec3 incoming, int object, inout uint shadow_rays) {
    Surface surface = surface_of(object);
    Material m = materials[surface.material];
    vec3 color = ambient_color(surface, m);
    if (!SHADOWS) return color;
    vec3 mirrored = reflect(incoming, f);
    vec3 origin = leave(p, f);
    for (uint j = 0u; j < frame.counts.x; ++j) {
        vec3 l, share;
        float reach;
        if (!light_share(p, f, mirrored, origin, surface, m, j, l, reach, share)) continue;
        shadow_rays += 1u;
        float kept = transmission(origin, l, reach, object);
        if (kept == 0.0) continue;
        color += kept * share;
    }
    return color;
}

#endif
