// Ray-object intersection: the thesis's tests (SPEC section 1) and the robust ones, the
// float32 twins of src/trace/intersect.rs. `triangle_any` chooses by INTERSECT_ROBUST; the
// sphere's choice is sphere_t's and sphere_factor's (bvh.glsl).

#ifndef PAPRSEK_INTERSECT_GLSL
#define PAPRSEK_INTERSECT_GLSL

#include "exact.glsl"

// Squared distance from the sphere's centre to the ray's line, D^2 of the thesis's step 3,
// taken as |V - tc Rd|^2: the thesis's Vs - tc^2 cancels catastrophically in float32 when
// the sphere is large against the distance to it (a ground sphere of radius 1e4).
real line_distance2(real3 v, real3 direction, real tc) {
    real3 perpendicular = v - tc * direction;
    return dot(perpendicular, perpendicular);
}

// The geometric sphere test: nearest t > 0 (the far root when the origin is inside), or -1.
real sphere_nearest(real3 origin, real3 direction, real4 center_radius) {
    real3 v = center_radius.xyz - origin;
    real vs = dot(v, v);
    real r2 = center_radius.w * center_radius.w;
    bool inside = vs < r2;
    real tc = dot(v, direction);
    if (!inside && tc < 0.0) return -1.0;
    real ts2 = r2 - line_distance2(v, direction, tc);
    if (ts2 < 0.0) return -1.0;
    real ts = sqrt(ts2);
    real t = inside ? tc + ts : tc - ts;
    return t > 0.0 ? t : -1.0;
}

// How many times the segment t in (0, reach) crosses the sphere's surface.
int sphere_crossings(real3 origin, real3 direction, real4 center_radius, real reach) {
    real3 v = center_radius.xyz - origin;
    real tc = dot(v, direction);
    real ts2 = center_radius.w * center_radius.w - line_distance2(v, direction, tc);
    if (ts2 < 0.0) return 0;
    real ts = sqrt(ts2);
    real near = tc - ts;
    real far = tc + ts;
    return int(near > 0.0 && near < reach) + int(far > 0.0 && far < reach);
}

// The plane test and three edge signs (edges count as inside): t > 0, or -1.
real triangle_hit(real3 origin, real3 direction, Triangle tri) {
    real3 n = tri.plane.xyz;
    real denom = dot(direction, n);
    if (denom == 0.0) return -1.0;
    real t = -(dot(origin, n) + tri.plane.w) / denom;
    if (!(t > 0.0)) return -1.0;
    real3 p = origin + t * direction;
    real3 a = tri.a.xyz;
    real3 b = tri.b.xyz;
    real3 c = tri.c.xyz;
    bool inside = dot(cross(b - a, p - a), n) >= 0.0
               && dot(cross(c - b, p - b), n) >= 0.0
               && dot(cross(a - c, p - c), n) >= 0.0;
    return inside ? t : -1.0;
}

// The sphere's two roots by the stable quadratic (Haines et al., Ray Tracing Gems ch. 7),
// near first; false when the line misses. `direction` is of unit length.
// False also when the origin is clearly outside (by 1% of r^2) and the ray heads away:
// then no root lies ahead, and the callers want only roots ahead.
bool sphere_roots(real3 origin, real3 direction, real4 center_radius, out real near, out real far) {
    real3 f = origin - center_radius.xyz;
    real b = -dot(f, direction);
    real r2 = center_radius.w * center_radius.w;
    if (b < 0.0 && dot(f, f) > (real(101.0) / real(100.0)) * r2) return false;
    real3 perpendicular = f + b * direction;
    real discriminant = r2 - dot(perpendicular, perpendicular);
    if (!(discriminant >= 0.0)) return false;
    real q = b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(discriminant);
    if (q == 0.0) return false;
    real c = squares_minus(f, center_radius.w);
    real t0 = c / q;
    // A root within its own rounding error of 0 is no hit ahead (-1): a ray starting on
    // one sphere would otherwise find another that touches it there at t ~ 1e-17. q is
    // off by at most gamma(7) (|f| + r), since |b| <= |f| and the root is at most r (first
    // order: not the discriminant's own error at a tangent; |f| taken as its L1 norm, which
    // is larger and needs no square root). The compensated c is off by at most
    // gamma(3) |f|^2 + gamma(1) r^2: the two roundings of f, the subtraction that forms it,
    // and what compensation leaves. t0 = c / q clears its error when |c| exceeds c's error,
    // t0's share of q's and the division's (all times |q|, so that nothing is divided).
    // CPU twin: roots_clear_their_errors in src/trace/intersect.rs.
    real q_error = gamma_bound(7.0) * (abs(f.x) + abs(f.y) + abs(f.z) + center_radius.w);
    real t0_error = gamma_bound(3.0) * dot(f, f) + gamma_bound(1.0) * r2 + abs(t0) * q_error;
    if (t0 > 0.0 && !(abs(c) * (1.0 - gamma_bound(1.0)) > t0_error)) t0 = -1.0;
    if (q > 0.0 && !(q > q_error)) q = -1.0;
    near = min(t0, q);
    far = max(t0, q);
    return true;
}

// The nearest of sphere_roots's roots ahead, or -1.
real nearest_root(real near, real far) {
    if (near > 0.0) return near;
    return far > 0.0 ? far : -1.0;
}

// How many of sphere_roots's roots lie in (0, reach).
int roots_within(real near, real far, real reach) {
    return int(near > 0.0 && near < reach) + int(far > 0.0 && far < reach);
}

// The robust hit point. Past the sphere's own size (t > r) the point along the ray carries
// the rounding of a long t, and moving it onto the sphere leaves only the centre's and the
// radius's; closer than that (a huge sphere under the eye), the centre is far and the
// point along the ray is the better one. The CPU reference chooses the same way.
real3 sphere_point(real3 origin, real3 direction, real t, real4 center_radius) {
    real3 along = origin + t * direction;
    if (t <= center_radius.w) return along;
    real3 from_center = along - center_radius.xyz;
    real len = length(from_center);
    return len > 0.0 ? center_radius.xyz + from_center * (center_radius.w / len) : along;
}

// The bound on the rounding error of the watertight test's distance times |det| (so that
// nothing is divided: t = t_scaled / det clears it when |t_scaled| does), from the sheared
// vertex coordinates (x, y, z of a, b, c) and the edge functions e: the bound of pbrt-v4's
// Triangle::Intersect (Pharr, Jakob, Humphreys, section 6.8.4), term for term. The CPU twin
// is t_error in src/trace/intersect.rs.
real triangle_t_error(real3 xs, real3 ys, real3 zs, real3 e) {
    real max_x = max(abs(xs.x), max(abs(xs.y), abs(xs.z)));
    real max_y = max(abs(ys.x), max(abs(ys.y), abs(ys.z)));
    real max_z = max(abs(zs.x), max(abs(zs.y), abs(zs.z)));
    real max_e = max(abs(e.x), max(abs(e.y), abs(e.z)));
    real delta_z = gamma_bound(3.0) * max_z;
    real delta_x = gamma_bound(5.0) * (max_x + max_z);
    real delta_y = gamma_bound(5.0) * (max_y + max_z);
    real delta_e = 2.0 * (gamma_bound(2.0) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    return 3.0 * (gamma_bound(3.0) * max_e * max_z + delta_e * max_z + delta_z * max_e);
}

// The watertight test's view of a ray (CPU twin: Shear in src/trace/intersect.rs): the
// axis it moves along most (kz), the other two in the order that keeps the winding, and
// the shear that turns it into +z. It depends on the direction alone, so a search makes it
// once for all its triangles (three divisions fewer a test).
struct Shear {
    int kx;
    int ky;
    int kz;
    real sx;
    real sy;
    real sz;
};

Shear shear_of(real3 direction) {
    real3 ad = abs(direction);
    int kz = ad.x >= ad.y && ad.x >= ad.z ? 0 : (ad.y >= ad.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kz + 2) % 3;
    if (direction[kz] < 0.0) {
        int swap = kx;
        kx = ky;
        ky = swap;
    }
    precise real sx = direction[kx] / direction[kz];
    precise real sy = direction[ky] / direction[kz];
    precise real sz = 1.0 / direction[kz];
    return Shear(kx, ky, kz, sx, sy, sz);
}

// The watertight test (Woop, Benthin, Wald 2013) of the ray from `origin` with `shear`
// (its direction's); edges and vertices count as inside. The edge functions are
// `precise`: contracting them into FMA would compute a shared edge differently for its two
// triangles and open a crack. Returns t > 0 or -1, and the barycentric weights of a, b, c.
real triangle_watertight(real3 origin, Shear shear, Triangle tri, out real3 weights) {
    int kx = shear.kx;
    int ky = shear.ky;
    int kz = shear.kz;
    precise real sx = shear.sx;
    precise real sy = shear.sy;
    precise real sz = shear.sz;
    precise real3 a = tri.a.xyz - origin;
    precise real3 b = tri.b.xyz - origin;
    precise real3 c = tri.c.xyz - origin;
    precise real ax = a[kx] - sx * a[kz];
    precise real ay = a[ky] - sy * a[kz];
    precise real bx = b[kx] - sx * b[kz];
    precise real by = b[ky] - sy * b[kz];
    precise real cx = c[kx] - sx * c[kz];
    precise real cy = c[ky] - sy * c[kz];
    precise real u = cx * by - cy * bx;
    precise real v = ax * cy - ay * cx;
    precise real w = bx * ay - by * ax;
    weights = real3(0.0);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return -1.0;
    precise real det = u + v + w;
    if (det == 0.0 || isinf(det) || isnan(det)) return -1.0;
    precise real az = sz * a[kz];
    precise real bz = sz * b[kz];
    precise real cz = sz * c[kz];
    precise real t_scaled = u * az + v * bz + w * cz;
    real t = t_scaled / det;
    if (!(t > 0.0) || isinf(t)) return -1.0;
    // A distance within its own rounding error of 0 is no hit: a ray starting on the
    // triangle's plane would otherwise find it again at t ~ 1e-17 (hard case 19).
    if (!(abs(t_scaled) > triangle_t_error(real3(ax, bx, cx), real3(ay, by, cy),
                                           real3(az, bz, cz), real3(u, v, w))))
        return -1.0;
    weights = real3(u, v, w) / det;
    return t;
}

// Robust only: for the sphere a ray leaves, the hit geometry allows: none when it leaves
// outwards, the far side when inwards. `meets` and `far` are sphere_roots's answers for
// this ray and sphere.
real left_again(real3 origin, real3 direction, real4 center_radius, bool meets, real far) {
    bool outward = dot(direction, origin - center_radius.xyz) >= 0.0;
    if (outward || !meets) return -1.0;
    return far > 0.0 ? far : -1.0;
}

// The roots of the robust sphere test that a ray may find: both of sphere_roots's, or for
// the sphere the ray leaves (`leaves`) only left_again's far root, near -1; false when the
// line misses. Found once for every answer: a driver that takes both sides of a branch
// (llvmpipe) would otherwise find them twice.
bool allowed_roots(real3 origin, real3 direction, real4 center_radius, bool leaves,
                   out real near, out real far) {
    bool meets = sphere_roots(origin, direction, center_radius, near, far);
    if (!leaves) return meets;
    far = left_again(origin, direction, center_radius, meets, far);
    near = -1.0;
    return true;
}

// True when the triangle's plane lies behind the origin (t < 0): the robust test skips the
// edge functions for those, as the CPU reference does (PlaneTriangle::behind).
bool plane_behind(real3 origin, real3 direction, Triangle tri) {
    return (dot(origin, tri.plane.xyz) + tri.plane.w) * dot(direction, tri.plane.xyz) > 0.0;
}

// `shear` is shear_of(direction), which only the robust test reads.
real triangle_any(real3 origin, real3 direction, Shear shear, Triangle tri) {
    real3 weights;
    if (!INTERSECT_ROBUST) return triangle_hit(origin, direction, tri);
    return plane_behind(origin, direction, tri) ? -1.0
                                                : triangle_watertight(origin, shear, tri, weights);
}

#endif
