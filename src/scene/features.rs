//! Which effects a scene calls for, so that renderers simulate only those, the contribution
//! cutoff that stops rays too faint to matter, and what the thesis's GPU design would need
//! in memory to render a scene.

use super::model::Scene;
use super::settings::RenderSettings;
use crate::{Error, Result};

/// Bytes per hit-stack node in the thesis design (SPEC section 2, 5.5).
pub const THESIS_HIT_NODE_BYTES: u64 = 56;
/// Bytes per colour-stack entry in the thesis design.
pub const THESIS_COLOR_ENTRY_BYTES: u64 = 16;

/// The default contribution cutoff: a reflected or refracted ray whose weight along its
/// path (the product of the weights from the primary ray down) is below 1/256 is not
/// traced. Its colour could change its pixel by at most 1/256 of what the light there
/// gives, about one 8-bit step of a pixel lit at full strength (POV-Ray's `adc_bailout`
/// default is 1/255). docs/shading.md gives its measured effect.
pub const DEFAULT_CUTOFF: f32 = 1.0 / 256.0;

/// The weight along its path of a ray spawned with material weight `weight` from a ray of
/// path weight `path`, when that ray is traced under `cutoff`; `None` when it is not.
///
/// Every renderer decides in float32, with the weights rounded to float32 as the GPU
/// holds them, so that the CPU reference and every GPU schedule trace the same rays: a
/// product compared in f64 could fall on the other side of the cutoff. A product that
/// underflows to 0 is not traced (its colour could not be seen).
pub fn traced_weight(path: f32, weight: f32, cutoff: f32) -> Option<f32> {
    let w = path * weight;
    (w > 0.0 && w >= cutoff).then_some(w)
}

/// Checks a cutoff given by a user: from 0 (trace every ray of weight above 0) to 1.
pub fn check_cutoff(cutoff: f32) -> Result<()> {
    if (0.0..=1.0).contains(&cutoff) {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "cutoff {cutoff}: a path weight from 0 (trace everything) to 1 is expected"
        )))
    }
}

/// What a scene's materials and lights allow, whatever the render settings: the strongest
/// weights its spawned rays can have. Computed once per scene (a prepared GPU scene keeps
/// it); [`SceneEffects::at`] gives the [`Features`] of one render.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SceneEffects {
    /// The largest float32 reflected weight of a material an object uses (0: none).
    pub reflected: f32,
    /// The largest float32 refracted weight of a material an object uses.
    pub refracted: f32,
    /// The largest of min(reflected, refracted) over the materials used: above the cutoff,
    /// a hit can spawn two rays.
    pub branching: f32,
    /// There are lights and objects.
    pub lit: bool,
    /// An object's material has a highlight.
    pub specular: bool,
    /// Some triangle is shaded with its vertex normals.
    pub smooth: bool,
    /// An object's material lets light through (a refracted weight above 0, in f64, so
    /// in either precision of the kernels).
    pub translucent: bool,
}

impl SceneEffects {
    pub fn of(scene: &Scene) -> SceneEffects {
        let mut e = SceneEffects {
            lit: !scene.lights.is_empty() && scene.object_count() > 0,
            smooth: scene
                .triangles
                .iter()
                .any(|t| t.normals.is_some() && !t.is_degenerate()),
            ..SceneEffects::default()
        };
        let used = scene
            .spheres
            .iter()
            .map(|s| s.material)
            .chain(scene.triangles.iter().map(|t| t.material))
            .map(|m| scene.materials[m]);
        for m in used {
            let reflected = m.reflected_weight() as f32;
            let refracted = m.refracted_weight() as f32;
            e.reflected = e.reflected.max(reflected);
            e.refracted = e.refracted.max(refracted);
            e.branching = e.branching.max(reflected.min(refracted));
            e.specular |= m.specular > 0;
            e.translucent |= m.refracted_weight() > 0.0;
        }
        e
    }

    /// The features of a render at `depth` under `cutoff`.
    pub fn at(&self, depth: u32, cutoff: f32) -> Features {
        let kept = |w: f32| depth > 0 && traced_weight(1.0, w, cutoff).is_some();
        let reflection = kept(self.reflected);
        let refraction = kept(self.refracted);
        // The largest weight any spawned ray can have relative to its parent.
        let strongest = match (reflection, refraction) {
            (true, true) => self.reflected.max(self.refracted),
            (true, false) => self.reflected,
            (false, true) => self.refracted,
            (false, false) => 0.0,
        };
        // A path's float32 weight is a product of factors each at most `strongest`, and
        // rounding is monotonic, so it is at most `strongest` multiplied as often.
        let mut effective_depth = 0;
        let mut bound = 1.0f32;
        while effective_depth < depth {
            match traced_weight(bound, strongest, cutoff) {
                Some(w) => {
                    bound = w;
                    effective_depth += 1;
                }
                None => break,
            }
        }
        Features {
            reflection,
            refraction,
            shadows: self.lit,
            specular: self.lit && self.specular,
            smooth: self.smooth,
            shadows_cross: self.lit && self.translucent,
            branching: effective_depth > 0 && kept(self.branching),
            depth,
            effective_depth,
            cutoff,
        }
    }
}

/// The effects a render needs, and the deepest level at which a ray can still carry
/// weight. An effect is called for only when an object that is drawn uses a material
/// with that effect, and the depth and the cutoff let it happen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Features {
    /// Some object reflects with a weight the cutoff keeps, and depth >= 1.
    pub reflection: bool,
    /// Some object is transparent ((1 - reflection) * transparency) with a weight the
    /// cutoff keeps, and depth >= 1.
    pub refraction: bool,
    /// There are lights and objects, so shadow rays are traced.
    pub shadows: bool,
    /// Some object has a highlight (specular > 0) and there are lights.
    pub specular: bool,
    /// Some triangle is shaded with its vertex normals (docs/shading.md, "Smooth
    /// shading"); named among the effects only when it is.
    pub smooth: bool,
    /// Shadow rays are traced and some object lets light through, so that a shadow ray
    /// can cross surfaces on its way to the light (at any depth: a shadow ray's
    /// transmission does not depend on refracted rays being traced). Without it a shadow
    /// ray's first crossing stops it.
    pub shadows_cross: bool,
    /// Some hit can spawn both a reflected and a refracted ray: the number of rays may
    /// double from one level to the next.
    pub branching: bool,
    /// The depth asked for.
    pub depth: u32,
    /// The deepest tree level any ray can reach: past it every path's weight is below the
    /// cutoff (or no material spawns rays at all). At most `depth`.
    pub effective_depth: u32,
    pub cutoff: f32,
}

impl Features {
    pub fn of(scene: &Scene, settings: &RenderSettings, cutoff: f32) -> Features {
        SceneEffects::of(scene).at(settings.depth, cutoff)
    }

    /// Each effect with whether it is called for.
    fn effects(&self) -> [(bool, &'static str); 4] {
        [
            (self.reflection, "reflection"),
            (self.refraction, "refraction"),
            (self.shadows, "shadows"),
            (self.specular, "specular"),
        ]
    }

    /// The names of the effects called for, for messages.
    pub fn names(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = self
            .effects()
            .into_iter()
            .filter_map(|(on, name)| on.then_some(name))
            .collect();
        if self.smooth {
            names.push("smooth shading");
        }
        names
    }

    /// The effects switched off, for messages.
    pub fn switched_off(&self) -> Vec<&'static str> {
        self.effects()
            .into_iter()
            .filter_map(|(on, name)| (!on).then_some(name))
            .collect()
    }

    /// One line for `check` and `render`: what runs, what was switched off, and the depth
    /// that is traced.
    pub fn summary(&self) -> String {
        let on = self.names();
        let off = self.switched_off();
        let mut s = format!(
            "effects: {}",
            if on.is_empty() {
                "none (flat colours only)".to_owned()
            } else {
                on.join(", ")
            }
        );
        if !off.is_empty() {
            s += &format!("; switched off: {}", off.join(", "));
        }
        s += &format!(
            "; depth {} traced of {} asked (cutoff {})",
            self.effective_depth, self.depth, self.cutoff
        );
        s
    }
}

/// Memory of the thesis's per-pixel stacks (SPEC section 2): `depth + 1` hit nodes of 56
/// bytes and `2 depth + 1` colour entries of 16 bytes for every pixel.
pub fn thesis_stack_bytes(settings: &RenderSettings) -> u64 {
    let depth = u64::from(settings.depth);
    let per_pixel =
        (depth + 1) * THESIS_HIT_NODE_BYTES + (2 * depth + 1) * THESIS_COLOR_ENTRY_BYTES;
    settings.pixel_count() as u64 * per_pixel
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One lit sphere of a material with `reflection` and `transparency`, specular 0.
    fn scene(reflection: f64, transparency: f64) -> Scene {
        let text = format!(
            "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 1\n\
             Number of materials: 1\n\
             <Camera>\n position: 0, 0, 5\n direction: 0, 0, -1\n up direction: 0, 1, 0\n\
             right direction: 1, 0, 0\n zoom: 8\n<end>\n\
             <Screen>\n width: 8\n height: 8\n depth: 4\n<end>\n\
             <Material>\n shininess: 1\n specular: 0\n reflection: {reflection}\n\
             refraction: 1\n transparency: {transparency}\n<end>\n\
             <Light>\n position: 0, 5, 5\n color: 1, 1, 1\n<end>\n\
             <Sphere>\n position: 0, 0, 0\n radius: 1\n color: 1, 1, 1\n material: 1\n<end>\n"
        );
        crate::scene::parse_str(&text, "features test")
            .unwrap()
            .scene
    }

    fn settings(depth: u32) -> RenderSettings {
        RenderSettings {
            width: 8,
            height: 8,
            depth,
        }
    }

    #[test]
    fn a_matte_scene_traces_depth_zero_whatever_is_asked() {
        let f = Features::of(&scene(0.0, 0.0), &settings(4), 0.0);
        assert!(!f.reflection && !f.refraction && !f.specular && f.shadows);
        assert_eq!(f.effective_depth, 0);
    }

    #[test]
    fn the_cutoff_bounds_the_depth_by_the_strongest_weight() {
        // Reflection 0.5: path weights 0.5, 0.25, ... 2^-8 = 1/256 is kept, 2^-9 is not.
        let f = Features::of(&scene(0.5, 0.0), &settings(20), DEFAULT_CUTOFF);
        assert!(f.reflection && !f.refraction);
        assert_eq!(f.effective_depth, 8);
        // No cutoff: the depth asked for (0.5^20 is far above float32's smallest).
        let f = Features::of(&scene(0.5, 0.0), &settings(20), 0.0);
        assert_eq!(f.effective_depth, 20);
        // A perfect mirror is never cut off.
        let f = Features::of(&scene(1.0, 0.0), &settings(64), DEFAULT_CUTOFF);
        assert_eq!(f.effective_depth, 64);
        // A weight below the cutoff is switched off altogether.
        let f = Features::of(&scene(0.001, 0.0), &settings(5), DEFAULT_CUTOFF);
        assert!(!f.reflection);
        assert_eq!(f.effective_depth, 0);
    }

    #[test]
    fn shadow_rays_cross_surfaces_only_where_a_material_lets_light_through() {
        // Glass, even at depth 0 and with its refracted rays cut off: its shadows still
        // let light through.
        for (depth, cutoff) in [(4, DEFAULT_CUTOFF), (0, DEFAULT_CUTOFF), (4, 1.0)] {
            let f = Features::of(&scene(0.0, 0.5), &settings(depth), cutoff);
            assert!(f.shadows_cross, "depth {depth}, cutoff {cutoff}");
        }
        // A weight too small for float32 is still light let through in f64.
        assert!(Features::of(&scene(0.0, 1e-60), &settings(4), DEFAULT_CUTOFF).shadows_cross);
        for opaque in [scene(0.0, 0.0), scene(0.5, 0.0), scene(1.0, 1.0)] {
            assert!(!Features::of(&opaque, &settings(4), 0.0).shadows_cross);
        }
    }

    #[test]
    fn a_product_at_the_cutoff_is_traced_and_one_below_is_not() {
        assert_eq!(traced_weight(0.5, 0.5, 0.25), Some(0.25));
        assert_eq!(traced_weight(0.5, 0.49, 0.25), None);
        assert_eq!(
            traced_weight(1e-30, 1e-30, 0.0),
            None,
            "an underflow is not traced"
        );
        assert_eq!(traced_weight(1.0, 0.0, 0.0), None);
    }

    #[test]
    fn cutoffs_outside_zero_to_one_are_refused() {
        assert!(check_cutoff(0.0).is_ok() && check_cutoff(1.0).is_ok());
        for bad in [-0.1, 1.5, f32::NAN, f32::INFINITY] {
            assert!(check_cutoff(bad).is_err(), "{bad}");
        }
    }
}
