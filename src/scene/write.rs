//! Writes a scene in the thesis format, so that `parse(write(scene)) == scene`.
//!
//! Numbers use Rust's shortest round-trip formatting, which never loses a bit and never
//! uses an exponent, so every value reads back exactly.

use std::fmt::Write;

use glam::DVec3;

use super::model::Scene;

/// The scene as version 1.0 text: header, then Camera, Screen, Material, Light, Sphere,
/// Triangle and Mesh blocks (empty lists are left out: a block holds at least one item).
/// A mesh is written as its block, never as the triangles its OBJ made.
pub fn write_scene(scene: &Scene) -> String {
    let mut out = String::new();
    let w = &mut out;
    // Writing into a String cannot fail.
    let _ = writeln!(w, "scene file version 1.0");
    let _ = writeln!(w, "Number of lights: {}", scene.lights.len());
    let _ = writeln!(w, "Number of objects: {}", scene.file_object_count());
    let _ = writeln!(w, "Number of materials: {}", scene.materials.len());

    let c = &scene.camera;
    block(w, "Camera", [()], |w, ()| {
        prop(w, "position", vec(c.position));
        prop(w, "direction", vec(c.direction));
        prop(w, "up direction", vec(c.up));
        prop(w, "right direction", vec(c.right));
        prop(w, "zoom", c.zoom.to_string());
    });
    if let Some(s) = &scene.screen {
        block(w, "Screen", [s], |w, s| {
            prop(w, "width", s.width.to_string());
            prop(w, "height", s.height.to_string());
            prop(w, "depth", s.depth.to_string());
        });
    }
    block(w, "Material", &scene.materials, |w, m| {
        prop(w, "shininess", m.shininess.to_string());
        prop(w, "specular", m.specular.to_string());
        prop(w, "reflection", m.reflection.to_string());
        prop(w, "refraction", m.refraction.to_string());
        prop(w, "transparency", m.transparency.to_string());
    });
    block(w, "Light", &scene.lights, |w, l| {
        prop(w, "position", vec(l.position));
        prop(w, "color", vec(l.color));
    });
    block(w, "Sphere", &scene.spheres, |w, s| {
        prop(w, "position", vec(s.center));
        prop(w, "radius", s.radius.to_string());
        prop(w, "color", vec(s.color));
        prop(w, "material", (s.material + 1).to_string());
    });
    block(w, "Triangle", scene.file_triangles(), |w, t| {
        let [a, b, c] = t.vertices;
        prop(w, "vertices", format!("{}; {}; {}", vec(a), vec(b), vec(c)));
        prop(w, "color", vec(t.color));
        prop(w, "material", (t.material + 1).to_string());
    });
    block(w, "Mesh", &scene.meshes, |w, m| {
        prop(w, "file", m.file.clone());
        prop(w, "scale", vec(m.scale));
        prop(w, "rotation", vec(m.rotation));
        prop(w, "translation", vec(m.translation));
        prop(w, "color", vec(m.color));
        prop(w, "material", (m.material + 1).to_string());
        for g in &m.groups {
            prop(
                w,
                "group",
                format!("{}; {}; {}", g.name, vec(g.color), g.material + 1),
            );
        }
    });
    out
}

/// One block of `items`, separated by `<next>`; nothing when there are none.
fn block<T>(
    w: &mut String,
    name: &str,
    items: impl IntoIterator<Item = T>,
    mut body: impl FnMut(&mut String, T),
) {
    let mut items = items.into_iter().peekable();
    if items.peek().is_none() {
        return;
    }
    let _ = writeln!(w, "\n<{name}>");
    let mut first = true;
    for item in items {
        if !first {
            let _ = writeln!(w, "<next>");
        }
        first = false;
        body(w, item);
    }
    let _ = writeln!(w, "<end>");
}

fn prop(w: &mut String, name: &str, value: String) {
    let _ = writeln!(w, "  {name}: {value}");
}

fn vec(v: DVec3) -> String {
    format!("{}, {}, {}", v.x, v.y, v.z)
}
