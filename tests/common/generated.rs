//! Scenes the tests make: random scenes full of ties and transparent crossings, and a
//! stack of glass panes with more crossings than the kernels sort.

use glam::DVec3;
use rand::{Rng, SeedableRng};

use paprsek::scene::{Camera, Light, Material, Scene, Screen};

/// A scene of `spheres` spheres and `triangles` triangles scattered in a box in front of
/// the camera, a fifth of them exact copies of another (equal t, other object number), in
/// opaque, mirror and glass materials, with three lights.
pub fn random_scene(seed: u64, spheres: usize, triangles: usize) -> Scene {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let point = |rng: &mut rand_chacha::ChaCha8Rng| {
        DVec3::new(
            rng.random_range(-4.0..4.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-8.0..0.0),
        )
    };
    let materials = vec![
        Material {
            shininess: 20,
            specular: 40,
            reflection: 0.0,
            refraction: 1.0,
            transparency: 0.0,
        },
        Material {
            shininess: 50,
            specular: 80,
            reflection: 0.6,
            refraction: 1.0,
            transparency: 0.0,
        },
        Material {
            shininess: 10,
            specular: 30,
            reflection: 0.1,
            refraction: 1.4,
            transparency: 0.8,
        },
        Material {
            shininess: 0,
            specular: 0,
            reflection: 0.0,
            refraction: 1.0,
            transparency: 0.5,
        },
    ];
    let mut scene = Scene {
        camera: Camera {
            position: DVec3::new(0.0, 0.0, 6.0),
            direction: DVec3::new(0.0, 0.0, -1.0),
            up: DVec3::Y,
            right: DVec3::X,
            zoom: 40.0,
        },
        screen: Some(Screen {
            width: 64,
            height: 48,
            depth: 4,
        }),
        lights: vec![
            Light {
                position: DVec3::new(5.0, 6.0, 4.0),
                color: DVec3::new(0.8, 0.8, 0.8),
            },
            Light {
                position: DVec3::new(-6.0, 2.0, 1.0),
                color: DVec3::new(0.4, 0.3, 0.5),
            },
            // Inside the cloud: shadow rays cross objects on both sides.
            Light {
                position: DVec3::new(0.0, 0.0, -4.0),
                color: DVec3::new(0.3, 0.3, 0.3),
            },
        ],
        spheres: Vec::new(),
        triangles: Vec::new(),
        materials,
        meshes: Vec::new(),
    };
    for _ in 0..spheres {
        let s = if !scene.spheres.is_empty() && rng.random_bool(0.2) {
            scene.spheres[rng.random_range(0..scene.spheres.len())]
        } else {
            super::sphere(
                point(&mut rng),
                rng.random_range(0.05..1.0),
                DVec3::new(rng.random(), rng.random(), rng.random()),
                rng.random_range(0..4),
            )
        };
        scene.spheres.push(s);
    }
    for _ in 0..triangles {
        let t = if !scene.triangles.is_empty() && rng.random_bool(0.2) {
            scene.triangles[rng.random_range(0..scene.triangles.len())]
        } else {
            let a = point(&mut rng);
            let e = |rng: &mut rand_chacha::ChaCha8Rng| {
                DVec3::new(
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                )
            };
            super::triangle(
                a,
                a + e(&mut rng),
                a + e(&mut rng),
                DVec3::new(rng.random(), rng.random(), rng.random()),
                rng.random_range(0..4),
            )
        };
        scene.triangles.push(t);
    }
    scene
}

/// A glass stack: twelve transparent panes between a floor and the light, more crossings
/// than the GPU sorts (MAX_SORTED_CROSSINGS); the CPU still matches bit for bit.
pub fn glass_stack() -> Scene {
    let mut scene = random_scene(99, 1, 0);
    scene.spheres[0] = super::sphere(DVec3::new(0.0, -2.0, -4.0), 1.0, DVec3::ONE, 0);
    scene.lights = vec![Light {
        position: DVec3::new(0.3, 8.0, -4.0),
        color: DVec3::ONE,
    }];
    for k in 0..12 {
        let y = -0.5 + 0.5 * f64::from(k);
        let (a, b, c, d) = (
            DVec3::new(-5.0, y, 0.0),
            DVec3::new(5.0, y, 0.0),
            DVec3::new(5.0, y, -9.0),
            DVec3::new(-5.0, y, -9.0),
        );
        let glass = 3;
        scene
            .triangles
            .push(super::triangle(a, b, c, DVec3::splat(0.9), glass));
        scene
            .triangles
            .push(super::triangle(a, c, d, DVec3::splat(0.9), glass));
    }
    scene
}
