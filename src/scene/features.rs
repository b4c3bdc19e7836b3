//! Which effects a scene calls for, so that renderers simulate only those, and what the
//! thesis's GPU design would need in memory to render it.

use super::model::Scene;
use super::settings::RenderSettings;

/// Bytes per hit-stack node in the thesis design (SPEC section 2, 5.5).
pub const THESIS_HIT_NODE_BYTES: u64 = 56;
/// Bytes per colour-stack entry in the thesis design.
pub const THESIS_COLOR_ENTRY_BYTES: u64 = 16;

/// The effects a scene needs at a given depth. An effect is called for only when an object
/// that is drawn uses a material with that effect and the depth lets it happen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Features {
    /// Some object reflects (reflection > 0) and depth >= 1.
    pub reflection: bool,
    /// Some object is transparent ((1 - reflection) * transparency > 0) and depth >= 1.
    pub refraction: bool,
    /// There are lights and objects, so shadow rays are traced.
    pub shadows: bool,
    /// Some object has a highlight (specular > 0) and there are lights.
    pub specular: bool,
}

impl Features {
    pub fn of(scene: &Scene, settings: &RenderSettings) -> Features {
        let used = scene
            .spheres
            .iter()
            .map(|s| s.material)
            .chain(scene.triangles.iter().map(|t| t.material))
            .map(|m| scene.materials[m]);
        let secondary = settings.depth > 0;
        let lit = !scene.lights.is_empty();
        let mut features = Features {
            shadows: lit && scene.object_count() > 0,
            ..Features::default()
        };
        for m in used {
            features.reflection |= secondary && m.reflected_weight() > 0.0;
            features.refraction |= secondary && m.refracted_weight() > 0.0;
            features.specular |= lit && m.specular > 0;
        }
        features
    }

    /// The names of the effects called for, for messages.
    pub fn names(&self) -> Vec<&'static str> {
        [
            (self.reflection, "reflection"),
            (self.refraction, "refraction"),
            (self.shadows, "shadows"),
            (self.specular, "specular"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect()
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
