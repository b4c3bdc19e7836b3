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
    for t in &scene.triangles {
        let [a, b, c] = t.vertices;
        let _ = writeln!(
            w,
            "triangle {{ {}, {}, {} {} }}",
            v(a),
            v(b),
            v(c),
            texture(t.color, &scene.materials[t.material])
        );
    }
    out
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
    }
}
