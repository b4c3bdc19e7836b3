#!/usr/bin/env python3
"""Writes the recreated appendix-A scenes of the thesis into scenes/thesis/.

The thesis gives, for each of its sample renders, the resolution, depth, object and light
counts (SPEC section 4); the scene files themselves were never published. These are our
recreations with exactly those numbers. Run from the repository root:

    python3 scenes/tools/thesis_scenes.py

The output is deterministic; `cargo test` checks that every file parses, has the thesis's
counts, and renders without NaN.
"""

import math
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "thesis"


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(a):
    return scale(a, 1.0 / math.sqrt(dot(a, a)))


def num(x):
    x = round(x, 6)
    if x == int(x):
        return str(int(x))
    return repr(x)


def vec(v):
    return ", ".join(num(c) for c in v)


class Scene:
    def __init__(self, title, width, height, depth):
        self.title = title
        self.screen = (width, height, depth)
        self.camera = None
        self.materials = []
        self.lights = []
        self.spheres = []
        self.triangles = []

    def material(self, shininess, specular, reflection, refraction, transparency):
        self.materials.append((shininess, specular, reflection, refraction, transparency))
        return len(self.materials)  # numbered from 1

    def light(self, position, color):
        self.lights.append((position, color))

    def sphere(self, center, radius, color, material):
        self.spheres.append((center, radius, color, material))

    def triangle(self, a, b, c, color, material):
        self.triangles.append(((a, b, c), color, material))

    def quad(self, a, b, c, d, color, material):
        """Corners in order around the edge; normal by the winding a -> b -> c."""
        self.triangle(a, b, c, color, material)
        self.triangle(a, c, d, color, material)

    def look(self, position, target, half_width):
        """A camera at `position` looking at `target`, framing `half_width` units either
        side of it horizontally."""
        direction = unit(sub(target, position))
        up = unit(sub((0, 1, 0), scale(direction, direction[1])))
        right = cross(direction, up)
        distance = math.sqrt(dot(sub(target, position), sub(target, position)))
        zoom = self.screen[0] / 2 * distance / half_width
        self.camera = (position, direction, up, right, zoom)

    def text(self):
        out = [
            "scene file version 1.0",
            f"Number of lights: {len(self.lights)}",
            f"Number of objects: {len(self.spheres) + len(self.triangles)}",
            f"Number of materials: {len(self.materials)}",
            "",
        ]
        out += [f"# {line}" for line in self.title.strip().splitlines()]
        out += ["# Written by scenes/tools/thesis_scenes.py.", ""]
        p, d, u, r, z = self.camera
        out += ["<Camera>", f"  position: {vec(p)}", f"  direction: {vec(d)}",
                f"  up direction: {vec(u)}", f"  right direction: {vec(r)}", f"  zoom: {num(z)}",
                "<end>", ""]
        w, h, depth = self.screen
        out += ["<Screen>", f"  width: {w}", f"  height: {h}", f"  depth: {depth}", "<end>", ""]

        def block(name, items, body):
            if not items:
                return
            out.append(f"<{name}>")
            for i, item in enumerate(items):
                if i:
                    out.append("<next>")
                out.extend("  " + line for line in body(item))
            out.extend(["<end>", ""])

        block("Material", self.materials, lambda m: [
            f"shininess: {m[0]}", f"specular: {m[1]}", f"reflection: {num(m[2])}",
            f"refraction: {num(m[3])}", f"transparency: {num(m[4])}"])
        block("Light", self.lights, lambda l: [f"position: {vec(l[0])}", f"color: {vec(l[1])}"])
        block("Sphere", self.spheres, lambda s: [
            f"position: {vec(s[0])}", f"radius: {num(s[1])}", f"color: {vec(s[2])}",
            f"material: {s[3]}"])
        block("Triangle", self.triangles, lambda t: [
            "vertices: " + "; ".join(vec(v) for v in t[0]), f"color: {vec(t[1])}",
            f"material: {t[2]}"])
        return "\n".join(out)

    def write(self, name, objects, lights):
        count = len(self.spheres) + len(self.triangles)
        assert count == objects, f"{name}: {count} objects, the thesis has {objects}"
        assert len(self.lights) == lights, f"{name}: {len(self.lights)} lights, want {lights}"
        (OUT / name).write_text(self.text())


def hsv(h, s, v):
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]


# ---------------------------------------------------------------------------------------
# sceneTime: 111 objects, 5 lights, 700x700, depth 4

def time_scene():
    s = Scene("""Recreation of the thesis's sceneTime.txt (appendix A): 111 objects, 5 lights,
700x700, depth 4. A chequered, slightly glossy floor of 72 triangles, a mirror wall,
a glass sphere ringed by coloured and mirror spheres.""", 700, 700, 4)
    tile_light = s.material(20, 15, 0.25, 1.0, 0.0)
    tile_dark = tile_light
    mirror = s.material(200, 80, 0.9, 1.0, 0.0)
    glass = s.material(150, 90, 0.1, 1.5, 0.88)
    shiny = s.material(60, 60, 0.15, 1.0, 0.0)
    chrome = s.material(120, 90, 0.7, 1.0, 0.0)

    n, size = 6, 2.0
    for i in range(n):
        for j in range(n):
            x0, z0 = -6 + i * size, -6 + j * size
            color = (0.9, 0.88, 0.82) if (i + j) % 2 == 0 else (0.16, 0.18, 0.24)
            s.quad((x0, 0, z0), (x0, 0, z0 + size), (x0 + size, 0, z0 + size),
                   (x0 + size, 0, z0), color, tile_light if (i + j) % 2 == 0 else tile_dark)
    # The mirror wall behind, facing the camera.
    s.quad((-6, 0, -6.2), (6, 0, -6.2), (6, 5.5, -6.2), (-6, 5.5, -6.2), (0.1, 0.1, 0.12), mirror)

    s.sphere((0, 1.6, 0), 1.6, (0.95, 0.97, 1.0), glass)
    for k in range(12):
        a = 2 * math.pi * k / 12
        s.sphere((3.4 * math.cos(a), 0.6, 3.4 * math.sin(a)), 0.6, hsv(k / 12, 0.75, 0.95),
                 chrome if k % 3 == 0 else shiny)
    for k in range(20):
        a = 2 * math.pi * (k + 0.5) / 20
        s.sphere((5.0 * math.cos(a), 0.3, 5.0 * math.sin(a)), 0.3, hsv(k / 20 + 0.5, 0.5, 0.9), shiny)
    for k in range(4):
        a = 2 * math.pi * (k + 0.5) / 4
        s.sphere((2.3 * math.cos(a), 3.4, 2.3 * math.sin(a)), 0.45, (0.85, 0.85, 0.85), chrome)

    s.light((6, 10, 9), (0.75, 0.72, 0.68))
    s.light((-7, 6, 6), (0.22, 0.25, 0.35))
    s.light((0, 4, 0), (0.2, 0.2, 0.2))
    s.light((5, 3, -4), (0.25, 0.12, 0.08))
    s.light((-4, 8, -3), (0.12, 0.18, 0.25))
    s.look((0, 6.0, 13.5), (0, 1.0, 0), 7.0)
    s.write("time.txt", 111, 5)


# ---------------------------------------------------------------------------------------
# sceneTest: 50 spheres, 4 lights, 800x700, depth 6

def test_scene():
    s = Scene("""Recreation of the thesis's sceneTest.txt (appendix A): 50 spheres, 4 lights,
800x700, depth 6. Spheres only, as the thesis's CPU comparison needs: a 7x7 grid of
glass, mirror and coloured spheres on a huge reflective ground sphere.""", 800, 700, 6)
    ground = s.material(30, 20, 0.35, 1.0, 0.0)
    mirror = s.material(250, 90, 0.85, 1.0, 0.0)
    glass = s.material(150, 90, 0.08, 1.5, 0.9)
    shiny = s.material(50, 50, 0.1, 1.0, 0.0)
    s.sphere((0, -1000, 0), 1000, (0.55, 0.6, 0.65), ground)
    for i in range(7):
        for j in range(7):
            x, z = (i - 3) * 1.25, (j - 3) * 1.25
            r = 0.5
            if i == j or i + j == 6:
                material, color = mirror, (0.9, 0.9, 0.92)
            elif i == 3 or j == 3:
                material, color = glass, (0.95, 0.98, 1.0)
            else:
                material, color = shiny, hsv((i * 7 + j) / 49, 0.7, 0.95)
            s.sphere((x, r, z), r, color, material)
    s.light((8, 12, 10), (0.7, 0.7, 0.65))
    s.light((-10, 8, 6), (0.3, 0.3, 0.4))
    s.light((0, 6, -10), (0.25, 0.22, 0.2))
    s.light((3, 2.5, 6), (0.15, 0.15, 0.15))
    s.look((0, 5.5, 10.5), (0, 0.2, 0), 5.2)
    s.write("test.txt", 50, 4)


# ---------------------------------------------------------------------------------------
# sceneHouse0..3: 96 objects, 4 lights, 800x600, depth 3

def house(variant):
    titles = {
        0: "the house by day, seen from the front",
        1: "the house by day, seen from the left, across the garden mirror",
        2: "the house from the front, close to the glass ball and the windows",
        3: "the house at dusk, lit from inside through its glass windows",
    }
    s = Scene(f"""Recreation of the thesis's sceneHouse{variant}.txt (appendix A): 96 objects,
4 lights, 800x600, depth 3 - {titles[variant]}. A house of triangles with glass windows,
a garden mirror, trees and a glass ball.""", 800, 600, 3)
    matte = s.material(8, 5, 0.0, 1.0, 0.0)
    wall = s.material(10, 10, 0.0, 1.0, 0.0)
    pane = s.material(120, 80, 0.15, 1.0, 0.75)
    mirror = s.material(300, 90, 0.92, 1.0, 0.0)
    ball = s.material(150, 90, 0.1, 1.5, 0.9)
    roof = s.material(30, 25, 0.05, 1.0, 0.0)
    chrome = s.material(150, 90, 0.75, 1.0, 0.0)

    grass = (0.3, 0.55, 0.22)
    plaster = (0.92, 0.86, 0.72) if variant != 3 else (0.85, 0.8, 0.7)
    tiles = (0.62, 0.2, 0.14)
    glass_tint = (0.8, 0.9, 1.0)

    # Ground (normal up).
    g = 40
    s.quad((-g, 0, -g), (-g, 0, g), (g, 0, g), (g, 0, -g), grass, matte)

    # Front wall at z = 3 (normal +z), with two windows and a door cut out of it.
    z = 3.0

    def front(x0, y0, x1, y1, color=plaster, material=wall, dz=0.0):
        s.quad((x0, y0, z + dz), (x1, y0, z + dz), (x1, y1, z + dz), (x0, y1, z + dz), color, material)

    front(-4, 0, -0.6, 1.5)
    front(0.6, 0, 4, 1.5)
    front(-4, 3, 4, 4)
    front(-4, 1.5, -3, 3)
    front(-1.5, 1.5, -0.6, 3)
    front(0.6, 1.5, 1.5, 3)
    front(3, 1.5, 4, 3)
    front(-0.6, 2.4, 0.6, 3)
    # Window panes and the door, set slightly into the wall.
    front(-3, 1.5, -1.5, 3, glass_tint, pane, -0.05)
    front(1.5, 1.5, 3, 3, glass_tint, pane, -0.05)
    front(-0.6, 0, 0.6, 2.4, (0.42, 0.25, 0.12), roof, -0.05)
    # Side and back walls.
    s.quad((-4, 0, -3), (-4, 0, 3), (-4, 4, 3), (-4, 4, -3), plaster, wall)
    s.quad((4, 0, 3), (4, 0, -3), (4, 4, -3), (4, 4, 3), plaster, wall)
    s.quad((4, 0, -3), (-4, 0, -3), (-4, 4, -3), (4, 4, -3), plaster, wall)
    # Gable roof with overhang, ridge along x at height 6.2.
    s.quad((-4.4, 3.8, 3.5), (4.4, 3.8, 3.5), (4.4, 6.2, 0), (-4.4, 6.2, 0), tiles, roof)
    s.quad((4.4, 3.8, -3.5), (-4.4, 3.8, -3.5), (-4.4, 6.2, 0), (4.4, 6.2, 0), tiles, roof)
    s.triangle((-4, 4, 3), (-4, 4, -3), (-4, 6.0, 0), plaster, wall)
    s.triangle((4, 4, -3), (4, 4, 3), (4, 6.0, 0), plaster, wall)
    # Chimney: four sides of a box standing out of the back slope.
    cx0, cx1, cz0, cz1, cy0, cy1 = 2.0, 2.8, -1.6, -0.8, 4.5, 7.2
    brick = (0.55, 0.3, 0.25)
    s.quad((cx0, cy0, cz1), (cx1, cy0, cz1), (cx1, cy1, cz1), (cx0, cy1, cz1), brick, wall)
    s.quad((cx1, cy0, cz1), (cx1, cy0, cz0), (cx1, cy1, cz0), (cx1, cy1, cz1), brick, wall)
    s.quad((cx1, cy0, cz0), (cx0, cy0, cz0), (cx0, cy1, cz0), (cx1, cy1, cz0), brick, wall)
    s.quad((cx0, cy0, cz0), (cx0, cy0, cz1), (cx0, cy1, cz1), (cx0, cy1, cz0), brick, wall)
    # The garden mirror, standing left of the house and turned toward the door.
    mx, mz, angle = -7.5, 6.0, math.radians(50)
    ax = (math.cos(angle) * 1.6, 0, -math.sin(angle) * 1.6)
    base = (mx, 0.3, mz)
    s.quad(sub(base, ax), add(base, ax), add(add(base, ax), (0, 3.4, 0)), add(sub(base, ax), (0, 3.4, 0)),
           (0.1, 0.1, 0.1), mirror)
    # Path to the door (just above the grass).
    s.quad((-0.7, 0.01, 3), (-0.9, 0.01, 12), (0.9, 0.01, 12), (0.7, 0.01, 3), (0.7, 0.68, 0.62), matte)

    # Trees: a trunk and a crown of three spheres each.
    trunk = (0.35, 0.22, 0.1)
    leaves = [(0.15, 0.45, 0.15), (0.2, 0.5, 0.12), (0.12, 0.4, 0.2)]
    for k, (tx, tz) in enumerate([(7.5, -1.0), (9.5, 4.5), (-9.5, -2.5)]):
        s.quad((tx - 0.2, 0, tz), (tx + 0.2, 0, tz), (tx + 0.2, 2.6, tz), (tx - 0.2, 2.6, tz), trunk, matte)
        s.sphere((tx, 3.4, tz), 1.3, leaves[k], matte)
        s.sphere((tx - 0.7, 2.8, tz + 0.3), 0.9, leaves[(k + 1) % 3], matte)
        s.sphere((tx + 0.6, 4.3, tz - 0.2), 0.8, leaves[(k + 2) % 3], matte)
    # Bushes under the windows.
    for k in range(12):
        x = -3.7 + k * (7.4 / 11)
        if abs(x) < 0.9:
            x = math.copysign(0.95 + abs(x) * 0.3, x if x != 0 else 1)
        s.sphere((x, 0.3, 3.45), 0.35, (0.16 + 0.02 * (k % 3), 0.42, 0.16), matte)
    # The glass ball, a mirror ball and the door knob.
    s.sphere((4.5, 1.0, 7.5), 1.0, (0.95, 0.98, 1.0), ball)
    s.sphere((-3.0, 0.7, 8.0), 0.7, (0.9, 0.9, 0.9), chrome)
    s.sphere((0.4, 1.2, 3.0), 0.07, (0.9, 0.75, 0.3), chrome)
    # Stones along the path.
    for k in range(9):
        zz = 3.8 + k * 0.95
        w = 0.75 + 0.2 * (zz - 3) / 9
        s.sphere((-w - 0.25, 0.12, zz), 0.18, (0.6, 0.6, 0.62), matte)
        s.sphere((w + 0.25, 0.12, zz), 0.18, (0.6, 0.6, 0.62), matte)

    if variant == 3:
        s.light((0, 2.2, 0), (0.9, 0.7, 0.4))
        s.light((-2.2, 2.5, -1.5), (0.5, 0.35, 0.2))
        s.light((-15, 20, 25), (0.12, 0.14, 0.25))
        s.light((0.0, 2.9, 4.0), (0.35, 0.25, 0.12))
    else:
        s.light((-12, 18, 16), (0.8, 0.78, 0.7))
        s.light((14, 10, 12), (0.25, 0.27, 0.32))
        s.light((0, 2.2, 0), (0.25, 0.2, 0.12))
        s.light((0, 3.2, 6), (0.15, 0.15, 0.15))

    views = {
        0: ((0, 4.5, 24), (0, 2.8, 0), 10.5),
        1: ((-17, 4.0, 17), (-1, 2.4, 2), 9.5),
        2: ((2.5, 2.2, 15), (1, 2.0, 3), 6.5),
        3: ((0, 4.5, 24), (0, 2.8, 0), 10.5),
    }
    s.look(*views[variant])
    s.write(f"house{variant}.txt", 96, 4)


if __name__ == "__main__":
    time_scene()
    test_scene()
    for v in range(4):
        house(v)
