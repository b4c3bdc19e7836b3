// Finding what a ray meets: per object (the twins of Tracer::object_t and
// Tracer::crossing_factor in src/trace/mod.rs), by brute force or through the BVH (the twin
// of Bvh::traverse in src/bvh/mod.rs). Every schedule and precision calls these two:
// nearest_object and transmission.
//
// The picture never depends on the tree: the nearest hit is the least (t, object number),
// as brute force finds it; a box is skipped only when it lies wholly beyond the nearest
// hit so far, never at equal distance; a shadow ray's crossings are multiplied in object
// order (up to MAX_SORTED_CROSSINGS of them, docs/bvh.md).

#ifndef PAPRSEK_BVH_GLSL
#define PAPRSEK_BVH_GLSL

#include "intersect.glsl"

// A sphere as a search tests it: its object number, centre and radius, and its
// material's refracted weight (for shadow rays). Read from the scene's arrays
// (sphere_shape), or in the float32 walk from the tree's own entry for it (sphere_in),
// which carries the same float32 values.
struct SphereShape {
    uint object;
    real4 center_radius;
    real transmitted;
};

// A triangle as a search tests it (see SphereShape): its corners and plane.
struct TriangleShape {
    uint object;
    Triangle triangle;
    real transmitted;
};

// Sphere o of the scene's arrays (o < frame.size.z).
SphereShape sphere_shape(uint o) {
    Sphere s = sphere_at(o);
    return SphereShape(o, s.center_radius, materials[s.material].weights.z);
}

// Object o of the scene's arrays, a triangle (o >= frame.size.z).
TriangleShape triangle_shape(uint o) {
    Triangle t = triangle_at(o - frame.size.z);
    return TriangleShape(o, t, materials[t.material].weights.z);
}

// Where the ray first meets the sphere at t > 0, or -1. With the robust methods, the
// sphere it leaves (`leaves`) only where geometry allows: inwards, at its far side.
real sphere_t(real3 origin, real3 direction, SphereShape s, bool leaves) {
    if (!INTERSECT_ROBUST) return sphere_nearest(origin, direction, s.center_radius);
    real near, far;
    bool meets = allowed_roots(origin, direction, s.center_radius, leaves, near, far);
    return meets ? nearest_root(near, far) : -1.0;
}

// Where the ray meets the triangle at t > 0, or -1; with the robust methods never the
// triangle it leaves (it never meets that plane again). `shear` is shear_of(direction).
real triangle_t(real3 origin, real3 direction, Shear shear, TriangleShape s, bool leaves) {
    if (INTERSECT_ROBUST && leaves) return -1.0;
    return triangle_any(origin, direction, shear, s.triangle);
}

// What crossing the sphere within `reach` leaves of a shadow ray's light: its refracted
// weight once per crossing, 1 when it is not crossed.
real sphere_factor(real3 origin, real3 direction, real reach, SphereShape s, bool leaves) {
    int crossings;
    if (!INTERSECT_ROBUST) {
        crossings = sphere_crossings(origin, direction, s.center_radius, reach);
    } else {
        real near, far;
        bool meets = allowed_roots(origin, direction, s.center_radius, leaves, near, far);
        crossings = meets ? roots_within(near, far, reach) : 0;
    }
    if (crossings == 0) return 1.0;
    return crossings == 2 ? s.transmitted * s.transmitted : s.transmitted;
}

// The triangle's share of a shadow ray's light within `reach` (see sphere_factor).
real triangle_factor(real3 origin, real3 direction, Shear shear, real reach, TriangleShape s,
                     bool leaves) {
    real t = triangle_t(origin, direction, shear, s, leaves);
    return t > 0.0 && t < reach ? s.transmitted : 1.0;
}

// A leaf's object as the walk reads it: the tree's entry for it (past the nodes), whose
// child_a is the object number. For the float32 kernels the entry also carries the
// object's shape, so that the walk reads the tree alone (llvmpipe reads every word lane by
// lane, and a turn that read the object list, then the object, then its material, read 41
// words where a sphere now takes 8 and a triangle 16: the compiler drops the reads of the
// words a test does not use). The host writes it (gpu::prepared, walk_entries), in the
// node's layout:
//   lo_a  a triangle's a, or a sphere's centre    child_a  the object number
//   hi_a  b, or (radius, 0, 0)                    count_a  the bits of its refracted weight
//   lo_b  c                                       child_b  0
//   hi_b  the plane's unit normal                 count_b  the bits of the plane's d
// The float64 kernels read the shape from the scene's arrays.
SphereShape sphere_in(BvhNode e) {
#ifdef PRECISION_F64
    return sphere_shape(e.child_a);
#else
    return SphereShape(e.child_a, vec4(e.lo_a, e.hi_a.x), uintBitsToFloat(e.count_a));
#endif
}

TriangleShape triangle_in(BvhNode e) {
#ifdef PRECISION_F64
    return triangle_shape(e.child_a);
#else
    Triangle t = Triangle(vec4(e.lo_a, 0.0), vec4(e.hi_a, 0.0), vec4(e.lo_b, 0.0),
                          vec4(e.hi_b, uintBitsToFloat(e.count_b)), vec3(0.0), 0u);
    return TriangleShape(e.child_a, t, uintBitsToFloat(e.count_a));
#endif
}

// True when (t, o) is nearer than the best (t, object) so far: the least distance, and on
// equal distance the least object number.
bool nearer(real t, uint o, real best_t, int best_object) {
    return t > 0.0 && (t < best_t || (t == best_t && int(o) < best_object));
}

// (t, o) becomes the nearest hit so far (`limit`, `best_object`) if it is nearer.
void keep_nearer(real t, uint o, inout real limit, inout int best_object) {
    if (nearer(t, o, limit, best_object)) {
        limit = t;
        best_object = int(o);
    }
}

// The far distance of a box grown by 2 gamma(3), the bound of its three roundings (Ize,
// "Robust BVH Ray Traversal", 2013), so that no rounding loses a box the ray touches. The
// f64 constant is a double literal, not a widened float32.
#ifdef PRECISION_F64
const double FAR_SCALE = 1.000000000000001LF;
#else
const float FAR_SCALE = 1.0000005;
#endif

// A ray prepared for box tests. An axis it does not move along (a zero component, or one
// whose reciprocal overflows) is `still`: the slab test there would form 0 * inf.
struct BoxRay {
    real3 origin;
    real3 inverse;
    bvec3 still;
};

BoxRay box_ray(real3 origin, real3 direction) {
    real3 inverse = real3(1.0) / direction;
    bvec3 still = bvec3(uvec3(equal(direction, real3(0.0))) | uvec3(isinf(inverse)));
    return BoxRay(origin, mix(inverse, real3(1.0), still), still);
}

// Whether the segment t in (0, limit] may touch the box [lo, hi], and where it enters.
bool box_enter(BoxRay r, vec3 lo, vec3 hi, real limit, out real near) {
    real3 l = real3(lo);
    real3 h = real3(hi);
    bvec3 outside = bvec3(uvec3(lessThan(r.origin, l)) | uvec3(greaterThan(r.origin, h)));
    near = 0.0;
    if (any(bvec3(uvec3(r.still) & uvec3(outside)))) return false;
    real3 t0 = (l - r.origin) * r.inverse;
    real3 t1 = (h - r.origin) * r.inverse;
    real3 tn = mix(min(t0, t1), real3(-FAR), r.still);
    real3 tf = mix(max(t0, t1), real3(FAR), r.still);
    near = max(max(tn.x, tn.y), max(tn.z, 0.0));
    real far = min(min(tf.x, tf.y), tf.z);
    return near <= min(far, limit) * FAR_SCALE;
}

// What a walk looks for: the nearest hit, or a shadow ray's crossings (see Crossings).
const uint WALK_NEAREST = 0u;
const uint WALK_SHADOW = 1u;
const uint WALK_SHADOW_SORTED = 2u;

// A shadow ray's transparent crossings, and what it has found so far. Their product must
// be the same bits as brute force's, which multiplies them in object order (the spheres',
// then the triangles'), and the tree finds them in its own, spheres and triangles side by
// side. The first walk (WALK_SHADOW) multiplies the spheres' as found while they come in
// object order and keeps up to two triangles' aside, to multiply in their order after the
// spheres'; it gives up at a crossing that does not fit, or at MAX_SORTED_CROSSINGS of
// them: then a second walk (WALK_SHADOW_SORTED) keeps the first MAX_SORTED_CROSSINGS as
// found, sorts them into object order when it is done, and multiplies the rest as found.
// Most shadow rays cross at most one transparent object, and storing crossings costs every
// step of a walk on a driver that does not jump over branches (llvmpipe): 17% of a shadow
// ray for 8 of them. The arrays are indexed only by constants (every loop over them is
// unrolled), so that compilers keep them in registers: on llvmpipe an array indexed by a
// variable lives in memory.
struct Crossings {
    bool opaque;     // an opaque crossing: no light arrives
    uint count;
    // WALK_SHADOW
    real kept;       // the spheres' product so far
    uint last;       // the sphere last crossed
    uvec2 triangle;  // the triangles crossed (NO_CROSSING for none), in object order
    real2 triangle_factor;
    bool unsorted;   // a crossing out of object order, or too many: walk again, sorted
    // WALK_SHADOW_SORTED
    uint object[MAX_SORTED_CROSSINGS];  // NO_CROSSING past `count`
    real factor[MAX_SORTED_CROSSINGS];
    real later;      // crossings past MAX_SORTED_CROSSINGS, multiplied as found
};

// Above every object number, so that unused entries sort last.
const uint NO_CROSSING = 0xFFFFFFFFu;

Crossings no_crossings() {
    Crossings c;
    c.opaque = false;
    c.count = 0u;
    c.kept = 1.0;
    c.last = NO_CROSSING;
    c.triangle = uvec2(NO_CROSSING);
    c.triangle_factor = real2(1.0);
    c.unsorted = false;
    [[unroll]] for (uint k = 0u; k < MAX_SORTED_CROSSINGS; ++k) {
        c.object[k] = NO_CROSSING;
        c.factor[k] = 1.0;
    }
    c.later = 1.0;
    return c;
}

// Adds crossing (o, factor) of a sphere or a triangle to what `walk` keeps of them; false
// when the walk need go no further (WALK_SHADOW has found one it cannot keep).
bool add_crossing(uint walk, inout Crossings c, uint o, real factor, bool triangle) {
    if (walk == WALK_SHADOW) {
        bool full = c.count == MAX_SORTED_CROSSINGS;
        if (triangle) {
            // The second is put in order with the first; a third does not fit.
            bool second = c.triangle.x != NO_CROSSING;
            c.unsorted = full || c.triangle.y != NO_CROSSING;
            bool before = o < c.triangle.x;
            c.triangle.y = second ? (before ? c.triangle.x : o) : NO_CROSSING;
            c.triangle_factor.y = second ? (before ? c.triangle_factor.x : factor) : 1.0;
            c.triangle_factor.x = !second || before ? factor : c.triangle_factor.x;
            c.triangle.x = !second || before ? o : c.triangle.x;
        } else {
            c.unsorted = full || (c.last != NO_CROSSING && o < c.last);
            c.kept *= factor;
            c.last = o;
        }
        ++c.count;
        return !c.unsorted;
    }
    if (c.count == MAX_SORTED_CROSSINGS) {
        c.later *= factor;
        return true;
    }
    // The first free entry.
    [[unroll]] for (uint k = 0u; k < MAX_SORTED_CROSSINGS; ++k) {
        if (k == c.count) {
            c.object[k] = o;
            c.factor[k] = factor;
        }
    }
    ++c.count;
    return true;
}

// WALK_SHADOW's product: the spheres', then the triangles' in their order.
real kept_product(Crossings c) {
    return c.kept * c.triangle_factor.x * c.triangle_factor.y;
}

// Entries i and j of the crossings in object order.
void order_pair(inout Crossings c, uint i, uint j) {
    bool swap = c.object[j] < c.object[i];
    uint object_i = c.object[i];
    real factor_i = c.factor[i];
    c.object[i] = swap ? c.object[j] : object_i;
    c.factor[i] = swap ? c.factor[j] : factor_i;
    c.object[j] = swap ? object_i : c.object[j];
    c.factor[j] = swap ? factor_i : c.factor[j];
}

// The light WALK_SHADOW_SORTED's crossings leave: the kept ones multiplied in object
// order (Batcher's odd-even merge sort of 8 entries, 19 comparisons, puts them there;
// src/constants.rs holds MAX_SORTED_CROSSINGS to 8), then the later ones' product. Objects
// are distinct (a tree holds each object once), and unused entries sort last and multiply
// by 1.
real sorted_product(Crossings c) {
    if (c.count > 1u) {
        order_pair(c, 0u, 1u); order_pair(c, 2u, 3u); order_pair(c, 4u, 5u); order_pair(c, 6u, 7u);
        order_pair(c, 0u, 2u); order_pair(c, 1u, 3u); order_pair(c, 4u, 6u); order_pair(c, 5u, 7u);
        order_pair(c, 1u, 2u); order_pair(c, 5u, 6u);
        order_pair(c, 0u, 4u); order_pair(c, 1u, 5u); order_pair(c, 2u, 6u); order_pair(c, 3u, 7u);
        order_pair(c, 2u, 4u); order_pair(c, 3u, 5u);
        order_pair(c, 1u, 2u); order_pair(c, 3u, 4u); order_pair(c, 5u, 6u);
    }
    // Once the product is 0 it stays 0 (every factor is finite and positive), so
    // multiplying on gives the bits an early return would.
    real kept = 1.0;
    [[unroll]] for (uint k = 0u; k < MAX_SORTED_CROSSINGS; ++k) {
        if (k < c.count) kept *= c.factor[k];
    }
    return kept * c.later;
}

// A shadow ray's crossing of object o, with what it leaves of the light (`factor`, 1 when
// it does not cross); `limit` becomes -1 once the answer is known, which ends the walk.
void record_crossing(uint walk, inout Crossings c, uint o, real factor, bool triangle,
                     inout real limit) {
    if (factor == 1.0) return;
    if (factor == 0.0) {
        c.opaque = true;
        limit = -1.0;
    } else if (!add_crossing(walk, c, o, factor, triangle)) {
        limit = -1.0;
    }
}

// A sphere for the nearest hit (`walk` WALK_NEAREST: `limit`, `best_object`) or for a
// shadow ray (`c`); nothing once the shadow ray's answer is known (`limit` -1).
void visit_sphere(uint walk, SphereShape s, real3 origin, real3 direction, int leaving,
                  real reach, inout real limit, inout int best_object, inout Crossings c) {
    bool leaves = int(s.object) == leaving;
    if (walk == WALK_NEAREST) {
        keep_nearer(sphere_t(origin, direction, s, leaves), s.object, limit, best_object);
        return;
    }
    if (limit < 0.0) return;
    real factor = sphere_factor(origin, direction, reach, s, leaves);
    record_crossing(walk, c, s.object, factor, false, limit);
}

// A triangle, as visit_sphere a sphere.
void visit_triangle(uint walk, TriangleShape s, real3 origin, real3 direction, Shear shear,
                    int leaving, real reach, inout real limit, inout int best_object,
                    inout Crossings c) {
    bool leaves = int(s.object) == leaving;
    if (walk == WALK_NEAREST) {
        keep_nearer(triangle_t(origin, direction, shear, s, leaves), s.object, limit,
                    best_object);
        return;
    }
    if (limit < 0.0) return;
    real factor = triangle_factor(origin, direction, shear, reach, s, leaves);
    record_crossing(walk, c, s.object, factor, true, limit);
}

// The children of BVH node `n` that the segment t in (0, limit] may touch, the nearer
// first: x the child (a node, or a leaf's first entry), y its count (0 for a node), z 1
// when the segment may touch it.
void node_children(BoxRay r, BvhNode n, real limit, out uvec3 first, out uvec3 second) {
    real near_a, near_b;
    bool a = !(n.count_a == 0u && n.child_a == 0u)
          && box_enter(r, n.lo_a, n.hi_a, limit, near_a);
    bool b = !(n.count_b == 0u && n.child_b == 0u)
          && box_enter(r, n.lo_b, n.hi_b, limit, near_b);
    first = uvec3(n.child_a, n.count_a, uint(a));
    second = uvec3(n.child_b, n.count_b, uint(b));
    if (a && b && near_b < near_a) {
        first = uvec3(n.child_b, n.count_b, 1u);
        second = uvec3(n.child_a, n.count_a, 1u);
    } else if (!a) {
        first = second;
        second.z = 0u;
    }
}

const uint NO_NODE = 0xFFFFFFFFu;

// The entries [x, y) of leaf `child` (x the first entry, y its count with
// LEAF_OF_TRIANGLES, z 1 when the segment may touch it) if the segment may touch it and it
// holds triangles (`triangles`) or spheres; empty otherwise.
uvec2 leaf_range(uvec3 child, bool triangles) {
    bool kind = (child.y & LEAF_OF_TRIANGLES) != 0u;
    if (child.z == 0u || child.y == 0u || kind != triangles) return uvec2(0u);
    return uvec2(child.x, child.x + (child.y & ~LEAF_OF_TRIANGLES));
}

// Two ranges of entries side by side as one (a node's two leaves lie so).
uvec2 joined(uvec2 a, uvec2 b) {
    if (a.x == a.y) return b;
    if (b.x == b.y) return a;
    return uvec2(min(a.x, b.x), max(a.y, b.y));
}

// What opening a node gives a walk: the entries of its sphere leaves and of its triangle
// leaves that the segment may touch, the node child to open next (the nearer, NO_NODE for
// none), and the one that waits on the stack (NO_NODE for none).
struct Opened {
    uvec2 spheres;
    uvec2 triangles;
    uint next;
    uint later;
};

Opened open_node(BoxRay r, BvhNode n, real limit) {
    uvec3 first, second;
    node_children(r, n, limit, first, second);
    Opened o;
    o.spheres = joined(leaf_range(first, false), leaf_range(second, false));
    o.triangles = joined(leaf_range(first, true), leaf_range(second, true));
    bool first_node = first.z != 0u && first.y == 0u;
    bool second_node = second.z != 0u && second.y == 0u;
    o.next = first_node ? first.x : (second_node ? second.x : NO_NODE);
    o.later = first_node && second_node ? second.x : NO_NODE;
    return o;
}

// Walks the tree, nearest child first, for the nearest hit or a shadow ray (see
// visit_sphere); `limit` starts as FAR (nearest) or the shadow ray's reach.
//
// A driver that runs lanes in SIMD and does not jump over a branch no lane takes
// (llvmpipe) pays, every turn of a loop, for all of its body: so each kind of step has a
// loop of its own, whose body is that step alone. Each turn of the walk opens nodes until
// one names a leaf (a node opened after another in the same turn), then tests the spheres
// of its sphere leaves, then the triangles of its triangle leaves (no leaf holds both
// kinds, and a node's two leaves of one kind lie side by side). Every inner loop is a
// do-while, which takes the turns it counts and no turn more, and one turn when nothing is
// left to do (a vector runs it with every lane masked off). docs/BENCHMARKS.md, "A loop per
// step". The objects are met in the order of a walk that visits a node's leaves within
// its turn. A vector's lanes take each loop together, so the walk takes more turns than one
// whose lanes each take their own next step (walk_bvh_in_one_loop), which the frugal
// variants keep. A walk cut short is caught by the loop guard.
void walk_bvh_by_steps(uint walk, real3 origin, real3 direction, int leaving, real reach,
              inout real limit, inout int best_object, inout Crossings c) {
    BoxRay r = box_ray(origin, direction);
    Shear shear = shear_of(direction);
    uint stack[BVH_STACK_SIZE];
    uint top = 0u;
    uint node = 0u;  // the next node to open; NO_NODE when none is left
    do {
        uvec2 spheres = uvec2(0u);
        uvec2 triangles = uvec2(0u);
        do {
            Opened opened = open_node(r, bvh_entry(node), limit);
            spheres = opened.spheres;
            triangles = opened.triangles;
            node = opened.next;
            if (opened.later != NO_NODE && top < BVH_STACK_SIZE) stack[top++] = opened.later;
            if (node == NO_NODE && top > 0u) node = stack[--top];
        } while (node != NO_NODE && spheres.x == spheres.y && triangles.x == triangles.y);
        do {
            if (spheres.x < spheres.y) {
                visit_sphere(walk, sphere_in(bvh_entry(spheres.x)), origin, direction, leaving, reach,
                             limit, best_object, c);
                // Once a shadow ray's answer is known (limit -1), nothing is left to visit.
                spheres.x = limit < 0.0 ? spheres.y : spheres.x + 1u;
            }
        } while (spheres.x < spheres.y);
        do {
            if (triangles.x < triangles.y) {
                visit_triangle(walk, triangle_in(bvh_entry(triangles.x)), origin, direction, shear,
                               leaving, reach, limit, best_object, c);
                triangles.x = limit < 0.0 ? triangles.y : triangles.x + 1u;
            }
        } while (triangles.x < triangles.y);
        if (limit < 0.0) node = NO_NODE;
    } while (node != NO_NODE);
}

// A leaf's entry, a sphere or a triangle, as visit_sphere or visit_triangle would visit it,
// for a walk that meets both kinds in one loop: one update of what the walk keeps, after
// both tests (a driver that takes both sides of a branch runs both tests either way).
void visit_object(uint walk, BvhNode entry, real3 origin, real3 direction, Shear shear,
                  int leaving, real reach, inout real limit, inout int best_object,
                  inout Crossings c) {
    uint o = entry.child_a;
    bool sphere = o < frame.size.z;
    bool leaves = int(o) == leaving;
    if (walk == WALK_NEAREST) {
        real t = sphere ? sphere_t(origin, direction, sphere_in(entry), leaves)
                        : triangle_t(origin, direction, shear, triangle_in(entry), leaves);
        keep_nearer(t, o, limit, best_object);
        return;
    }
    if (limit < 0.0) return;
    real factor = sphere
        ? sphere_factor(origin, direction, reach, sphere_in(entry), leaves)
        : triangle_factor(origin, direction, shear, reach, triangle_in(entry), leaves);
    record_crossing(walk, c, o, factor, !sphere, limit);
}

// walk_bvh_by_steps's walk in one loop, each turn one step, which takes as few turns as a
// walk can: the next object of the current leaves, or else the next node, which names up
// to two leaves (side by side among the entries) and the node after them. Each lane takes
// its own step, so every turn pays for a node, a sphere and a triangle test on llvmpipe;
// the frugal variants (large scenes on a driver that caps loop turns) walk so, and render
// even a fan of 10^5 slivers meeting at one point within llvmpipe's cap (tests/loop_cap.rs,
// docs/BENCHMARKS.md "The frugal walk dropped").
void walk_bvh_in_one_loop(uint walk, real3 origin, real3 direction, int leaving, real reach,
                          inout real limit, inout int best_object, inout Crossings c) {
    BoxRay r = box_ray(origin, direction);
    Shear shear = shear_of(direction);
    uint stack[BVH_STACK_SIZE];
    uint top = 0u;
    uint node = 0u;          // the next node to open; NO_NODE when none is left
    uvec2 leaf = uvec2(0u);  // the leaves' entries [x, y) still to visit
    while (leaf.x < leaf.y || node != NO_NODE) {
        // One entry a turn, read before the branch: a driver that takes both sides
        // (llvmpipe) would otherwise read a node's and an object's.
        BvhNode entry = bvh_entry(leaf.x < leaf.y ? leaf.x : node);
        if (leaf.x < leaf.y) {
            visit_object(walk, entry, origin, direction, shear, leaving, reach, limit,
                         best_object, c);
            ++leaf.x;
            if (limit < 0.0) {
                // The answer is known: nothing is left to visit.
                node = NO_NODE;
                leaf = uvec2(0u);
            }
        } else {
            Opened opened = open_node(r, entry, limit);
            leaf = joined(opened.spheres, opened.triangles);
            node = opened.next;
            if (opened.later != NO_NODE && top < BVH_STACK_SIZE) stack[top++] = opened.later;
            if (node == NO_NODE && top > 0u) node = stack[--top];
        }
    }
}

// Walks the tree, nearest child first, for the nearest hit or a shadow ray: a loop per step
// on a CPU driver where turns are plenty (WALK_BY_STEPS), in one loop on a GPU and where
// turns are few (FRUGAL_LOOPS).
void walk_bvh(uint walk, real3 origin, real3 direction, int leaving, real reach,
              inout real limit, inout int best_object, inout Crossings c) {
    if (FRUGAL_LOOPS || !WALK_BY_STEPS) {
        walk_bvh_in_one_loop(walk, origin, direction, leaving, reach, limit, best_object, c);
    } else {
        walk_bvh_by_steps(walk, origin, direction, leaving, reach, limit, best_object, c);
    }
}

// Brute force: the spheres, then the triangles, each kind in a loop of its own (a loop
// that tested either would pay for both a turn on llvmpipe). With FRUGAL_LOOPS,
// OBJECTS_PER_TURN objects a turn, then the rest one by one: each turn counts against a
// driver's cap on loop turns (loop_guard.glsl).
void nearest_by_brute_force(real3 origin, real3 direction, int leaving, inout real best_t,
                            inout int best_object) {
    Crossings unused = no_crossings();
    uint o = 0u;
    if (FRUGAL_LOOPS) {
        for (; o + OBJECTS_PER_TURN <= frame.size.z; o += OBJECTS_PER_TURN) {
            [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                visit_sphere(WALK_NEAREST, sphere_shape(o + k), origin, direction, leaving,
                             FAR, best_t, best_object, unused);
            }
        }
    }
    for (; o < frame.size.z; ++o) {
        visit_sphere(WALK_NEAREST, sphere_shape(o), origin, direction, leaving, FAR, best_t,
                     best_object, unused);
    }
    Shear shear = shear_of(direction);
    uint objects = frame.size.z + frame.size.w;
    if (FRUGAL_LOOPS) {
        for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
            [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                visit_triangle(WALK_NEAREST, triangle_shape(o + k), origin, direction, shear,
                               leaving, FAR, best_t, best_object, unused);
            }
        }
    }
    for (; o < objects; ++o) {
        visit_triangle(WALK_NEAREST, triangle_shape(o), origin, direction, shear, leaving,
                       FAR, best_t, best_object, unused);
    }
}

// The nearest object along the ray at t > 0 and its distance (NO_OBJECT and FAR for none).
int nearest_object(real3 origin, real3 direction, int leaving, out real t) {
    real best_t = FAR;
    int best_object = NO_OBJECT;
    if (ACCEL_BVH) {
        Crossings unused = no_crossings();
        walk_bvh(WALK_NEAREST, origin, direction, leaving, FAR, best_t, best_object, unused);
    } else {
        nearest_by_brute_force(origin, direction, leaving, best_t, best_object);
    }
    t = best_t;
    return best_object;
}

// A shadow ray by brute force: every object's factor, in object order, in batches as
// nearest_by_brute_force's. Once `kept` is 0 it stays 0, so looking only after each batch
// changes no bit of the answer.
real transmission_by_brute_force(real3 origin, real3 direction, real reach, int leaving) {
    real kept = 1.0;
    uint o = 0u;
    if (FRUGAL_LOOPS) {
        for (; o + OBJECTS_PER_TURN <= frame.size.z; o += OBJECTS_PER_TURN) {
            [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                kept *= sphere_factor(origin, direction, reach, sphere_shape(o + k),
                                      int(o + k) == leaving);
            }
            if (kept == 0.0) return 0.0;
        }
    }
    for (; o < frame.size.z; ++o) {
        kept *= sphere_factor(origin, direction, reach, sphere_shape(o), int(o) == leaving);
        if (kept == 0.0) return 0.0;
    }
    Shear shear = shear_of(direction);
    uint objects = frame.size.z + frame.size.w;
    if (FRUGAL_LOOPS) {
        for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
            [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                kept *= triangle_factor(origin, direction, shear, reach, triangle_shape(o + k),
                                        int(o + k) == leaving);
            }
            if (kept == 0.0) return 0.0;
        }
    }
    for (; o < objects; ++o) {
        kept *= triangle_factor(origin, direction, shear, reach, triangle_shape(o),
                                int(o) == leaving);
        if (kept == 0.0) return 0.0;
    }
    return kept;
}

// The first walk of a shadow ray (WALK_SHADOW): true with the share of light that travels
// `reach` along the ray (`kept`) when its crossings came in an order it can multiply in,
// false when they must be walked again and sorted (transmission_sorted). `leaving`: the
// object the shadow ray starts on.
bool transmission_in_order(real3 origin, real3 direction, real reach, int leaving,
                           out real kept) {
    if (!ACCEL_BVH) {
        kept = transmission_by_brute_force(origin, direction, reach, leaving);
        return true;
    }
    Crossings c = no_crossings();
    real limit = reach;
    int unused = NO_OBJECT;
    walk_bvh(WALK_SHADOW, origin, direction, leaving, reach, limit, unused, c);
    // 1 * f1 * ... * fn in object order: the bits of the sorted product.
    kept = c.opaque ? 0.0 : kept_product(c);
    return c.opaque || !c.unsorted;
}

// The second walk (WALK_SHADOW_SORTED), for a shadow ray whose first walk gave up. It walks
// in one loop wherever the first took a loop per step: in a vector of rays of which only some
// need it, one turn of one loop costs a third of one turn of three.
real transmission_sorted(real3 origin, real3 direction, real reach, int leaving) {
    Crossings c = no_crossings();
    real limit = reach;
    int unused = NO_OBJECT;
    walk_bvh_in_one_loop(WALK_SHADOW_SORTED, origin, direction, leaving, reach, limit, unused,
                         c);
    return c.opaque ? 0.0 : sorted_product(c);
}

// Share of light that travels `reach` along the ray: every surface crossed keeps its
// material's refracted weight. `leaving`: the object the shadow ray starts on. Both walks
// in one invocation; the wavefront on a CPU driver runs the second in a kernel of its own
// (SHADOWS_SORTED_APART, wavefront/shadow_sorted.comp), so that the rays that need no
// second walk do not pay a turn of its loop with their lanes masked off (`shadow` 0.85x;
// docs/BENCHMARKS.md, "Shadow rays sorted apart").
real transmission(real3 origin, real3 direction, real reach, int leaving) {
    real kept;
    if (transmission_in_order(origin, direction, reach, leaving, kept)) return kept;
    return transmission_sorted(origin, direction, reach, leaving);
}

#endif
