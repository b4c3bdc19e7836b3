// The steps every schedule takes for one ray, whatever order it takes them in: the nearest
// hit, and the reflected and refracted rays a hit spawns (docs/shading.md). Float32 twins
// of Tracer::nearest and Tracer::trace_from in src/trace/mod.rs.

#ifndef PAPRSEK_TRACE_GLSL
#define PAPRSEK_TRACE_GLSL

#include "intersect.glsl"
#include "shading.glsl"

// A surface point found by a ray.
struct Hit {
    int object;    // spheres, then triangles; NO_OBJECT when the ray hits nothing
    real t;
    real3 point;    // corrected onto the surface by the robust methods
    real3 normal;   // unit geometric normal: outward for spheres, by winding for triangles
};

// The nearest hit along the ray at t > 0; on equal t the first object wins (spheres, then
// triangles, in file order), through the BVH or by brute force (bvh.glsl). `leaving`: the
// object the ray starts on, which the robust methods never find again where geometry says
// it cannot be.
Hit nearest_hit(real3 origin, real3 direction, int leaving) {
    Hit hit = Hit(NO_OBJECT, FAR, real3(0.0), real3(0.0));
    hit.object = nearest_object(origin, direction, leaving, hit.t);
    if (hit.object < 0) return hit;
    real3 p = origin + hit.t * direction;
    if (uint(hit.object) < frame.size.z) {
        real4 cr = sphere_at(uint(hit.object)).center_radius;
        if (INTERSECT_ROBUST) p = sphere_point(origin, direction, hit.t, cr);
        // Renormalised: in float32 the hit point is a little off the surface. A sphere
        // smaller than the precision of its centre can put the point on the centre itself
        // (a radius of 1e-19 at 2.5): then no direction is outward, and the normal faces
        // the ray, as a point-like sphere's would (CPU twin: sphere_normal).
        // A point so near the centre that the squared distance underflows is scaled first.
        real3 outward = p - cr.xyz;
        real largest = max(abs(outward.x), max(abs(outward.y), abs(outward.z)));
        hit.normal = dot(outward, outward) > 0.0 ? normalize(outward)
                   : largest > 0.0 ? normalize(outward / largest)
                   : -direction;
    } else {
        Triangle tri = triangle_at(uint(hit.object) - frame.size.z);
        if (INTERSECT_ROBUST) {
            real3 w;
            triangle_watertight(origin, shear_of(direction), tri, w);
            p = w.x * tri.a.xyz + w.y * tri.b.xyz + w.z * tri.c.xyz;
        }
        hit.normal = tri.plane.xyz;
    }
    hit.point = p;
    return hit;
}

// The side of the surface a ray along `direction` arrives on.
real3 facing_normal(real3 direction, real3 normal) {
    return dot(direction, normal) < 0.0 ? normal : -normal;
}

// The mirror ray at a hit shaded by `s`: its start and (renormalised) direction.
void reflected_ray(real3 p, real3 direction, Shade s, out real3 origin, out real3 dir) {
    origin = leave(p, s.facing);
    // New directions are renormalised, so float32 rounding cannot build up along a path.
    dir = normalize(shade_mirror(s, direction));
}

// Snell's law about the unit normal n on the incoming side, with eta = n1 / n2: false on
// total internal reflection. Robust: decided on sin^2 of the refracted angle, every
// argument of sqrt kept at 0 or above (Vulkan need not keep NaN, so it must never form).
bool snell(real3 direction, real3 n, real eta, out real3 transmitted) {
    real cos_i = -dot(direction, n);
    if (INTERSECT_ROBUST) cos_i = clamp(cos_i, -1.0, 1.0);
    real k = INTERSECT_ROBUST ? 1.0 - eta * eta * max(0.0, 1.0 - cos_i * cos_i)
                               : 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    bool total = INTERSECT_ROBUST ? !(k > 0.0) : k < 0.0;
    transmitted = eta * direction + n * (eta * cos_i - sqrt(max(k, 0.0)));
    return !total;
}

// The transmitted ray at a hit shaded by `s` with refractive index `index` (`normal`: the
// geometric one, whose side says whether the ray enters): Snell's law about the shading
// normal, or the mirror direction from the side the ray came from on total internal
// reflection. Where the shading normal would keep the ray on its side, the geometric
// normal decides (Shade::transmit on the host).
void refracted_ray(real3 p, real3 direction, real3 normal, real index, Shade s,
                   out real3 origin, out real3 dir) {
    bool entering = dot(direction, normal) < 0.0;
    real eta = entering ? 1.0 / index : index;
    real3 transmitted;
    bool through = snell(direction, s.normal, eta, transmitted);
    bool about_facing = false;
    if (SMOOTH_NORMALS && s.is_smooth && through && !(dot(transmitted, s.facing) < 0.0)) {
        through = snell(direction, s.facing, eta, transmitted);
        about_facing = true;
    }
    if (through) {
        origin = leave(p, -s.facing);
        dir = normalize(transmitted);
    } else {
        origin = leave(p, s.facing);
        dir = normalize(about_facing ? reflect(direction, s.facing) : shade_mirror(s, direction));
    }
}

#endif
