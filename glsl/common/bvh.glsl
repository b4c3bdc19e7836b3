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

// What a ray tests of object o: a sphere's centre and radius, or a triangle's corners and
// plane, and its material's refracted weight (for shadow rays). Read from the scene's
// arrays (shape_of), or in the float32 walk from the tree's own entry for the object
// (entry_shape), which carries the same float32 values.
struct Shape {
    real4 sphere;
    Triangle triangle;
    real transmitted;
};

Shape shape_of(uint o) {
    Shape s;
    s.sphere = real4(0.0);
    s.triangle = Triangle(real4(0.0), real4(0.0), real4(0.0), real4(0.0), real3(0.0), 0u);
    if (o < frame.size.z) {
        s.sphere = spheres[o].center_radius;
        s.transmitted = materials[spheres[o].material].weights.z;
    } else {
        s.triangle = triangles[o - frame.size.z];
        s.transmitted = materials[s.triangle.material].weights.z;
    }
    return s;
}

// Where the ray first meets object o at t > 0, or -1. With the robust methods, the object
// the ray leaves only where geometry allows (a sphere left inwards at its far side; a
// triangle never).
// `shear` is shear_of(direction).
real object_t(real3 origin, real3 direction, Shear shear, uint o, Shape shape, int leaving) {
    if (o < frame.size.z) {
        real4 cr = shape.sphere;
        if (!INTERSECT_ROBUST) return sphere_nearest(origin, direction, cr);
        real near, far;
        bool meets = allowed_roots(origin, direction, cr, int(o) == leaving, near, far);
        return meets ? nearest_root(near, far) : -1.0;
    }
    // A ray never meets the plane it leaves again.
    if (INTERSECT_ROBUST && int(o) == leaving) return -1.0;
    return triangle_any(origin, direction, shear, shape.triangle);
}

// What crossing object o within `reach` leaves of a shadow ray's light: its material's
// refracted weight once per crossing, 1 when it is not crossed.
real crossing_factor(real3 origin, real3 direction, Shear shear, real reach, uint o,
                     Shape shape, int leaving) {
    if (o < frame.size.z) {
        real4 cr = shape.sphere;
        int crossings;
        if (!INTERSECT_ROBUST) {
            crossings = sphere_crossings(origin, direction, cr, reach);
        } else {
            real near, far;
            bool meets = allowed_roots(origin, direction, cr, int(o) == leaving, near, far);
            crossings = meets ? roots_within(near, far, reach) : 0;
        }
        if (crossings == 0) return 1.0;
        real wt = shape.transmitted;
        return crossings == 2 ? wt * wt : wt;
    }
    if (INTERSECT_ROBUST && int(o) == leaving) return 1.0;
    real t = triangle_any(origin, direction, shear, shape.triangle);
    return t > 0.0 && t < reach ? shape.transmitted : 1.0;
}

// A leaf's object as the walk reads it: the tree's entry for it (BvhNode, past the
// nodes), whose child_a is the object number. For the float32 kernels the entry also
// carries the object's shape, so that a turn of the walk reads one entry whether it opens
// a node or tests an object (llvmpipe reads every word lane by lane, and a turn that read
// the object list, then the object, then its material, read 41 words where it now reads
// 16). The host writes it (gpu::prepared, walk_entries):
//   lo_a  a triangle's a, or a sphere's centre    child_a  the object number
//   hi_a  b, or (radius, 0, 0)                    count_a  the bits of its refracted weight
//   lo_b  c                                       child_b  0
//   hi_b  the plane's unit normal                 count_b  the bits of the plane's d
// The float64 kernels read the shape from the scene's arrays.
Shape entry_shape(BvhNode e) {
#ifdef PRECISION_F64
    return shape_of(e.child_a);
#else
    Shape s;
    s.sphere = vec4(e.lo_a, e.hi_a.x);
    s.triangle = Triangle(vec4(e.lo_a, 0.0), vec4(e.hi_a, 0.0), vec4(e.lo_b, 0.0),
                          vec4(e.hi_b, uintBitsToFloat(e.count_b)), vec3(0.0), 0u);
    s.transmitted = uintBitsToFloat(e.count_a);
    return s;
#endif
}

// True when (t, o) is nearer than the best (t, object) so far: the least distance, and on
// equal distance the least object number.
bool nearer(real t, uint o, real best_t, int best_object) {
    return t > 0.0 && (t < best_t || (t == best_t && int(o) < best_object));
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
// be the same bits as brute force's, which multiplies them in object order, and the tree
// finds them in its own. The first walk (WALK_SHADOW) multiplies them as found while they
// come in object order, and gives up at the first that does not, or at more than
// MAX_SORTED_CROSSINGS: then a second walk (WALK_SHADOW_SORTED) keeps the first
// MAX_SORTED_CROSSINGS as found, sorts them into object order when it is done, and
// multiplies the rest as found. Most shadow rays cross at most one transparent object, and
// storing crossings costs every step of a walk on a driver that does not jump over
// branches (llvmpipe): 17% of a shadow ray for 8 of them. The arrays are indexed only by
// constants (every loop over them is unrolled), so that compilers keep them in registers:
// on llvmpipe an array indexed by a variable lives in memory.
struct Crossings {
    bool opaque;     // an opaque crossing: no light arrives
    uint count;
    // WALK_SHADOW
    real kept;       // the product so far
    uint last;       // the object last crossed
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
    c.last = 0u;
    c.unsorted = false;
    [[unroll]] for (uint k = 0u; k < MAX_SORTED_CROSSINGS; ++k) {
        c.object[k] = NO_CROSSING;
        c.factor[k] = 1.0;
    }
    c.later = 1.0;
    return c;
}

// Adds crossing (o, factor) to what `walk` keeps of them; false when the walk need go no
// further (WALK_SHADOW has found them out of order).
bool add_crossing(uint walk, inout Crossings c, uint o, real factor) {
    if (walk == WALK_SHADOW) {
        c.unsorted = (c.count > 0u && o < c.last) || c.count == MAX_SORTED_CROSSINGS;
        c.kept *= factor;
        c.last = o;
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

// A leaf's object (its entry), for the nearest hit (`walk` WALK_NEAREST: `limit`, `best_object`)
// or for a shadow ray (`c`); nothing once the shadow ray's answer is known, when `limit`
// becomes -1, which ends the walk.
void visit_object(uint walk, BvhNode entry, real3 origin, real3 direction, Shear shear,
                  int leaving, real reach, inout real limit, inout int best_object,
                  inout Crossings c) {
    uint o = entry.child_a;
    Shape shape = entry_shape(entry);
    if (walk == WALK_NEAREST) {
        real t = object_t(origin, direction, shear, o, shape, leaving);
        if (nearer(t, o, limit, best_object)) {
            limit = t;
            best_object = int(o);
        }
        return;
    }
    if (limit < 0.0) return;
    real factor = crossing_factor(origin, direction, shear, reach, o, shape, leaving);
    if (factor == 1.0) return;
    if (factor == 0.0) {
        c.opaque = true;
        limit = -1.0;
    } else if (!add_crossing(walk, c, o, factor)) {
        limit = -1.0;
    }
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

// Walks the tree, nearest child first, for the nearest hit or a shadow ray (see
// visit_object); `limit` starts as FAR (nearest) or the shadow ray's reach.
//
// One loop, each turn one step: the next object of the current leaf, or else the next
// node, which names up to two leaves to visit and the node after them. A driver that runs
// lanes in SIMD and does not jump over a branch no lane takes (llvmpipe) pays every turn
// for a node and an object either way; a loop per leaf cost it an object more per leaf
// and per node, for the turn that finds the leaf done (docs/BENCHMARKS.md, "One loop per
// walk"). The objects are met in the order of a walk that visits a node's leaves within
// its turn. Every variant walks so, the frugal ones too: a frugal walk (a turn per node,
// its leaves unrolled within it) took fewer turns but paid for eight object tests in each,
// and was 3.8x slower on a mesh of 10^6 triangles on lavapipe, while this walk renders
// even a fan of 10^5 slivers meeting at one point within llvmpipe's cap (docs/BENCHMARKS.md,
// "The frugal walk dropped"). A walk cut short is caught by the loop guard.
void walk_bvh(uint walk, real3 origin, real3 direction, int leaving, real reach,
              inout real limit, inout int best_object, inout Crossings c) {
    BoxRay r = box_ray(origin, direction);
    Shear shear = shear_of(direction);
    uint stack[BVH_STACK_SIZE];
    uint top = 0u;
    uint node = 0u;               // the next node to open; NO_NODE when none is left
    uvec2 leaf = uvec2(0u);       // the leaf's entries [x, y) still to visit
    uvec2 next_leaf = uvec2(0u);  // the second leaf of the node last opened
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
                next_leaf = uvec2(0u);
                leaf = uvec2(0u);
            } else if (leaf.x == leaf.y) {
                leaf = next_leaf;
                next_leaf = uvec2(0u);
            }
        } else {
            uvec3 first, second;
            node_children(r, entry, limit, first, second);
            node = NO_NODE;
            if (first.z != 0u) {
                if (first.y > 0u) {
                    leaf = uvec2(first.x, first.x + first.y);
                } else {
                    node = first.x;
                }
            }
            if (second.z != 0u) {
                if (second.y > 0u) {
                    uvec2 range = uvec2(second.x, second.x + second.y);
                    if (leaf.x < leaf.y) {
                        next_leaf = range;
                    } else {
                        leaf = range;
                    }
                } else if (node == NO_NODE) {
                    node = second.x;
                } else if (top < BVH_STACK_SIZE) {
                    stack[top++] = second.x;
                }
            }
            if (node == NO_NODE && top > 0u) node = stack[--top];
        }
    }
}

// Brute force's step: object o replaces the best (t, object) so far if it is nearer.
void nearer_object(real3 origin, real3 direction, Shear shear, uint o, int leaving,
                   inout real best_t, inout int best_object) {
    real t = object_t(origin, direction, shear, o, shape_of(o), leaving);
    if (nearer(t, o, best_t, best_object)) {
        best_t = t;
        best_object = int(o);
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
        // With FRUGAL_LOOPS, OBJECTS_PER_TURN objects a turn, then the rest one by one:
        // each turn counts against a driver's cap on loop turns (loop_guard.glsl).
        uint objects = frame.size.z + frame.size.w;
        Shear shear = shear_of(direction);
        uint o = 0u;
        if (FRUGAL_LOOPS) {
            for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
                [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                    nearer_object(origin, direction, shear, o + k, leaving, best_t,
                                  best_object);
                }
            }
        }
        for (; o < objects; ++o) {
            nearer_object(origin, direction, shear, o, leaving, best_t, best_object);
        }
    }
    t = best_t;
    return best_object;
}

// Share of light that travels `reach` along the ray: every surface crossed keeps its
// material's refracted weight. `leaving`: the object the shadow ray starts on.
real transmission(real3 origin, real3 direction, real reach, int leaving) {
    real kept = 1.0;
    if (!ACCEL_BVH) {
        // In batches, as nearest_object's brute force. Once `kept` is 0 it stays 0, so
        // looking only after each batch changes no bit of the answer.
        uint objects = frame.size.z + frame.size.w;
        Shear shear = shear_of(direction);
        uint o = 0u;
        if (FRUGAL_LOOPS) {
            for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
                [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                    kept *= crossing_factor(origin, direction, shear, reach, o + k,
                                            shape_of(o + k), leaving);
                }
                if (kept == 0.0) return 0.0;
            }
        }
        for (; o < objects; ++o) {
            kept *= crossing_factor(origin, direction, shear, reach, o, shape_of(o), leaving);
            if (kept == 0.0) return 0.0;
        }
        return kept;
    }
    Crossings c = no_crossings();
    real limit = reach;
    int unused = NO_OBJECT;
    walk_bvh(WALK_SHADOW, origin, direction, leaving, reach, limit, unused, c);
    if (c.opaque) return 0.0;
    // 1 * f1 * ... * fn in object order: the bits of the sorted product.
    if (!c.unsorted) return c.kept;
    c = no_crossings();
    limit = reach;
    walk_bvh(WALK_SHADOW_SORTED, origin, direction, leaving, reach, limit, unused, c);
    return c.opaque ? 0.0 : sorted_product(c);
}

#endif
