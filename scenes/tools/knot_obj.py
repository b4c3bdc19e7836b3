#!/usr/bin/env python3
"""Writes scenes/meshes/knot.obj: a (3, 2) torus knot tube (group `knot`) standing on a
rounded plinth (group `plinth`), both closed, faces wound outwards. Made for paprsek's
tests and examples; CC0 (scenes/meshes/LICENSE).

    python3 scenes/tools/knot_obj.py > scenes/meshes/knot.obj
"""
import math

P, Q = 3, 2          # the knot winds P times around its axis and Q times through the hole
SEGMENTS, SIDES = 180, 12
TUBE = 0.16

def knot(t):
    r = 2.0 + math.cos(Q * t)
    return (r * math.cos(P * t) * 0.45, math.sin(Q * t) * 0.45 + 1.35, r * math.sin(P * t) * 0.45)

def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def add(a, b): return tuple(x + y for x, y in zip(a, b))
def mul(a, s): return tuple(x * s for x in a)
def cross(a, b): return (a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0])
def norm(a):
    l = math.sqrt(sum(x * x for x in a))
    return mul(a, 1.0 / l)

vertices, faces = [], []
print("# paprsek knot: a (3, 2) torus knot on a plinth; CC0, scenes/tools/knot_obj.py")
print("o knot")
for i in range(SEGMENTS):
    t = 2 * math.pi * i / SEGMENTS
    c = knot(t)
    tangent = norm(sub(knot(t + 1e-4), knot(t - 1e-4)))
    normal = norm(cross(tangent, (0.0, 1.0, 0.0)))
    binormal = cross(normal, tangent)
    for j in range(SIDES):
        a = 2 * math.pi * j / SIDES
        offset = add(mul(normal, math.cos(a) * TUBE), mul(binormal, math.sin(a) * TUBE))
        vertices.append(add(c, offset))
for v in vertices:
    print("v %.6f %.6f %.6f" % v)
def at(i, j): return (i % SEGMENTS) * SIDES + (j % SIDES) + 1
for i in range(SEGMENTS):
    for j in range(SIDES):
        print("f %d %d %d" % (at(i, j), at(i + 1, j), at(i + 1, j + 1)))
        print("f %d %d %d" % (at(i, j), at(i + 1, j + 1), at(i, j + 1)))

# The plinth: an octagonal prism, top at y = 0.3.
print("o plinth")
base = len(vertices) + 1
ring = 8
for y in (0.0, 0.3):
    for k in range(ring):
        a = 2 * math.pi * (k + 0.5) / ring
        print("v %.6f %.6f %.6f" % (1.6 * math.cos(a), y, 1.6 * math.sin(a)))
print("v 0 0 0")
print("v 0 0.3 0")
low, high, bottom, top = base, base + ring, base + 2 * ring, base + 2 * ring + 1
for k in range(ring):
    n = (k + 1) % ring
    print("f %d %d %d %d" % (low + k, high + k, high + n, low + n))   # side, a quad
    print("f %d %d %d" % (top, high + n, high + k))                  # top
    print("f %d %d %d" % (bottom, low + k, low + n))                 # bottom
