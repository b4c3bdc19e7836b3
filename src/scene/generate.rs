//! Deterministic scenes for the thesis's measurement series (Tables 6.2, 6.3, Figure 6.3):
//! a floor and a grid of spheres and upright triangles under a ring of lights. The same
//! options and seed give the same scene on every machine (ChaCha8 is value-stable).

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::{Camera, Light, Material, Scene, Screen, Sphere, Triangle};
use super::settings::RenderSettings;
use crate::{Error, Result};

/// Most objects a generated scene may have.
pub const MAX_OBJECTS: u32 = 1_000_000;
/// Most lights a generated scene may have.
pub const MAX_LIGHTS: u32 = 1_000;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GenerateOptions {
    /// Spheres plus triangles, the floor included.
    pub objects: u32,
    pub lights: u32,
    /// Only spheres (the floor is then a huge sphere), as the thesis's CPU comparison needs.
    pub spheres_only: bool,
    pub settings: RenderSettings,
    pub seed: u64,
}

// Material numbers (0-based) of the fixed palette below.
const MATTE: usize = 0;
const SHINY: usize = 1;
const MIRROR: usize = 2;
const GLASS: usize = 3;
const FLOOR: usize = 4;

fn palette() -> Vec<Material> {
    let m = |shininess, specular, reflection, refraction, transparency| Material {
        shininess,
        specular,
        reflection,
        refraction,
        transparency,
    };
    vec![
        m(8, 10, 0.0, 1.0, 0.0),
        m(60, 60, 0.15, 1.0, 0.0),
        m(200, 80, 0.85, 1.0, 0.0),
        m(120, 90, 0.08, 1.5, 0.9),
        m(20, 15, 0.3, 1.0, 0.0),
    ]
}

/// Rounds to 6 decimals, so that generated files stay readable.
fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn round3(v: DVec3) -> DVec3 {
    DVec3::new(round(v.x), round(v.y), round(v.z))
}

/// Generates the scene `options` describe.
pub fn generate(options: &GenerateOptions) -> Result<Scene> {
    options.settings.check()?;
    if options.objects > MAX_OBJECTS || options.lights > MAX_LIGHTS {
        return Err(Error::Invalid(format!(
            "at most {MAX_OBJECTS} objects and {MAX_LIGHTS} lights can be generated"
        )));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut scene = Scene {
        camera: Camera {
            position: DVec3::ZERO,
            direction: -DVec3::Z,
            up: DVec3::Y,
            right: DVec3::X,
            zoom: 1.0,
        },
        screen: Some(Screen {
            width: options.settings.width,
            height: options.settings.height,
            depth: options.settings.depth,
        }),
        lights: Vec::new(),
        spheres: Vec::new(),
        triangles: Vec::new(),
        materials: palette(),
        meshes: Vec::new(),
    };

    // The floor takes one sphere or two triangles of the object budget, when it allows.
    let floor_cost = if options.spheres_only { 1 } else { 2 };
    let with_floor = options.objects >= floor_cost;
    let items = if with_floor {
        options.objects - floor_cost
    } else {
        options.objects
    };
    let side = (f64::from(items.max(1))).sqrt().ceil() as u32;
    let half = f64::from(side) * SPACING / 2.0;
    let extent = half + SPACING;
    if with_floor {
        add_floor(&mut scene, extent, options.spheres_only);
    }
    for i in 0..items {
        let cell = DVec3::new(
            f64::from(i % side) * SPACING - half + SPACING / 2.0,
            0.0,
            f64::from(i / side) * SPACING - half + SPACING / 2.0,
        );
        add_item(&mut scene, &mut rng, cell, options.spheres_only);
    }
    add_lights(&mut scene, options.lights, extent);
    scene.camera = framing_camera(extent, options.settings.width);
    Ok(scene)
}

/// Distance between the cells of the objects' grid.
const SPACING: f64 = 3.0;

/// The floor under a grid reaching `extent` from its middle: a large sphere, or two
/// triangles.
fn add_floor(scene: &mut Scene, extent: f64, spheres_only: bool) {
    let floor_color = DVec3::new(0.75, 0.75, 0.7);
    if spheres_only {
        // Large enough to look flat, small enough for float32: with 1e4 the surface
        // is only known to ~1e-3 on the GPU, and shadow rays start inside it (acne).
        let radius = 1e3;
        scene.spheres.push(Sphere {
            center: DVec3::new(0.0, -radius, 0.0),
            radius,
            color: floor_color,
            material: FLOOR,
        });
    } else {
        let e = extent * 1.5;
        let corners = [
            DVec3::new(-e, 0.0, -e),
            DVec3::new(-e, 0.0, e),
            DVec3::new(e, 0.0, e),
            DVec3::new(e, 0.0, -e),
        ];
        for vertices in [
            [corners[0], corners[1], corners[2]],
            [corners[0], corners[2], corners[3]],
        ] {
            scene.triangles.push(Triangle {
                vertices,
                color: floor_color,
                material: FLOOR,
                normals: None,
            });
        }
    }
}

/// A random object standing in `cell`: a sphere, or an upright triangle.
fn add_item(scene: &mut Scene, rng: &mut ChaCha8Rng, cell: DVec3, spheres_only: bool) {
    let jitter = DVec3::new(
        rng.random_range(-0.4..0.4),
        0.0,
        rng.random_range(-0.4..0.4),
    );
    let color = round3(DVec3::new(
        rng.random_range(0.15..0.95),
        rng.random_range(0.15..0.95),
        rng.random_range(0.15..0.95),
    ));
    let material = [MATTE, MATTE, SHINY, SHINY, MIRROR, GLASS][rng.random_range(0..6)];
    let as_sphere = spheres_only || rng.random_bool(0.5);
    let base = cell + jitter;
    if as_sphere {
        let radius = round(rng.random_range(0.5..1.1));
        scene.spheres.push(Sphere {
            center: round3(base + DVec3::Y * radius),
            radius,
            color,
            material,
        });
    } else {
        // An upright triangle turned by a random angle about the vertical.
        let angle: f64 = rng.random_range(0.0..std::f64::consts::PI);
        let along = DVec3::new(angle.cos(), 0.0, angle.sin()) * 0.9;
        let height = rng.random_range(1.2..2.2);
        scene.triangles.push(Triangle {
            vertices: [
                round3(base - along),
                round3(base + along),
                round3(base + DVec3::Y * height),
            ],
            color,
            material,
            normals: None,
        });
    }
}

/// `count` lights in a ring above a grid reaching `extent`.
fn add_lights(scene: &mut Scene, count: u32, extent: f64) {
    let lights = count.max(1);
    for j in 0..count {
        let angle = std::f64::consts::TAU * f64::from(j) / f64::from(lights) + 0.6;
        scene.lights.push(Light {
            position: round3(DVec3::new(
                angle.cos() * extent,
                extent * 0.9 + 2.0,
                angle.sin() * extent,
            )),
            color: DVec3::splat(round(1.0 / f64::from(lights).sqrt())),
        });
    }
}

/// A camera that looks at a grid reaching `extent` from the front and above, framing it
/// horizontally in an image `width` pixels wide.
fn framing_camera(extent: f64, width: u32) -> Camera {
    // Look at the grid's middle from the front and above, framing it horizontally.
    let position = DVec3::new(0.0, extent * 0.7, extent * 1.4);
    let direction = (DVec3::new(0.0, 0.5, 0.0) - position).normalize();
    let up = (DVec3::Y - DVec3::Y.dot(direction) * direction).normalize();
    let right = direction.cross(up);
    let distance = position.length();
    Camera {
        position: round3(position),
        direction: round3(direction),
        up: round3(up),
        right: round3(right),
        zoom: round(f64::from(width) / 2.0 * distance / (extent * 0.85)),
    }
}
