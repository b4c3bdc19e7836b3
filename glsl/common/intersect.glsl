// Ray-object intersection: the thesis's tests (SPEC section 1) and the robust ones, the
// float32 twins of src/trace/intersect.rs. `*_any` choose by INTERSECT_ROBUST.

#ifndef PAPRSEK_INTERSECT_GLSL
#define PAPRSEK_INTERSECT_GLSL

// Squared distance from the sphere's centre to the ray's line, D^2 of the thesis's step 3,
// taken as |V - tc Rd|^2: the thesis's Vs - tc^2 cancels catastrophically in float32 when
// the sphere is large against the distance to it (a ground sphere of radius 1e4).
float line_distance2(vec3 v, vec3 direction, float tc) {
    vec3 perpendicular = v - tc * direction;
    return dot(perpendicular, perpendicular);
}

// The geometric sphere test: nearest t > 0 (the far root when the origin is inside), or -1.
float sphere_nearest(vec3 origin, vec3 direction, vec4 center_radius) {
    vec3 v = center_radius.xyz - origin;
    float vs = dot(v, v);
    float r2 = center_radius.w * center_radius.w;
    bool inside = vs < r2;
    float tc = dot(v, direction);
    if (!inside && tc < 0.0) return -1.0;
    float ts2 = r2 - line_distance2(v, direction, tc);
    if (ts2 < 0.0) return -1.0;
    float ts = sqrt(ts2);
    float t = inside ? tc + ts : tc - ts;
    return t > 0.0 ? t : -1.0;
}

// How many times the segment t in (0, reach) crosses the sphere's surface.
int sphere_crossings(vec3 origin, vec3 direction, vec4 center_radius, float reach) {
    vec3 v = center_radius.xyz - origin;
    float tc = dot(v, direction);
    float ts2 = center_radius.w * center_radius.w - line_distance2(v, direction, tc);
    if (ts2 < 0.0) return 0;
    float ts = sqrt(ts2);
    float near = tc - ts;
    float far = tc + ts;
    return int(near > 0.0 && near < reach) + int(far > 0.0 && far < reach);
}

// The plane test and three edge signs (edges count as inside): t > 0, or -1.
float triangle_hit(vec3 origin, vec3 direction, Triangle tri) {
    vec3 n = tri.plane.xyz;
    float denom = dot(direction, n);
    if (denom == 0.0) return -1.0;
    float t = -(dot(origin, n) + tri.plane.w) / denom;
    if (!(t > 0.0)) return -1.0;
    vec3 p = origin + t * direction;
    vec3 a = tri.a.xyz;
    vec3 b = tri.b.xyz;
    vec3 c = tri.c.xyz;
    bool inside = dot(cross(b - a, p - a), n) >= 0.0
               && dot(cross(c - b, p - b), n) >= 0.0
               && dot(cross(a - c, p - c), n) >= 0.0;
    return inside ? t : -1.0;
}

// The sphere's two roots by the stable quadratic (Haines et al., Ray Tracing Gems ch. 7),
// near first; false when the line misses. `direction` is of unit length.
// |f|^2 - r^2 without the cancellation of two large squares: each square split into its
// rounded value and its exact rounding error (fma), the large parts summed and differenced
// first. For an eye 1 unit above a sphere of radius 1e5 this is the difference between
// t off by 0.2% and t to float32 accuracy (hard case 2). `precise` keeps the compiler from
// folding fma(a, a, -a*a) to zero.
float squares_minus(vec3 f, float r) {
    precise vec3 squares = f * f;
    precise vec3 errors = fma(f, f, -squares);
    precise float rr = r * r;
    precise float err_r = fma(r, r, -rr);
    // The largest square first: the sum of the other two and the difference with r^2
    // lose least.
    precise float largest = max(squares.x, max(squares.y, squares.z));
    precise float rest = squares.x + squares.y + squares.z - largest;
    precise float head = (largest - rr) + rest;
    return head + ((errors.x + errors.y + errors.z) - err_r);
}

// False also when the origin is clearly outside (by 1% of r^2) and the ray heads away:
// then no root lies ahead, and the callers want only roots ahead.
bool sphere_roots(vec3 origin, vec3 direction, vec4 center_radius, out float near, out float far) {
    vec3 f = origin - center_radius.xyz;
    float b = -dot(f, direction);
    float r2 = center_radius.w * center_radius.w;
    if (b < 0.0 && dot(f, f) > 1.01 * r2) return false;
    vec3 perpendicular = f + b * direction;
    float discriminant = r2 - dot(perpendicular, perpendicular);
    if (!(discriminant >= 0.0)) return false;
    float q = b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(discriminant);
    if (q == 0.0) return false;
    float c = squares_minus(f, center_radius.w);
    float t0 = c / q;
    near = min(t0, q);
    far = max(t0, q);
    return true;
}

float sphere_nearest_robust(vec3 origin, vec3 direction, vec4 center_radius) {
    float near, far;
    if (!sphere_roots(origin, direction, center_radius, near, far)) return -1.0;
    if (near > 0.0) return near;
    return far > 0.0 ? far : -1.0;
}

int sphere_crossings_robust(vec3 origin, vec3 direction, vec4 center_radius, float reach) {
    float near, far;
    if (!sphere_roots(origin, direction, center_radius, near, far)) return 0;
    return int(near > 0.0 && near < reach) + int(far > 0.0 && far < reach);
}

// The robust hit point. Past the sphere's own size (t > r) the point along the ray carries
// the rounding of a long t, and moving it onto the sphere leaves only the centre's and the
// radius's; closer than that (a huge sphere under the eye), the centre is far and the
// point along the ray is the better one. The CPU reference chooses the same way.
vec3 sphere_point(vec3 origin, vec3 direction, float t, vec4 center_radius) {
    vec3 along = origin + t * direction;
    if (t <= center_radius.w) return along;
    vec3 from_center = along - center_radius.xyz;
    float len = length(from_center);
    return len > 0.0 ? center_radius.xyz + from_center * (center_radius.w / len) : along;
}

// The watertight test (Woop, Benthin, Wald 2013); edges and vertices count as inside. The
// edge functions are `precise`: contracting them into FMA would compute a shared edge
// differently for its two triangles and open a crack. Returns t > 0 or -1, and the
// barycentric weights of a, b, c.
float triangle_watertight(vec3 origin, vec3 direction, Triangle tri, out vec3 weights) {
    vec3 ad = abs(direction);
    int kz = ad.x >= ad.y && ad.x >= ad.z ? 0 : (ad.y >= ad.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kz + 2) % 3;
    if (direction[kz] < 0.0) {
        int swap = kx;
        kx = ky;
        ky = swap;
    }
    precise float sx = direction[kx] / direction[kz];
    precise float sy = direction[ky] / direction[kz];
    precise float sz = 1.0 / direction[kz];
    precise vec3 a = tri.a.xyz - origin;
    precise vec3 b = tri.b.xyz - origin;
    precise vec3 c = tri.c.xyz - origin;
    precise float ax = a[kx] - sx * a[kz];
    precise float ay = a[ky] - sy * a[kz];
    precise float bx = b[kx] - sx * b[kz];
    precise float by = b[ky] - sy * b[kz];
    precise float cx = c[kx] - sx * c[kz];
    precise float cy = c[ky] - sy * c[kz];
    precise float u = cx * by - cy * bx;
    precise float v = ax * cy - ay * cx;
    precise float w = bx * ay - by * ax;
    weights = vec3(0.0);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return -1.0;
    precise float det = u + v + w;
    if (det == 0.0 || isinf(det) || isnan(det)) return -1.0;
    precise float t_scaled = u * (sz * a[kz]) + v * (sz * b[kz]) + w * (sz * c[kz]);
    float t = t_scaled / det;
    if (!(t > 0.0) || isinf(t)) return -1.0;
    weights = vec3(u, v, w) / det;
    return t;
}

// Robust only: for the sphere a ray leaves, the hit geometry allows: none when it leaves
// outwards, the far side when inwards.
float sphere_left_again(vec3 origin, vec3 direction, vec4 center_radius) {
    float near, far;
    bool outward = dot(direction, origin - center_radius.xyz) >= 0.0;
    if (outward || !sphere_roots(origin, direction, center_radius, near, far)) return -1.0;
    return far > 0.0 ? far : -1.0;
}

float sphere_nearest_any(vec3 origin, vec3 direction, vec4 center_radius) {
    return INTERSECT_ROBUST ? sphere_nearest_robust(origin, direction, center_radius)
                            : sphere_nearest(origin, direction, center_radius);
}

int sphere_crossings_any(vec3 origin, vec3 direction, vec4 center_radius, float reach) {
    return INTERSECT_ROBUST ? sphere_crossings_robust(origin, direction, center_radius, reach)
                            : sphere_crossings(origin, direction, center_radius, reach);
}

// True when the triangle's plane lies behind the origin (t < 0): the robust test skips the
// edge functions for those, as the CPU reference does (PlaneTriangle::behind).
bool plane_behind(vec3 origin, vec3 direction, Triangle tri) {
    return (dot(origin, tri.plane.xyz) + tri.plane.w) * dot(direction, tri.plane.xyz) > 0.0;
}

float triangle_any(vec3 origin, vec3 direction, Triangle tri) {
    vec3 weights;
    if (!INTERSECT_ROBUST) return triangle_hit(origin, direction, tri);
    return plane_behind(origin, direction, tri) ? -1.0
                                                : triangle_watertight(origin, direction, tri, weights);
}

#endif
