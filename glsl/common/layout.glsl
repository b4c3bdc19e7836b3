// Data layouts shared by every kernel. Declared once on the host in `src/gpu/layout.rs`;
// its test holds every compiled kernel against that declaration (binding numbers and
// kinds, block and member names, offsets, sizes, strides), so the two cannot drift.
// One descriptor set serves all kernels.

#ifndef PAPRSEK_LAYOUT_GLSL
#define PAPRSEK_LAYOUT_GLSL

struct Sphere {
    vec4 center_radius;
    vec3 color;
    uint material;
};

// Degenerate triangles are dropped on the host, so `plane` (unit normal, d of
// P.N + d = 0) is always well defined.
struct Triangle {
    vec4 a;
    vec4 b;
    vec4 c;
    vec4 plane;
    vec3 color;
    uint material;
};

// Weights precomputed on the host from docs/shading.md: local, reflected, refracted, and
// the highlight's ks = specular / 100.
struct Material {
    vec4 weights;  // wl, wr, wt, ks
    vec4 optics;   // shininess, refractive index, unused, unused
};

struct Light {
    vec4 position;
    vec4 color;
};

// One node of the per-pixel hit stack: the ray that reached this tree node and what it hit.
// A weight of 0 marks a ray that does not exist (its parent did not spawn it). Once
// find_intersection has found a hit, `origin_weight.xyz` holds the hit point instead of the
// ray's origin (which nothing needs any more): the robust methods correct the point, and
// every later kernel reads it from here.
// The object index is an int of its own, never float bits: drivers may rewrite NaN
// patterns that pass through float registers.
struct Node {
    vec4 origin_weight;   // ray origin (the hit point once found), weight relative to parent
    vec4 direction_t;     // unit direction, distance to the hit
    vec3 normal;          // unit geometric normal at the hit
    int object;           // index of the object hit (spheres, then triangles; -1 none);
                          // before the hit is found, the object the ray leaves
};

layout(std140, set = 0, binding = 0) uniform FrameParams {
    vec4 origin;    // camera position
    vec4 forward;   // unit view direction times the image-plane distance in pixels
    vec4 right;
    vec4 up;
    uvec4 size;     // width, height, spheres, triangles
    uvec4 counts;   // lights, depth, 0, 0
    vec4 constants; // ambient, background r, g, b
} frame;

layout(std430, set = 0, binding = 1) readonly buffer Spheres { Sphere spheres[]; };
layout(std430, set = 0, binding = 2) readonly buffer Triangles { Triangle triangles[]; };
layout(std430, set = 0, binding = 3) readonly buffer Materials { Material materials[]; };
layout(std430, set = 0, binding = 4) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 5) buffer HitStack { Node nodes[]; };
layout(std430, set = 0, binding = 6) buffer ColorStack { vec4 colors[]; };
layout(std430, set = 0, binding = 7) buffer FrameBuffer { vec4 pixels[]; };
// Rays traced, by kind (RAY_*), each a 64-bit count as (low, high) words.
layout(std430, set = 0, binding = 8) buffer RayCounters { uint ray_counts[8]; };

const uint RAY_PRIMARY = 0u;
const uint RAY_SHADOW = 1u;
const uint RAY_REFLECTED = 2u;
const uint RAY_REFRACTED = 3u;

// Specialization constant SPEC_COUNT_RAYS on the host: false for timing runs, where the
// counters' atomics would only add cost.
layout(constant_id = 0) const bool COUNT_RAYS = true;
// SPEC_INTERSECT_ROBUST and SPEC_OFFSET_ROBUST: the robust methods (docs/shading.md), or
// the thesis's own when false.
layout(constant_id = 1) const bool INTERSECT_ROBUST = true;
layout(constant_id = 2) const bool OFFSET_ROBUST = true;

// Adds n rays of a kind, carrying into the high word when the low one wraps.
void count_rays(uint kind, uint n) {
    if (!COUNT_RAYS || n == 0u) return;
    uint before = atomicAdd(ray_counts[2u * kind], n);
    if (before > 0xFFFFFFFFu - n) atomicAdd(ray_counts[2u * kind + 1u], 1u);
}

// Which step of the ray-tree walk a dispatch is: set by the host for each dispatch.
layout(push_constant) uniform Step {
    uint slot;         // hit-stack slot of the ray this step works on
    uint color_pos;    // colour-stack position this step reads or writes
    uint tile_start;   // first pixel of the tile, in row-major order
    uint tile_pixels;  // pixels in the tile: one invocation each
    uint leaf;         // 1 when the node is at the depth limit
    uint ray_kind;     // RAY_* of the node's ray, for the counters
} step;

const int NO_OBJECT = -1;
const float FAR = 3.402823e38;

// Stacks are stored slot-major, so neighbouring invocations touch neighbouring memory.
uint node_index(uint slot, uint i) { return slot * step.tile_pixels + i; }
uint color_index(uint pos, uint i) { return pos * step.tile_pixels + i; }

Node empty_node() {
    return Node(vec4(0.0), vec4(0.0), vec3(0.0), NO_OBJECT);
}

// A ray that leaves the surface of `leaving` (NO_OBJECT for none): until
// find_intersection replaces it with the object hit, `object` names the object left, which
// the robust methods never find again where geometry says it cannot be.
Node ray_node(vec3 origin, vec3 direction, float weight, int leaving) {
    return Node(vec4(origin, weight), vec4(direction, 0.0), vec3(0.0), leaving);
}

#endif
