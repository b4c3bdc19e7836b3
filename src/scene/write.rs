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
    let _ = writeln!(w, "Number of materials: {}", scene.file_materials().len());

    let c = &scene.camera;
    block(w, "Camera", [()], |w, ()| {
        prop(w, "position", vec(c.position));
        prop(w, "direction", vec(c.direction));
        prop(w, "up direction", vec(c.up));
        prop(w, "right direction", vec(c.right));
        prop(w, "zoom", num(c.zoom));
    });
    if let Some(s) = &scene.screen {
        block(w, "Screen", [s], |w, s| {
            prop(w, "width", s.width.to_string());
            prop(w, "height", s.height.to_string());
            prop(w, "depth", s.depth.to_string());
        });
    }
    block(w, "Material", scene.file_materials(), |w, m| {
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
        prop(w, "radius", num(s.radius));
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
        // Flat is the default: a flat mesh is written as it was before `normals` existed.
        if m.normals != super::mesh::Normals::Flat {
            prop(w, "normals", m.normals.name().to_owned());
        }
        if m.crease != super::mesh::DEFAULT_CREASE_DEGREES {
            prop(w, "crease", num(m.crease));
        }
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
    format!("{}, {}, {}", num(v.x), num(v.y), num(v.z))
}

/// `x` as the file writes it: the shortest text that reads back as the same number, with
/// -0 written as 0 (the same value, and what a person expects to read).
fn num(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else {
        x.to_string()
    }
}

/// `text` (a scene file) with the properties of its `<Camera>` block replaced by those of
/// `camera`, everything else kept as it was, comments included. A block in the look-at form
/// stays in it (`target` is its `look at`, and the field of view follows from the zoom and
/// `screen_width`); one in the thesis form gets its five vectors and zoom. Numbers are
/// rounded to 6 decimals, which moves no pixel. `None` when the text has no camera block.
pub fn replace_camera(
    text: &str,
    camera: &super::Camera,
    target: DVec3,
    screen_width: u32,
) -> Option<String> {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let content = |line: &str| line.split('#').next().unwrap_or("").trim().to_owned();
    let start = lines.iter().position(|l| content(l) == "<Camera>")?;
    let end = start + lines[start..].iter().position(|l| content(l) == "<end>")?;
    let look_at = lines[start + 1..end]
        .iter()
        .any(|l| content(l).starts_with("look at"));
    let newline = if text.contains("\r\n") { "\r\n" } else { "\n" };
    let short = |v: DVec3| {
        let n = |x: f64| {
            let s = format!("{:.6}", x);
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" || s.is_empty() {
                "0".to_owned()
            } else {
                s.to_owned()
            }
        };
        format!("{}, {}, {}", n(v.x), n(v.y), n(v.z))
    };
    let mut block = Vec::new();
    if look_at {
        let half_width = f64::from(screen_width) / 2.0;
        let degrees = 2.0 * (half_width / camera.zoom).atan().to_degrees();
        block.push(format!("  position: {}", short(camera.position)));
        block.push(format!("  look at: {}", short(target)));
        block.push(format!("  up: {}", short(camera.up.normalize())));
        block.push(format!(
            "  field of view: {}",
            (degrees * 1e6).round() / 1e6
        ));
    } else {
        block.push(format!("  position: {}", short(camera.position)));
        block.push(format!(
            "  direction: {}",
            short(camera.direction.normalize())
        ));
        block.push(format!("  up direction: {}", short(camera.up.normalize())));
        block.push(format!(
            "  right direction: {}",
            short(camera.right.normalize())
        ));
        block.push(format!("  zoom: {}", (camera.zoom * 1e6).round() / 1e6));
    }
    let mut out: String = lines[..=start].concat();
    if !out.ends_with('\n') {
        out.push_str(newline);
    }
    for line in block {
        out.push_str(&line);
        out.push_str(newline);
    }
    out.push_str(&lines[end..].concat());
    Some(out)
}

#[cfg(test)]
mod camera_tests {
    use super::*;
    use crate::scene::parse_str;

    const THESIS: &str = "scene file version 1.0\nNumber of lights: 0\nNumber of objects: 0\n\
        Number of materials: 0\n# the view\n<Camera>   # kept\n position: 0, 0, 10\n \
        direction: 0, 0, -1 # gone\n up direction: 0, 1, 0\n right direction: 1, 0, 0\n \
        zoom: 100\n<end>\n# after\n";

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-6
    }

    #[test]
    fn a_thesis_camera_is_rewritten_in_place() {
        let mut camera = parse_str(THESIS, "t").unwrap().scene.camera;
        camera.position = DVec3::new(1.0, 2.0, 3.0);
        camera.direction = DVec3::new(-1.0, 0.0, 0.0);
        camera.right = DVec3::new(0.0, 0.0, 1.0);
        let text = replace_camera(THESIS, &camera, DVec3::ZERO, 800).unwrap();
        assert!(text.starts_with("scene file version 1.0\n"));
        assert!(text.contains("# the view\n<Camera>   # kept\n  position: 1, 2, 3\n"));
        assert!(text.ends_with("<end>\n# after\n"), "{text}");
        assert!(!text.contains("gone"));
        let back = parse_str(&text, "t").unwrap().scene.camera;
        assert!(close(back.position, camera.position));
        assert!(close(back.direction, camera.direction));
        assert!(close(back.right, camera.right));
        assert_eq!(back.zoom, 100.0);
    }

    #[test]
    fn a_look_at_camera_stays_in_its_form() {
        let text = THESIS.replace(
            " direction: 0, 0, -1 # gone\n up direction: 0, 1, 0\n right direction: 1, 0, 0\n \
             zoom: 100\n",
            " look at: 0, 0, 0\n up: 0, 1, 0\n field of view: 60\n",
        );
        let mut camera = parse_str(&text, "t").unwrap().scene.camera;
        camera.position = DVec3::new(3.0, 0.0, 4.0);
        camera.direction = -camera.position;
        camera.right = camera.direction.cross(camera.up).normalize();
        let out = replace_camera(&text, &camera, DVec3::ZERO, 800).unwrap();
        assert!(out.contains("  look at: 0, 0, 0\n"), "{out}");
        assert!(out.contains("  field of view: 60\n"), "{out}");
        assert!(!out.contains("zoom"));
        let back = parse_str(&out, "t").unwrap().scene.camera;
        assert!(close(back.position, camera.position));
        assert!((back.zoom - camera.zoom).abs() < 1e-6);
    }

    #[test]
    fn text_without_a_camera_block_is_refused() {
        assert_eq!(
            replace_camera(
                "scene file version 1.0\n",
                &parse_str(THESIS, "t").unwrap().scene.camera,
                DVec3::ZERO,
                8
            ),
            None
        );
    }
}
