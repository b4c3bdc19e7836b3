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

// Where the ray first meets object o at t > 0, or -1. With the robust methods, the object
// the ray leaves only where geometry allows (a sphere left inwards at its far side; a
// triangle never).
real object_t(real3 origin, real3 direction, uint o, int leaving) {
    if (o < frame.size.z) {
        real4 cr = spheres[o].center_radius;
        return INTERSECT_ROBUST && int(o) == leaving ? sphere_left_again(origin, direction, cr)
                                                     : sphere_nearest_any(origin, direction, cr);
    }
    // A ray never meets the plane it leaves again.
    if (INTERSECT_ROBUST && int(o) == leaving) return -1.0;
    return triangle_any(origin, direction, triangles[o - frame.size.z]);
}

// What crossing object o within `reach` leaves of a shadow ray's light: its material's
// refracted weight once per crossing, 1 when it is not crossed.
real crossing_factor(real3 origin, real3 direction, real reach, uint o, int leaving) {
    if (o < frame.size.z) {
        real4 cr = spheres[o].center_radius;
        int crossings;
        if (INTERSECT_ROBUST && int(o) == leaving) {
            real t = sphere_left_again(origin, direction, cr);
            crossings = int(t > 0.0 && t < reach);
        } else {
            crossings = sphere_crossings_any(origin, direction, cr, reach);
        }
        if (crossings == 0) return 1.0;
        real wt = materials[spheres[o].material].weights.z;
        return crossings == 2 ? wt * wt : wt;
    }
    if (INTERSECT_ROBUST && int(o) == leaving) return 1.0;
    Triangle tri = triangles[o - frame.size.z];
    real t = triangle_any(origin, direction, tri);
    return t > 0.0 && t < reach ? materials[tri.material].weights.z : 1.0;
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

// A shadow ray's transparent crossings in object order, and what it has found so far.
struct Crossings {
    uint count;
    uint object[MAX_SORTED_CROSSINGS];
    real factor[MAX_SORTED_CROSSINGS];
    real unsorted;   // crossings past MAX_SORTED_CROSSINGS, multiplied as found
    bool opaque;     // an opaque crossing: no light arrives
};

// Object o of a leaf, for the nearest hit (`shadow` false: `limit`, `best_object`) or for
// a shadow ray (`shadow` true: `c`); nothing once the shadow ray is known to be opaque.
void visit_object(bool shadow, uint o, real3 origin, real3 direction, int leaving, real reach,
                  inout real limit, inout int best_object, inout Crossings c) {
    if (!shadow) {
        real t = object_t(origin, direction, o, leaving);
        if (nearer(t, o, limit, best_object)) {
            limit = t;
            best_object = int(o);
        }
        return;
    }
    if (c.opaque) return;
    real factor = crossing_factor(origin, direction, reach, o, leaving);
    if (factor == 1.0) return;
    if (factor == 0.0) {
        c.opaque = true;
        limit = -1.0;  // nothing later can change the answer
        return;
    }
    if (c.count == MAX_SORTED_CROSSINGS) {
        c.unsorted *= factor;
        return;
    }
    // Insertion in object order.
    uint at = c.count;
    while (at > 0u && c.object[at - 1u] > o) {
        c.object[at] = c.object[at - 1u];
        c.factor[at] = c.factor[at - 1u];
        --at;
    }
    c.object[at] = o;
    c.factor[at] = factor;
    ++c.count;
}

// Visits the objects of the leaf [first, first + count) (see visit_object); `limit` is
// what later boxes are tested against. With FRUGAL_LOOPS the first OBJECTS_PER_TURN
// objects take no loop turn (an unrolled loop): a leaf holds that many, but for a few of
// identical objects.
void visit_leaf(bool shadow, uint first, uint count, real3 origin, real3 direction, int leaving,
                real reach, inout real limit, inout int best_object, inout Crossings c) {
    if (FRUGAL_LOOPS) {
        [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
            if (k < count) {
                visit_object(shadow, bvh_objects[first + k], origin, direction, leaving,
                             reach, limit, best_object, c);
            }
        }
        for (uint k = first + OBJECTS_PER_TURN; k < first + count; ++k) {
            visit_object(shadow, bvh_objects[k], origin, direction, leaving, reach, limit,
                         best_object, c);
        }
        return;
    }
    // visit_object's steps written out: on llvmpipe this form (a `continue` per object, a
    // `return` that ends the leaf at an opaque crossing) is 6% of a thesis frame faster
    // than a call of visit_object per object (docs/BENCHMARKS.md, "Loop guards").
    for (uint k = first; k < first + count; ++k) {
        uint o = bvh_objects[k];
        if (!shadow) {
            real t = object_t(origin, direction, o, leaving);
            if (nearer(t, o, limit, best_object)) {
                limit = t;
                best_object = int(o);
            }
            continue;
        }
        real factor = crossing_factor(origin, direction, reach, o, leaving);
        if (factor == 1.0) continue;
        if (factor == 0.0) {
            c.opaque = true;
            limit = -1.0;  // nothing later can change the answer
            return;
        }
        if (c.count == MAX_SORTED_CROSSINGS) {
            c.unsorted *= factor;
            continue;
        }
        // Insertion in object order.
        uint at = c.count;
        while (at > 0u && c.object[at - 1u] > o) {
            c.object[at] = c.object[at - 1u];
            c.factor[at] = c.factor[at - 1u];
            --at;
        }
        c.object[at] = o;
        c.factor[at] = factor;
        ++c.count;
    }
}

// Walks the tree, nearest child first, for the nearest hit or a shadow ray (see
// visit_leaf); `limit` starts as FAR (nearest) or the shadow ray's reach.
void walk_bvh(bool shadow, real3 origin, real3 direction, int leaving, real reach,
              inout real limit, inout int best_object, inout Crossings c) {
    BoxRay r = box_ray(origin, direction);
    uint stack[BVH_STACK_SIZE];
    uint top = 0u;
    uint node = 0u;
    while (true) {
        BvhNode n = bvh_nodes[node];
        real near_a, near_b;
        bool a = !(n.count_a == 0u && n.child_a == 0u)
              && box_enter(r, n.lo_a, n.hi_a, limit, near_a);
        bool b = !(n.count_b == 0u && n.child_b == 0u)
              && box_enter(r, n.lo_b, n.hi_b, limit, near_b);
        // The nearer child first; the farther one waits on the stack.
        uvec2 first = uvec2(n.child_a, n.count_a);
        uvec2 second = uvec2(n.child_b, n.count_b);
        if (a && b && near_b < near_a) {
            first = uvec2(n.child_b, n.count_b);
            second = uvec2(n.child_a, n.count_a);
        } else if (!a) {
            first = second;
            a = b;
            b = false;
        }
        uint next = 0u;
        if (a) {
            if (first.y > 0u) {
                visit_leaf(shadow, first.x, first.y, origin, direction, leaving, reach, limit,
                           best_object, c);
            } else {
                next = first.x;
            }
        }
        if (b) {
            if (second.y > 0u) {
                visit_leaf(shadow, second.x, second.y, origin, direction, leaving, reach, limit,
                           best_object, c);
            } else if (next == 0u) {
                next = second.x;
            } else if (top < BVH_STACK_SIZE) {
                stack[top++] = second.x;
            }
        }
        if (next != 0u) {
            node = next;
        } else if (top == 0u) {
            break;
        } else {
            node = stack[--top];
        }
    }
}

// Brute force's step: object o replaces the best (t, object) so far if it is nearer.
void nearer_object(real3 origin, real3 direction, uint o, int leaving, inout real best_t,
                   inout int best_object) {
    real t = object_t(origin, direction, o, leaving);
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
        Crossings unused;
        unused.count = 0u;
        walk_bvh(false, origin, direction, leaving, FAR, best_t, best_object, unused);
    } else {
        // With FRUGAL_LOOPS, OBJECTS_PER_TURN objects a turn, then the rest one by one:
        // each turn counts against a driver's cap on loop turns (loop_guard.glsl).
        uint objects = frame.size.z + frame.size.w;
        uint o = 0u;
        if (FRUGAL_LOOPS) {
            for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
                [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                    nearer_object(origin, direction, o + k, leaving, best_t, best_object);
                }
            }
        }
        for (; o < objects; ++o) {
            nearer_object(origin, direction, o, leaving, best_t, best_object);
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
        uint o = 0u;
        if (FRUGAL_LOOPS) {
            for (; o + OBJECTS_PER_TURN <= objects; o += OBJECTS_PER_TURN) {
                [[unroll]] for (uint k = 0u; k < OBJECTS_PER_TURN; ++k) {
                    kept *= crossing_factor(origin, direction, reach, o + k, leaving);
                }
                if (kept == 0.0) return 0.0;
            }
        }
        for (; o < objects; ++o) {
            kept *= crossing_factor(origin, direction, reach, o, leaving);
            if (kept == 0.0) return 0.0;
        }
        return kept;
    }
    Crossings c;
    c.count = 0u;
    c.unsorted = 1.0;
    c.opaque = false;
    real limit = reach;
    int unused = NO_OBJECT;
    walk_bvh(true, origin, direction, leaving, reach, limit, unused, c);
    if (c.opaque) return 0.0;
    for (uint k = 0u; k < c.count; ++k) {
        kept *= c.factor[k];
        if (kept == 0.0) return 0.0;
    }
    return kept * c.unsorted;
}

#endif
