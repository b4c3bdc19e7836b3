//! Writes a scene as POV-Ray 3.7 SDL, for timing POV-Ray on the same scenes
//! (docs/BENCHMARKS.md). The light model is mapped as closely as POV-Ray's allows; where
//! the two differ, docs/scene-format.md says how.

use std::fmt::Write;

use glam::DVec3;

use super::model::{Material, Scene};
use super::AMBIENT;

fn v(p: DVec3) -> String {
    format!("<{}, {}, {}>", p.x, p.y, p.z)
}

/// The scene as POV-Ray SDL at `depth` (POV-Ray counts the primary ray as level 1) with
/// `cutoff` as its `adc_bailout`. Render with `+W<width> +H<height>` of the Screen block.
pub fn write_pov(scene: &Scene, depth: u32, cutoff: f32) -> String {
    let mut out = String::new();
    let w = &mut out;
    let screen = scene.screen();
    let c = &scene.camera;
    let _ = writeln!(w, "// Written by paprsek scene export --pov.");
    let _ = writeln!(w, "#version 3.7;");
    let _ = writeln!(
        w,
        "global_settings {{ assumed_gamma 1.0 ambient_light rgb 1 max_trace_level {} \
         adc_bailout {} }}",
        depth + 1,
        cutoff
    );
    let _ = writeln!(w, "background {{ rgb 0 }}");
    // POV-Ray's ray through a pixel is direction + x right + y up, x and y from -1/2 to
    // 1/2: the image plane `zoom` pixels away is `zoom / width` of a unit-wide right.
    let width = f64::from(screen.width);
    let _ = writeln!(
        w,
        "camera {{ perspective location {} direction {} right {} up {} }}",
        v(c.position),
        v(c.direction.normalize() * c.zoom / width),
        v(c.right.normalize()),
        v(c.up.normalize() * f64::from(screen.height) / width)
    );
    for l in &scene.lights {
        let _ = writeln!(
            w,
            "light_source {{ {} color rgb {} }}",
            v(l.position),
            v(l.color)
        );
    }
    for s in &scene.spheres {
        let _ = writeln!(
            w,
            "sphere {{ {}, {} {} }}",
            v(s.center),
            s.radius,
            texture(s.color, &scene.materials[s.material])
        );
    }
    // The file's own triangles, then each mesh's (Scene::meshes says how many).
    let from_meshes: usize = scene.meshes.iter().map(|m| m.triangles).sum();
    let own = scene.triangles.len().saturating_sub(from_meshes);
    for t in &scene.triangles[..own] {
        let _ = writeln!(
            w,
            "triangle {{ {} {} }}",
            corners(t),
            texture(t.color, &scene.materials[t.material])
        );
    }
    let mut start = own;
    for mesh in &scene.meshes {
        let end = (start + mesh.triangles).min(scene.triangles.len());
        write_mesh(w, scene, &scene.triangles[start..end]);
        start = end;
    }
    out
}

/// The materials, numbered from 1 as in the scene file, whose totally reflected light
/// POV-Ray weighs otherwise than paprsek. At a total internal reflection POV-Ray 3.7 sends
/// all of the light along the mirror, unfiltered by the transmit, and skips the surface's
/// own reflection there (`ComputeLightedTexture` in its `trace.cpp`); paprsek sends the
/// reflected and the refracted shares, `wr + wt = 1 - wl`, so that no surface gives back
/// more than it receives. The two agree where `wl` is 0, and SDL has no weight for the
/// totally reflected ray alone. Only triangles count: a ray that enters a sphere meets its
/// surface again at the angle it entered at, never beyond the critical one.
pub fn differs_at_total_reflection(scene: &Scene) -> Vec<usize> {
    let mut used = vec![false; scene.materials.len()];
    for t in &scene.triangles {
        if let Some(u) = used.get_mut(t.material) {
            *u = true;
        }
    }
    scene
        .materials
        .iter()
        .enumerate()
        .filter(|&(i, m)| {
            used[i] && m.refraction != 1.0 && m.refracted_weight() > 0.0 && m.local_weight() > 0.0
        })
        .map(|(i, _)| i + 1)
        .collect()
}

/// A triangle's corners as SDL.
fn corners(t: &super::model::Triangle) -> String {
    let [a, b, c] = t.vertices;
    format!("{}, {}, {}", v(a), v(b), v(c))
}

/// Not parallel to any face a modeller is likely to make (axis-aligned or at 45 degrees):
/// POV-Ray tells a mesh's inside from the faces a ray along it crosses.
const INSIDE_VECTOR: &str = "<0.2831, 0.8513, 0.4419>";

/// A mesh's triangles as one POV-Ray `mesh` per look (colour and material) in the order
/// the looks first appear, each with `inside_vector`: a solid object, so that a glass mesh
/// refracts into it and out of it as paprsek does, where separate triangles with an
/// `interior` each are no solid; and the look written once, not per triangle.
fn write_mesh(w: &mut String, scene: &Scene, triangles: &[super::model::Triangle]) {
    type Look = (usize, [u64; 3]);
    let look =
        |t: &super::model::Triangle| -> Look { (t.material, t.color.to_array().map(f64::to_bits)) };
    // Each look's triangles, the looks in the order they first appear.
    let mut groups: Vec<Vec<&super::model::Triangle>> = Vec::new();
    let mut index: std::collections::HashMap<Look, usize> = std::collections::HashMap::new();
    for t in triangles {
        let at = *index.entry(look(t)).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[at].push(t);
    }
    for group in groups {
        let _ = writeln!(w, "mesh {{");
        for t in &group {
            match t.normals {
                // POV-Ray interpolates the normals as paprsek does; it has no correction
                // of the shadow terminator (docs/scene-format.md).
                Some([na, nb, nc]) => {
                    let [a, b, c] = t.vertices;
                    let _ = writeln!(
                        w,
                        "  smooth_triangle {{ {}, {}, {}, {}, {}, {} }}",
                        v(a),
                        v(na),
                        v(b),
                        v(nb),
                        v(c),
                        v(nc)
                    );
                }
                None => {
                    let _ = writeln!(w, "  triangle {{ {} }}", corners(t));
                }
            }
        }
        let t = group[0];
        let _ = writeln!(
            w,
            "  inside_vector {INSIDE_VECTOR} {}\n}}",
            texture(t.color, &scene.materials[t.material])
        );
    }
}

/// POV-Ray scales a surface's own light by 1 - transmit and adds reflection on top; our
/// model gives it (1 - r)(1 - t) (docs/shading.md), so diffuse and ambient are scaled to
/// make up the difference.
fn texture(color: DVec3, m: &Material) -> String {
    let transmit = m.refracted_weight();
    let scale = if transmit < 1.0 {
        m.local_weight() / (1.0 - transmit)
    } else {
        0.0
    };
    let phong = if m.specular > 0 {
        format!(" phong {} phong_size {}", m.specular_weight(), m.shininess)
    } else {
        String::new()
    };
    format!(
        "texture {{ pigment {{ rgbt <{}, {}, {}, {}> }} finish {{ ambient {} diffuse {}{} \
         reflection {} }} }} interior {{ ior {} }}",
        color.x,
        color.y,
        color.z,
        transmit,
        AMBIENT * scale,
        scale,
        phong,
        m.reflected_weight(),
        m.refraction
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_time_scene_exports_every_object_and_light() {
        let scene = crate::scene::builtin::THESIS_SCENES
            .iter()
            .find(|(name, _)| *name == "time")
            .map(|(_, text)| crate::scene::parse_str(text, "time").unwrap().scene)
            .unwrap();
        let pov = write_pov(&scene, 4, 1.0 / 256.0);
        assert_eq!(pov.matches("sphere {").count(), scene.spheres.len());
        assert_eq!(pov.matches("triangle {").count(), scene.triangles.len());
        assert_eq!(pov.matches("light_source {").count(), scene.lights.len());
        assert!(pov.contains("max_trace_level 5 adc_bailout 0.00390625"));
        assert!(!pov.contains("NaN") && !pov.contains("inf"));
        assert!(!pov.contains("mesh {"), "a scene without meshes has none");
    }

    #[test]
    fn only_refracting_triangles_that_keep_some_light_of_their_own_differ_at_total_reflection() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
        let mut scene = crate::scene::parse_file(&dir.join("knot.txt"))
            .unwrap()
            .scene;
        assert!(differs_at_total_reflection(&scene).is_empty(), "opaque");
        let knot = scene.triangles.last().unwrap().material;
        let glass = |m: &mut Material, transparency: f64, refraction: f64| {
            m.transparency = transparency;
            m.refraction = refraction;
        };
        glass(&mut scene.materials[knot], 0.9, 1.5);
        assert_eq!(differs_at_total_reflection(&scene), vec![knot + 1]);
        // Clear glass keeps no light of its own: both send it all along the mirror.
        glass(&mut scene.materials[knot], 1.0, 1.5);
        scene.materials[knot].reflection = 0.0;
        assert!(differs_at_total_reflection(&scene).is_empty(), "clear");
        // No bend, no total reflection.
        glass(&mut scene.materials[knot], 0.9, 1.0);
        assert!(differs_at_total_reflection(&scene).is_empty(), "ior 1");
        // A glass material only on spheres is never totally reflected.
        scene.triangles.clear();
        glass(&mut scene.materials[knot], 0.9, 1.5);
        assert!(
            differs_at_total_reflection(&scene).is_empty(),
            "no triangles"
        );
    }

    #[test]
    fn a_smooth_mesh_is_written_as_smooth_triangles() {
        use crate::scene::procedural::{generate_mesh, mesh_scene, MeshShape};
        let mesh = generate_mesh(MeshShape::Icosphere, 80).unwrap();
        let settings = crate::scene::RenderSettings {
            width: 8,
            height: 8,
            depth: 1,
        };
        let mut scene = mesh_scene(MeshShape::Icosphere, &mesh, "ico.obj", &settings).unwrap();
        let pov = write_pov(&scene, 1, 0.0);
        assert_eq!(pov.matches("smooth_triangle {").count(), 80);
        scene.triangles[0].normals = None;
        let pov = write_pov(&scene, 1, 0.0);
        assert_eq!(pov.matches("smooth_triangle {").count(), 79);
        assert_eq!(pov.matches(" triangle {").count(), 1);
    }

    #[test]
    fn a_mesh_is_one_solid_per_look_with_its_texture_once() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
        let scene = crate::scene::parse_file(&dir.join("knot.txt"))
            .unwrap()
            .scene;
        let pov = write_pov(&scene, 4, 1.0 / 256.0);
        let from_meshes: usize = scene.meshes.iter().map(|m| m.triangles).sum();
        let own = scene.triangles.len() - from_meshes;
        assert!(from_meshes > 1000);
        // The knot and its plinth group: two looks, two solids.
        assert_eq!(pov.matches("mesh {").count(), 2);
        assert_eq!(pov.matches("inside_vector").count(), 2);
        assert_eq!(pov.matches("triangle {").count(), scene.triangles.len());
        // A texture per solid, per own triangle and per sphere: not per mesh triangle.
        assert_eq!(
            pov.matches("texture {").count(),
            2 + own + scene.spheres.len()
        );
        // Every mesh triangle is inside a mesh block.
        let meshes: usize = pov
            .split("mesh {")
            .skip(1)
            .map(|block| {
                block[..block.find("inside_vector").unwrap()]
                    .matches("triangle {")
                    .count()
            })
            .sum();
        assert_eq!(meshes, from_meshes);
    }
}
