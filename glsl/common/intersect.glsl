// Ray-object intersection exactly as the thesis gives it (SPEC section 1), the float32
// twin of src/trace/intersect.rs.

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

#endif
