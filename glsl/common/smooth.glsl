// Smooth shading (docs/shading.md, "Smooth shading"): the normal light and mirrors see at
// a hit on a triangle with vertex normals, and the point its shadow rays leave from; the
// geometric surface still decides sides and where secondary rays start. The float32 (and
// float64) twin of src/trace/smooth.rs. Compiled out unless SMOOTH_NORMALS.

#ifndef PAPRSEK_SMOOTH_GLSL
#define PAPRSEK_SMOOTH_GLSL

#include "layout.glsl"

// How a hit is shaded: the geometric normal on the ray's side, the shading normal on that
// side, the point shadow rays leave from, and whether the two normals differ. Flat hits
// have normal == facing and light_point the hit point.
struct Shade {
    real3 facing;
    real3 normal;
    real3 light_point;
    bool is_smooth;  // `smooth` is a GLSL keyword
};

Shade flat_shade(real3 p, real3 facing) {
    return Shade(facing, facing, p, false);
}

// The barycentric weights of p for the triangle a, b, c (Shade::barycentric's twin).
real3 barycentric(real3 p, real3 a, real3 b, real3 c) {
    real3 n = cross(b - a, c - a);
    real whole = dot(n, n);
    real wa = dot(cross(c - b, p - b), n) / whole;
    real wb = dot(cross(a - c, p - c), n) / whole;
    return real3(wa, wb, 1.0 - wa - wb);
}

// The shade at hit point p of `object`, met along `direction` on the side of the geometric
// normal `facing` (Shade::smooth on the host): the interpolated vertex normals on facing's
// side, flat where the ray meets them from behind or they give no direction, and Hanika's
// point for shadow rays, never below the geometric surface.
Shade shade_at(int object, real3 p, real3 direction, real3 facing) {
    Shade unbent = flat_shade(p, facing);
    if (!SMOOTH_NORMALS || uint(object) < frame.size.z) return unbent;
    uint t = uint(object) - frame.size.z;
    VertexNormals vn = vertex_normals_at(t);
    if (vn.a.w == 0.0) return unbent;
    Triangle tri = triangle_at(t);
    real3 w = barycentric(p, tri.a.xyz, tri.b.xyz, tri.c.xyz);
    real3 interpolated = w.x * vn.a.xyz + w.y * vn.b.xyz + w.z * vn.c.xyz;
    if (!(dot(interpolated, interpolated) > 0.0)) return unbent;
    real side = dot(interpolated, facing) < 0.0 ? -1.0 : 1.0;
    real3 normal = side * normalize(interpolated);
    if (!(dot(direction, normal) < 0.0)) return unbent;
    // Up to each vertex's tangent plane, by the same weights; only upwards.
    real3 light_point = p;
    light_point += w.x * max(dot(tri.a.xyz - p, side * vn.a.xyz), 0.0) * (side * vn.a.xyz);
    light_point += w.y * max(dot(tri.b.xyz - p, side * vn.b.xyz), 0.0) * (side * vn.b.xyz);
    light_point += w.z * max(dot(tri.c.xyz - p, side * vn.c.xyz), 0.0) * (side * vn.c.xyz);
    return Shade(facing, normal, light_point, true);
}

// The mirror direction about the shading normal, or about the geometric one where the
// shading normal would send it through the surface.
real3 shade_mirror(Shade s, real3 direction) {
    real3 mirrored = reflect(direction, s.normal);
    return s.is_smooth && !(dot(mirrored, s.facing) > 0.0) ? reflect(direction, s.facing)
                                                         : mirrored;
}

#endif
