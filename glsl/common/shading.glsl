// Direct light, shadows and ray offsets as docs/shading.md defines them: the float32 twin
// of the CPU reference in src/trace/mod.rs.

#ifndef PAPRSEK_SHADING_GLSL
#define PAPRSEK_SHADING_GLSL

#include "intersect.glsl"
#include "bvh.glsl"
#include "smooth.glsl"

// The thesis's offset: distance a ray starts off the surface at p, 1e-4 max(1, |p|_inf).
real ray_offset(real3 p) {
    real3 a = abs(p);
    return THESIS_OFFSET * max(1.0, max(a.x, max(a.y, a.z)));
}

// The robust offset (Waechter and Binder, Ray Tracing Gems ch. 6): 256 units in the last
// place of each coordinate *as a float32* along the unit normal n, or n / 65536 near the
// origin. The step is part of the shading model, so float64 takes the very same one: a
// float32 unit is 2^29 float64 units in the same binade (offset_robust on the host).
#ifdef PRECISION_F64
// p moved by `ulps` float32 units on its bit pattern (away from zero for ulps > 0): the
// 64-bit add of ulps * 2^29 done on the two 32-bit halves, the carry by hand.
double add_float32_ulps(double p, int ulps) {
    uvec2 bits = unpackDouble2x32(p);  // (low, high)
    uint low_add = uint(ulps) << 29;
    uint low = bits.x + low_add;
    uint carry = low < bits.x ? 1u : 0u;
    uint high = uint(int(bits.y) + (ulps >> 3)) + carry;
    return packDouble2x32(uvec2(low, high));
}
#endif

real3 offset_ray(real3 p, real3 n) {
    ivec3 ulps = ivec3(256.0 * n);
    ivec3 signed_ulps = ivec3(p.x < 0.0 ? -ulps.x : ulps.x, p.y < 0.0 ? -ulps.y : ulps.y,
                              p.z < 0.0 ? -ulps.z : ulps.z);
#ifdef PRECISION_F64
    real3 moved = real3(add_float32_ulps(p.x, signed_ulps.x), add_float32_ulps(p.y, signed_ulps.y),
                        add_float32_ulps(p.z, signed_ulps.z));
#else
    real3 moved = intBitsToFloat(floatBitsToInt(p) + signed_ulps);
#endif
    const real origin = 1.0 / 32.0;
    const real float_scale = 1.0 / 65536.0;
    return real3(abs(p.x) < origin ? p.x + float_scale * n.x : moved.x,
                 abs(p.y) < origin ? p.y + float_scale * n.y : moved.y,
                 abs(p.z) < origin ? p.z + float_scale * n.z : moved.z);
}

// Where a ray leaving the surface at p towards the side n points to starts.
real3 leave(real3 p, real3 n) {
    return OFFSET_ROBUST ? offset_ray(p, n) : p + ray_offset(p) * n;
}

// How far a shadow ray from `origin` goes towards the light at `light`: short of it by the
// thesis's offset there, or by a relative 1e-4 (SHADOW_EPSILON on the host).
real shadow_reach(real3 origin, real3 light) {
    real distance = length(light - origin);
    return OFFSET_ROBUST ? distance * (1.0 - SHADOW_EPSILON) : distance - ray_offset(light);
}

struct Surface {
    real3 color;
    uint material;
};

Surface surface_of(int object) {
    uint sphere_count = frame.size.z;
    if (uint(object) < sphere_count) {
        Sphere s = sphere_at(uint(object));
        return Surface(s.color, s.material);
    }
    Triangle tri = triangle_at(uint(object) - sphere_count);
    return Surface(tri.color, tri.material);
}

// x^n for the highlight, n the shininess (0 or more). GLSL has no float64 pow: the f64
// variant multiplies by squaring for whole n up to 2^16, as the CPU reference's powi does,
// and falls back to float32 pow for any other n.
real highlight_power(real x, real n) {
#ifdef PRECISION_F64
    if (n == floor(n) && n <= 65536.0) {
        uint e = uint(n);
        real result = 1.0;
        real square = x;
        while (e > 0u) {
            if ((e & 1u) != 0u) result *= square;
            square *= square;
            e >>= 1u;
        }
        return result;
    }
    return real(pow(float(x), float(n)));
#else
    return pow(x, n);
#endif
}

// What light j gives the point p (facing normal f, seen along `incoming`, reflected
// direction `mirrored`) if nothing stops its light: wl times the diffuse share plus the
// highlight. False when the light cannot light p (behind the surface, or at p). `l` and
// `reach`: the shadow ray from `origin` that decides.
bool light_share(real3 p, real3 f, real3 mirrored, real3 origin, Surface surface, Material m,
                 uint j, out real3 l, out real reach, out real3 share) {
    l = real3(0.0);
    reach = 0.0;
    share = real3(0.0);
    real3 to_light = lights[j].position.xyz - p;
    real distance = length(to_light);
    if (!(distance > 0.0)) return false;
    l = to_light / distance;
    real cosine = dot(f, l);
    if (cosine <= 0.0) return false;
    reach = shadow_reach(origin, lights[j].position.xyz);
    real3 light_color = lights[j].color.rgb;
    share = m.weights.x * cosine * surface.color * light_color;
    real highlight = dot(mirrored, l);
    if (SPECULAR && m.weights.w > 0.0 && highlight > 0.0) {
        share += m.weights.w * highlight_power(highlight, m.optics.x) * light_color;
    }
    return true;
}

// The ambient share of the surface's own colour: wl * ambient * colour.
real3 ambient_color(Surface surface, Material m) {
    return m.weights.x * frame.constants.x * surface.color;
}

// wl (ambient + diffuse) + specular at a hit shaded by `s`, for a ray along `incoming`
// (docs/shading.md), with the shadow rays traced here, from the shade's light point on the
// geometric surface's side. Counts them in `shadow_rays`.
real3 local_color(Shade s, real3 incoming, int object, inout uint shadow_rays) {
    Surface surface = surface_of(object);
    Material m = materials[surface.material];
    real3 color = ambient_color(surface, m);
    if (!SHADOWS) return color;
    real3 mirrored = reflect(incoming, s.normal);
    real3 origin = leave(s.light_point, s.facing);
    for (uint j = 0u; j < frame.counts.x; ++j) {
        real3 l, share;
        real reach;
        if (!light_share(s.light_point, s.normal, mirrored, origin, surface, m, j, l, reach,
                         share)) continue;
        shadow_rays += 1u;
        real kept = transmission(origin, l, reach, object);
        if (kept == 0.0) continue;
        color += kept * share;
    }
    return color;
}

#endif
