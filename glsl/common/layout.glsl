// Data layouts shared by every kernel. Declared once on the host in `src/gpu/layout.rs`;
// its test holds every compiled kernel against that declaration (binding numbers and
// kinds, block and member names, offsets, sizes, strides), so the two cannot drift.
// One descriptor set serves all kernels.

#ifndef PAPRSEK_LAYOUT_GLSL
#define PAPRSEK_LAYOUT_GLSL

#include "loop_guard.glsl"

#include "real.glsl"

struct Sphere {
    real4 center_radius;
    real3 color;
    uint material;
};

// Degenerate triangles are dropped on the host, so `plane` (unit normal, d of
// P.N + d = 0) is always well defined.
struct Triangle {
    real4 a;
    real4 b;
    real4 c;
    real4 plane;
    real3 color;
    uint material;
};

// A smooth triangle's unit vertex normals (docs/shading.md, "Smooth shading"), by the
// triangle's index; a.w is 1 for a smooth triangle and 0 for a flat one. A scene without
// smooth triangles binds one flat entry, which SMOOTH_NORMALS off never reads.
struct VertexNormals {
    real4 a;
    real4 b;
    real4 c;
};

// Weights precomputed on the host from docs/shading.md: local, reflected, refracted, and
// the highlight's ks = specular / 100.
struct Material {
    real4 weights;  // wl, wr, wt, ks
    real4 optics;   // shininess, refractive index, unused, unused
};

struct Light {
    real4 position;
    real4 color;
};

// One node of the per-pixel hit stack: the ray that reached this tree node and what it hit.
// The weight is the ray's float32 weight along its path (the product of the material
// weights from the primary ray down); 0 marks a ray that does not exist (its parent did
// not spawn it, or the cutoff stopped it). Once
// find_intersection has found a hit, `origin_weight.xyz` holds the hit point instead of the
// ray's origin (which nothing needs any more): the robust methods correct the point, and
// every later kernel reads it from here.
// The object index is an int of its own, never float bits: drivers may rewrite NaN
// patterns that pass through float registers.
struct Node {
    real4 origin_weight;   // ray origin (the hit point once found), weight along the path
    real4 direction_t;     // unit direction, distance to the hit
    real3 normal;          // unit geometric normal at the hit
    int object;           // index of the object hit (spheres, then triangles; -1 none);
                          // before the hit is found, the object the ray leaves
};

layout(std140, set = 0, binding = 0) uniform FrameParams {
    real4 origin;    // camera position
    real4 forward;   // unit view direction times the image-plane distance in pixels
    real4 right;
    real4 up;
    uvec4 size;     // width, height, spheres, triangles
    uvec4 counts;   // lights, depth traced (the effective depth), samples per pixel,
                    // LOOP_GUARD_SEED (loop_guard.glsl)
    real4 constants; // ambient, background r, g, b
    real4 cutoff;    // contribution cutoff (traced_weight), 0, 0, 0
} frame_params;

// The kernels read FrameParams and Step through `frame` and `step`, copies taken as each
// invocation starts, because of one driver. lavapipe (Mesa's llvmpipe) compiles a kernel
// again at every dispatch when its branches or loops depend on values of a uniform block
// or of the push constants: it folds the values into a copy of the kernel and optimizes
// that copy (uniform inlining). For the wavefront's trace kernel that was about 6 ms of
// every dispatch, 13% of a 700x700 frame (docs/BENCHMARKS.md, "Kernels compiled once"). A
// value passed through subgroupBroadcastFirst is the same value, but not one the driver
// can fold, so where the host sets SPEC_OPAQUE_UNIFORMS (on CPU devices) the kernels that
// have subgroup operations (SUBGROUP_KERNEL) take their copies through it. Elsewhere a
// copy is the plain value, which compilers fold away.
#ifdef SUBGROUP_KERNEL
#extension GL_KHR_shader_subgroup_ballot : require
layout(constant_id = 11) const bool OPAQUE_UNIFORMS = false;
uint opaque_uniform(uint v) { return OPAQUE_UNIFORMS ? subgroupBroadcastFirst(v) : v; }
uvec4 opaque_uniform(uvec4 v) { return OPAQUE_UNIFORMS ? subgroupBroadcastFirst(v) : v; }
#else
uint opaque_uniform(uint v) { return v; }
uvec4 opaque_uniform(uvec4 v) { return v; }
#endif

// FrameParams's members, in its order. Its floats are not in any kernel's branches.
struct FrameValues {
    real4 origin;
    real4 forward;
    real4 right;
    real4 up;
    uvec4 size;
    uvec4 counts;
    real4 constants;
    real4 cutoff;
};
FrameValues frame = FrameValues(
    frame_params.origin, frame_params.forward, frame_params.right, frame_params.up,
    opaque_uniform(frame_params.size), opaque_uniform(frame_params.counts),
    frame_params.constants, frame_params.cutoff);

// The scene's arrays (bindings 1-4, 13 and 14) are storage buffers, or in the `uniform`
// variant of every kernel (SCENE_IN_UNIFORMS, the host's `SceneMemory::Uniform`, a CPU
// device) texels of four 32-bit words for the spheres, triangles and vertex normals, and
// uniform blocks of UNIFORM_BLOCK_BYTES for the materials and lights. llvmpipe (lavapipe)
// reads a storage buffer lane by lane, a bounds check, a branch and a trip through memory
// per lane and word, a uniform block by a gather, or by one load where every lane reads the
// same word (a loop over the lights), and a texel with one 16-byte load a lane; a texel
// buffer has no 64 KiB bound. The bytes are the same (every struct is a multiple of 16
// bytes, and the kernels decode the host's std430 layout from the texels: sphere_at,
// triangle_at, vertex_normals_at).
#ifdef SCENE_IN_UNIFORMS
#ifdef PRECISION_F64
#define REAL_BYTES 8
// Texels of one real4.
#define REAL4_TEXELS 2
// Two doubles from a texel's four words (low word first, as the host lays them out).
dvec2 doubles(uvec4 t) { return dvec2(packDouble2x32(t.xy), packDouble2x32(t.zw)); }
#else
#define REAL_BYTES 4
#define REAL4_TEXELS 1
#endif
layout(set = 0, binding = 1) uniform usamplerBuffer sphere_texels;
layout(set = 0, binding = 2) uniform usamplerBuffer triangle_texels;
layout(std140, set = 0, binding = 3) uniform Materials {
    Material materials[UNIFORM_BLOCK_BYTES / (8 * REAL_BYTES)];
};
layout(std140, set = 0, binding = 4) uniform Lights {
    Light lights[UNIFORM_BLOCK_BYTES / (8 * REAL_BYTES)];
};
layout(set = 0, binding = 14) uniform usamplerBuffer normal_texels;

// The real4 from texel t on, and t moved past it.
real4 texel_real4(usamplerBuffer texels, inout int t) {
#ifdef PRECISION_F64
    dvec4 v = dvec4(doubles(texelFetch(texels, t)), doubles(texelFetch(texels, t + 1)));
#else
    vec4 v = uintBitsToFloat(texelFetch(texels, t));
#endif
    t += REAL4_TEXELS;
    return v;
}

// A real3 and the uint after it (in the real3's fourth word at f32, after its 24 bytes at
// f64) from texel t on, and t moved past them.
void texel_real3_uint(usamplerBuffer texels, inout int t, out real3 v, out uint u) {
#ifdef PRECISION_F64
    uvec4 b = texelFetch(texels, t + 1);
    v = dvec3(doubles(texelFetch(texels, t)), packDouble2x32(b.xy));
    u = b.z;
#else
    uvec4 a = texelFetch(texels, t);
    v = uintBitsToFloat(a.xyz);
    u = a.w;
#endif
    t += REAL4_TEXELS;
}

Sphere sphere_at(uint o) {
    int t = int(2u * REAL4_TEXELS * o);
    Sphere s;
    s.center_radius = texel_real4(sphere_texels, t);
    texel_real3_uint(sphere_texels, t, s.color, s.material);
    return s;
}

Triangle triangle_at(uint i) {
    int t = int(5u * REAL4_TEXELS * i);
    Triangle tri;
    tri.a = texel_real4(triangle_texels, t);
    tri.b = texel_real4(triangle_texels, t);
    tri.c = texel_real4(triangle_texels, t);
    tri.plane = texel_real4(triangle_texels, t);
    texel_real3_uint(triangle_texels, t, tri.color, tri.material);
    return tri;
}

VertexNormals vertex_normals_at(uint i) {
    int t = int(3u * REAL4_TEXELS * i);
    VertexNormals n;
    n.a = texel_real4(normal_texels, t);
    n.b = texel_real4(normal_texels, t);
    n.c = texel_real4(normal_texels, t);
    return n;
}
#else
layout(std430, set = 0, binding = 1) readonly buffer Spheres { Sphere spheres[]; };
layout(std430, set = 0, binding = 2) readonly buffer Triangles { Triangle triangles[]; };
layout(std430, set = 0, binding = 3) readonly buffer Materials { Material materials[]; };
layout(std430, set = 0, binding = 4) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 14) readonly buffer ShadingNormals {
    VertexNormals vertex_normals[];
};

Sphere sphere_at(uint o) { return spheres[o]; }
Triangle triangle_at(uint i) { return triangles[i]; }
VertexNormals vertex_normals_at(uint i) { return vertex_normals[i]; }
#endif
layout(std430, set = 0, binding = 5) buffer HitStack { Node nodes[]; };
layout(std430, set = 0, binding = 6) buffer ColorStack { real4 colors[]; };

// The thesis schedule's stacks as the kernels read them: in the `uniform` variant (a CPU
// device) as texels of views of the same buffers (bindings 19 and 20), for the reason the
// queues are (`queued_ray` below); elsewhere from the storage buffers, through which every
// kernel writes them.
#ifdef SCENE_IN_UNIFORMS
layout(set = 0, binding = 19) uniform usamplerBuffer node_texels;
layout(set = 0, binding = 20) uniform usamplerBuffer color_texels;

Node node_at(uint k) {
    int t = int(3u * REAL4_TEXELS * k);
    Node n;
    n.origin_weight = texel_real4(node_texels, t);
    n.direction_t = texel_real4(node_texels, t);
    uint object;
    texel_real3_uint(node_texels, t, n.normal, object);
    n.object = int(object);
    return n;
}

real4 color_at(uint k) {
    int t = int(REAL4_TEXELS * k);
    return texel_real4(color_texels, t);
}
#else
Node node_at(uint k) { return nodes[k]; }
real4 color_at(uint k) { return colors[k]; }
#endif
// The tile's pixels as linear RGB, three floats each (no padding: the frame is copied to
// host memory as it is, and every byte crosses the bus).
layout(std430, set = 0, binding = 7) buffer FrameBuffer { float pixels[]; };
// Rays traced, by tree level and kind (RAY_*), each a 64-bit count as (low, high) words,
// then the frame's status word (STATUS_*). The sizes are macros from src/constants.rs.
layout(std430, set = 0, binding = 8) buffer RayCounters { uint ray_counts[COUNTER_WORDS]; };

// A ray waiting in a wavefront queue; a shadow ray waiting in the shadow queue, with what
// its light gives the pixel when nothing stops it.
struct QueuedRay {
    real4 origin_weight;  // origin, float32 weight along the path
    real3 direction;
    int leaving;         // the object the ray leaves (NO_OBJECT: none)
    uint pixel;          // pixel of the tile
    uint kind;           // RAY_*
};
struct ShadowRay {
    real4 origin_reach;   // origin, how far the ray goes
    real3 direction;
    int leaving;
    real3 contribution;   // diffuse and specular of the light, times the path weight
    uint pixel;
};
layout(std430, set = 0, binding = 9) buffer RayQueues { QueuedRay queued[]; };
layout(std430, set = 0, binding = 10) buffer ShadowQueue { ShadowRay shadows[]; };

// The queues' entries as the kernels that drain them read them: in the `uniform` variant
// (a CPU device) as texels of four 32-bit words of views of the same buffers (bindings 17
// and 18), elsewhere from the storage buffers. llvmpipe reads a storage buffer word by word
// and lane by lane, each word put into its vector through memory, and a texel with one
// 16-byte load a lane: loading a 48-byte shadow ray cost `shadow` about a fifth of its time
// (docs/BENCHMARKS.md, "Queue entries read as texels"). The words are the structs' std430
// bytes (the host's GpuQueuedRay and GpuShadowRay), four to a texel.
#ifdef SCENE_IN_UNIFORMS
layout(set = 0, binding = 17) uniform usamplerBuffer queued_texels;
layout(set = 0, binding = 18) uniform usamplerBuffer shadow_texels;
#endif

// Entry `entry` of RayQueues. Its pixel and kind follow `leaving` in the same texel at f64
// and in the next at f32, so it is decoded by hand rather than by texel_real3_uint.
QueuedRay queued_ray(uint entry) {
#ifndef SCENE_IN_UNIFORMS
    return queued[entry];
#elif defined(PRECISION_F64)
    // origin_weight bytes 0-31, direction 32-55, leaving 56, pixel 60, kind 64 (96 bytes).
    int t = 6 * int(entry);
    uvec4 c = texelFetch(queued_texels, t + 2);
    uvec4 d = texelFetch(queued_texels, t + 3);
    return QueuedRay(dvec4(doubles(texelFetch(queued_texels, t)),
                           doubles(texelFetch(queued_texels, t + 1))),
                     dvec3(doubles(c), packDouble2x32(d.xy)), int(d.z), d.w,
                     texelFetch(queued_texels, t + 4).x);
#else
    // origin_weight bytes 0-15, direction 16-27, leaving 28, pixel 32, kind 36 (48 bytes).
    int t = 3 * int(entry);
    uvec4 b = texelFetch(queued_texels, t + 1);
    uvec4 c = texelFetch(queued_texels, t + 2);
    return QueuedRay(uintBitsToFloat(texelFetch(queued_texels, t)), uintBitsToFloat(b.xyz),
                     int(b.w), c.x, c.y);
#endif
}

// Entry `entry` of ShadowQueue: a real4, then two (real3, word) pairs, as a Node is.
ShadowRay shadow_ray(uint entry) {
#ifndef SCENE_IN_UNIFORMS
    return shadows[entry];
#else
    int t = int(3u * REAL4_TEXELS * entry);
    ShadowRay s;
    s.origin_reach = texel_real4(shadow_texels, t);
    uint leaving;
    texel_real3_uint(shadow_texels, t, s.direction, leaving);
    s.leaving = int(leaving);
    texel_real3_uint(shadow_texels, t, s.contribution, s.pixel);
    return s;
#endif
}
// Per level: indirect dispatch sizes and fill counts of the wavefront's queues
// (wavefront.glsl).
layout(std430, set = 0, binding = 11) buffer QueueState { uint queue_state[QUEUE_STATE_WORDS]; };
// Per pixel of the tile: r, g, b as 64-bit fixed-point integers (low, high words; 32
// fraction bits), then 2 unused words. Integer sums do not depend on the order of adding.
layout(std430, set = 0, binding = 12) buffer Accumulator { uint sums[]; };
// The shadow queue's entries whose crossings the wavefront's `shadow` could not multiply in
// order, for `shadow_sorted` to walk again.
layout(std430, set = 0, binding = 15) buffer ShadowsToSort { uint to_sort[]; };
// The thesis schedule's lists of the workgroups where each node of its walk has a ray, and
// their dispatch sizes (glsl/thesis/live_groups.glsl).
layout(std430, set = 0, binding = 16) buffer LiveGroups { uint live_groups[]; };

// The flattened BVH (src/bvh/mod.rs, docs/bvh.md): its nodes, the root first, then an
// entry per object of its leaves, in leaf order (sphere_in in bvh.glsl). Each node holds
// both children's boxes (float32 in both precisions, rounded outward on the host). A child
// with count > 0 is a leaf: `count & ~LEAF_OF_TRIANGLES` object entries from entry
// `child`, triangles when the count has LEAF_OF_TRIANGLES and spheres when not; with count
// 0 it is node `child`, or no child at all when `child` is 0 (the root is nobody's child).
struct BvhNode {
    vec3 lo_a;
    uint child_a;
    vec3 hi_a;
    uint count_a;
    vec3 lo_b;
    uint child_b;
    vec3 hi_b;
    uint count_b;
};
// In the `uniform` variant (a CPU device) the entries are texels of four 32-bit words,
// four to an entry, fetched a texel a lane at a time where a uniform block is read a word
// a lane at a time (docs/gpu.md, "Where the scene's arrays live"); they are not bounded by
// a uniform block's 64 KiB.
#ifdef SCENE_IN_UNIFORMS
layout(set = 0, binding = 13) uniform usamplerBuffer bvh_texels;
BvhNode bvh_entry(uint i) {
    int first = int(4u * i);
    uvec4 a = texelFetch(bvh_texels, first);
    uvec4 b = texelFetch(bvh_texels, first + 1);
    uvec4 c = texelFetch(bvh_texels, first + 2);
    uvec4 d = texelFetch(bvh_texels, first + 3);
    return BvhNode(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w,
                   uintBitsToFloat(c.xyz), c.w, uintBitsToFloat(d.xyz), d.w);
}
#else
layout(std430, set = 0, binding = 13) readonly buffer BvhEntries { BvhNode bvh_entries[]; };
BvhNode bvh_entry(uint i) { return bvh_entries[i]; }
#endif

// Specialization constant SPEC_COUNT_RAYS on the host: false for timing runs, where the
// counters' atomics would only add cost.
layout(constant_id = 0) const bool COUNT_RAYS = true;
// SPEC_INTERSECT_ROBUST and SPEC_OFFSET_ROBUST: the robust methods (docs/shading.md), or
// the thesis's own when false.
layout(constant_id = 1) const bool INTERSECT_ROBUST = true;
layout(constant_id = 2) const bool OFFSET_ROBUST = true;
// SPEC_REFLECTION .. SPEC_SPECULAR: the effects the frame calls for (scene::Features);
// false compiles the effect out.
layout(constant_id = 3) const bool REFLECTION = true;
layout(constant_id = 4) const bool REFRACTION = true;
layout(constant_id = 5) const bool SHADOWS = true;
layout(constant_id = 6) const bool SPECULAR = true;
// SPEC_ACCEL_BVH: rays traverse the BVH; false tests every object (the thesis's brute
// force).
layout(constant_id = 8) const bool ACCEL_BVH = true;
// FRUGAL_LOOPS: brute-force searches spend as few loop turns as they can, for a driver that
// caps an invocation's loop turns (loop_guard.glsl; gpu::frugal_loops on the host), and
// the BVH's walk takes the fewest turns (walk_bvh). A kernel
// variant (`frugal`, FRUGAL_SEARCHES), not a specialization constant: its unrolled
// searches are four fifths of a kernel's SPIR-V, which every other pipeline would carry to
// the driver only to compile and drop (7x a pipeline's making on lavapipe).
#ifdef FRUGAL_SEARCHES
const bool FRUGAL_LOOPS = true;
#else
const bool FRUGAL_LOOPS = false;
#endif
// SPEC_WALK_BY_STEPS and SPEC_SHADOWS_SORTED_APART: the shapes of loop and kernel that suit
// a CPU driver, set in the CPU shape (gpu::KernelShape). llvmpipe runs a subgroup
// as one SIMD vector and pays, every turn of a loop, for all of its body, whichever lanes
// take it: there the BVH's walk takes a loop per kind of step (walk_bvh_by_steps) and the
// wavefront walks the few shadow rays whose crossings must be sorted again in a kernel of
// their own (wavefront/shadow_sorted.comp). A GPU skips what no lane of a warp takes and
// pays for the extra loops and launches instead: there the walk is one loop
// (walk_bvh_in_one_loop) and `shadow` sorts its own rays' crossings (docs/BENCHMARKS.md,
// "Kernels shaped for the device").
layout(constant_id = 9) const bool WALK_BY_STEPS = false;
layout(constant_id = 12) const bool SHADOWS_SORTED_APART = false;
// SPEC_LIVE_GROUPS: the thesis schedule launches each node below the root only for the
// workgroups its parent spawned a ray in (glsl/thesis/live_groups.glsl), set in the CPU
// shape: llvmpipe pays for an invocation whose slot holds no ray as for one that traces.
layout(constant_id = 13) const bool LIVE_GROUPS = false;
// SPEC_SHADOWS_BESIDE_TRACE: the wavefront traces each level's shadow rays in the launch
// that traces the next level's rays (wavefront/trace_shadow.comp), all but the last
// level's and those above FIRST_LEVEL_BESIDE_SHADOWS - 1 (wavefront.glsl, shadows_beside),
// set in the GPU shape for frames of up to SHADOWS_BESIDE_MOST_PIXELS pixels: a GPU runs
// the two side by side, where each would leave it part idle at the tail of its own launch
// and at the barrier after it. A CPU driver gains nothing from it (llvmpipe gives each
// thread a fixed half of a launch).
layout(constant_id = 14) const bool SHADOWS_BESIDE_TRACE = false;
// SPEC_SMOOTH_NORMALS: some triangle is shaded with vertex normals (smooth.glsl); false
// compiles smooth shading out, so a scene without smooth meshes pays nothing for it.
layout(constant_id = 10) const bool SMOOTH_NORMALS = false;

// Adds n to the 64-bit count at words (i, i + 1) of the counters buffer, carrying into the
// high word when the low one wraps.
void add_to_count(uint i, uint n) {
    uint before = atomicAdd(ray_counts[i], n);
    if (before > 0xFFFFFFFFu - n) atomicAdd(ray_counts[i + 1u], 1u);
}

// Adds n rays of a kind at a tree level.
void count_rays(uint kind, uint level, uint n) {
    if (!COUNT_RAYS || n == 0u) return;
    add_to_count(2u * (min(level, RAY_LEVELS - 1u) * RAY_KINDS + kind), n);
}

// Writes pixel i of the tile.
void write_pixel(uint i, real3 c) {
    pixels[PIXEL_FLOATS * i] = float(c.r);
    pixels[PIXEL_FLOATS * i + 1u] = float(c.g);
    pixels[PIXEL_FLOATS * i + 2u] = float(c.b);
}

// Raises a flag of the frame's status word (STATUS_*), which the host reads after the frame.
void raise_status(uint flag) {
    atomicOr(ray_counts[STATUS_WORD], flag);
}

// The last step of every kernel with loops: tells the host when the driver cut them short.
void check_loops() {
    if (loops_were_cut(frame.counts.w)) raise_status(STATUS_LOOPS_CUT);
}

// The float32 weight along its path of a ray spawned with material weight w from a ray of
// path weight `path`, or 0 when the cutoff stops it (scene::traced_weight on the host).
float traced_weight(float path, real w) {
    float product = path * float(w);
    return product > 0.0 && product >= float(frame.cutoff.x) ? product : 0.0;
}

// Which step of the ray-tree walk a dispatch is: set by the host for each dispatch.
layout(push_constant) uniform Step {
    uint slot;         // hit-stack slot of the ray this step works on
    uint color_pos;    // colour-stack position this step reads or writes
    uint tile_start;   // first pixel of the tile, in row-major order
    uint tile_pixels;  // pixels in the tile: one invocation each
    uint level;        // tree level of the rays worked on (0 = primary), for the counters
    uint ray_kind;     // RAY_* of the node's ray, for the counters
    uint queue_capacity;   // wavefront: rays one ray queue holds
    uint shadow_capacity;  // wavefront: rays the shadow queue holds
    uint sample_index;     // which of the pixel's frame.counts.z samples is traced
    uint node;             // thesis: the node's place in the walk's preorder (0 = root)
    uint tree_depth;       // thesis: the depth of the walk's full tree
} step_params;

// Step's members, in its order.
struct StepValues {
    uint slot;
    uint color_pos;
    uint tile_start;
    uint tile_pixels;
    uint level;
    uint ray_kind;
    uint queue_capacity;
    uint shadow_capacity;
    uint sample_index;
    uint node;
    uint tree_depth;
};
StepValues step = StepValues(
    opaque_uniform(step_params.slot), opaque_uniform(step_params.color_pos),
    opaque_uniform(step_params.tile_start), opaque_uniform(step_params.tile_pixels),
    opaque_uniform(step_params.level), opaque_uniform(step_params.ray_kind),
    opaque_uniform(step_params.queue_capacity), opaque_uniform(step_params.shadow_capacity),
    opaque_uniform(step_params.sample_index), opaque_uniform(step_params.node),
    opaque_uniform(step_params.tree_depth));

const int NO_OBJECT = -1;
const real FAR = 3.402823e38;
// docs/shading.md's 1e-4s: the thesis's ray offset, and the robust shadow ray's relative
// shortfall (SHADOW_EPSILON on the host).
const real THESIS_OFFSET = real(1.0) / real(OFFSET_DIVISOR);
const real SHADOW_EPSILON = real(1.0) / real(OFFSET_DIVISOR);

// Stacks are stored slot-major, so neighbouring invocations touch neighbouring memory.
uint node_index(uint slot, uint i) { return slot * step.tile_pixels + i; }
uint color_index(uint pos, uint i) { return pos * step.tile_pixels + i; }

Node empty_node() {
    return Node(real4(0.0), real4(0.0), real3(0.0), NO_OBJECT);
}

// A ray that leaves the surface of `leaving` (NO_OBJECT for none): until
// find_intersection replaces it with the object hit, `object` names the object left, which
// the robust methods never find again where geometry says it cannot be.
Node ray_node(real3 origin, real3 direction, float weight, int leaving) {
    return Node(real4(origin, weight), real4(direction, 0.0), real3(0.0), leaving);
}

#endif
