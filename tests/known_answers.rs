//! Known answers worked out by hand from docs/shading.md: colour = local_weight (ambient +
//! diffuse) + specular + reflected + refracted, with ambient 0.1, black background, no
//! gamma. Every answer is checked on the CPU reference (`cpu_*`) and on the GPU
//! (`gpu_*`, on the test device with validation on), through the one `Renderer` interface.

mod common;

use common::{sphere, triangle};

use std::cell::RefCell;

use glam::DVec3;

use paprsek::scene::{Camera, Light, Material, RenderSettings, Scene, Screen};
use paprsek::trace::CpuReference;
use paprsek::{Image, Renderer};

/// A renderer and how close its answers must come: the CPU reference computes in f64 and
/// stores f32 (so 1e-6); the GPU computes in f32, where a few roundings of values near 1
/// add up to some 1e-6 (so 1e-5).
struct Checker {
    renderer: RefCell<Box<dyn Renderer>>,
    tolerance: f64,
}

impl Checker {
    fn cpu() -> Checker {
        Checker {
            renderer: RefCell::new(Box::new(CpuReference::default())),
            tolerance: 1e-6,
        }
    }

    fn gpu() -> Checker {
        Checker {
            renderer: RefCell::new(Box::new(common::renderer())),
            tolerance: 1e-5,
        }
    }

    fn render(&self, scene: &Scene, settings: &RenderSettings) -> Image {
        self.renderer
            .borrow_mut()
            .render(scene, settings)
            .unwrap()
            .image
    }

    /// The 1x1 image's pixel: the ray straight along the camera direction.
    fn centre_pixel(&self, scene: &Scene, depth: u32) -> DVec3 {
        let image = self.render(
            scene,
            &RenderSettings {
                width: 1,
                height: 1,
                depth,
            },
        );
        let [r, g, b] = image.pixel(0, 0);
        DVec3::new(r.into(), g.into(), b.into())
    }

    #[track_caller]
    fn assert_close(&self, got: DVec3, want: DVec3) {
        assert!(
            (got - want).abs().max_element() < self.tolerance,
            "{}: got {got}, want {want}",
            self.renderer.borrow().describe()
        );
    }
}

/// Each known answer as a CPU test and a GPU test.
macro_rules! on_both {
    ($($name:ident),* $(,)?) => {
        mod cpu {
            $(#[test]
            fn $name() {
                super::$name(&super::Checker::cpu());
            })*
        }
        mod gpu {
            $(#[test]
            #[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
            fn $name() {
                super::$name(&super::Checker::gpu());
            })*
        }
    };
}

on_both!(
    sphere_lit_head_on,
    a_point_in_shadow_gets_ambient_only,
    a_mirror_shows_what_is_behind_the_camera,
    a_ray_through_a_glass_slab_lands_where_snell_says,
    the_depth_limit_cuts_a_chain_of_mirrors,
    total_internal_reflection_inside_a_glass_sphere_stays_finite,
);

const MATTE: Material = Material {
    shininess: 1,
    specular: 0,
    reflection: 0.0,
    refraction: 1.0,
    transparency: 0.0,
};

fn camera(position: DVec3, direction: DVec3, up: DVec3) -> Camera {
    Camera {
        position,
        direction,
        up,
        right: direction.cross(up),
        zoom: 100.0,
    }
}

fn scene(camera: Camera, materials: Vec<Material>) -> Scene {
    Scene {
        camera,
        screen: Some(Screen {
            width: 1,
            height: 1,
            depth: 0,
        }),
        lights: Vec::new(),
        spheres: Vec::new(),
        triangles: Vec::new(),
        materials,
        meshes: Vec::new(),
    }
}

fn light(position: DVec3, color: DVec3) -> Light {
    Light { position, color }
}

fn sphere_lit_head_on(k: &Checker) {
    let color = DVec3::new(0.8, 0.4, 0.2);
    let shiny = Material {
        shininess: 10,
        specular: 50,
        ..MATTE
    };
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z, DVec3::Y),
        vec![MATTE, shiny],
    );
    s.spheres.push(sphere(DVec3::ZERO, 1.0, color, 0));
    s.lights.push(light(DVec3::new(0.0, 0.0, 10.0), DVec3::ONE));
    // N.L = 1: ambient 0.1 C + diffuse C.
    k.assert_close(k.centre_pixel(&s, 0), 1.1 * color);

    // A coloured light tints the diffuse term only; ambient stays the object's colour.
    s.lights[0].color = DVec3::new(0.5, 1.0, 0.25);
    k.assert_close(
        k.centre_pixel(&s, 0),
        0.1 * color + color * DVec3::new(0.5, 1.0, 0.25),
    );

    // The highlight: R = L, (R.L)^10 = 1, weight 50/100, light colour.
    s.lights[0].color = DVec3::ONE;
    s.spheres[0].material = 1;
    k.assert_close(k.centre_pixel(&s, 0), 1.1 * color + DVec3::splat(0.5));
}

/// A floor point seen from above, lit from (4, 4, 0) across an occluder at (2, 2, 0).
fn shadow_scene(occluder: Option<Material>) -> Scene {
    let mut s = scene(
        camera(DVec3::new(0.0, 10.0, 0.0), -DVec3::Y, -DVec3::Z),
        vec![MATTE],
    );
    s.triangles.push(triangle(
        DVec3::new(-100.0, 0.0, 100.0),
        DVec3::new(100.0, 0.0, 100.0),
        DVec3::new(0.0, 0.0, -100.0),
        DVec3::new(0.6, 0.7, 0.8),
        0,
    ));
    s.lights.push(light(DVec3::new(4.0, 4.0, 0.0), DVec3::ONE));
    if let Some(m) = occluder {
        s.materials.push(m);
        s.spheres
            .push(sphere(DVec3::new(2.0, 2.0, 0.0), 0.5, DVec3::ONE, 1));
    }
    s
}

fn a_point_in_shadow_gets_ambient_only(k: &Checker) {
    let floor = DVec3::new(0.6, 0.7, 0.8);
    let cosine = 4.0 / 32f64.sqrt();
    k.assert_close(
        k.centre_pixel(&shadow_scene(None), 0),
        floor * (0.1 + cosine),
    );
    k.assert_close(k.centre_pixel(&shadow_scene(Some(MATTE)), 0), floor * 0.1);
    // A half-transparent occluder is crossed twice and keeps 0.5 * 0.5 of the light.
    let veil = Material {
        transparency: 0.5,
        ..MATTE
    };
    k.assert_close(
        k.centre_pixel(&shadow_scene(Some(veil)), 0),
        floor * (0.1 + 0.25 * cosine),
    );
}

fn a_mirror_shows_what_is_behind_the_camera(k: &Checker) {
    let mirror = Material {
        reflection: 1.0,
        ..MATTE
    };
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z, DVec3::Y),
        vec![MATTE, mirror],
    );
    s.triangles.push(triangle(
        DVec3::new(-50.0, -40.0, 0.0),
        DVec3::new(50.0, -40.0, 0.0),
        DVec3::new(0.0, 60.0, 0.0),
        DVec3::splat(0.9),
        1,
    ));
    let behind = DVec3::new(0.2, 0.9, 0.3);
    s.spheres
        .push(sphere(DVec3::new(0.0, 0.0, 20.0), 5.0, behind, 0));
    s.lights.push(light(DVec3::new(0.0, 0.0, 5.0), DVec3::ONE));
    // Depth 0: a perfect mirror has no colour of its own.
    k.assert_close(k.centre_pixel(&s, 0), DVec3::ZERO);
    // Depth 1: the reflected ray meets the sphere head-on, lit head-on (ambient + diffuse).
    k.assert_close(k.centre_pixel(&s, 1), 1.1 * behind);
    k.assert_close(k.centre_pixel(&s, 5), 1.1 * behind);
}

fn a_ray_through_a_glass_slab_lands_where_snell_says(k: &Checker) {
    let glass = Material {
        transparency: 1.0,
        refraction: 1.5,
        ..MATTE
    };
    let incidence = 30f64.to_radians();
    let direction = DVec3::new(incidence.sin(), 0.0, -incidence.cos());
    let mut s = scene(
        camera(-10.0 * direction, direction, DVec3::Y),
        vec![MATTE, glass],
    );
    let clear = DVec3::ONE;
    // Top face z = 0 (normal +z), bottom face z = -1 (normal -z): outward normals.
    s.triangles.push(triangle(
        DVec3::new(-50.0, -50.0, 0.0),
        DVec3::new(50.0, -50.0, 0.0),
        DVec3::new(0.0, 50.0, 0.0),
        clear,
        1,
    ));
    s.triangles.push(triangle(
        DVec3::new(-50.0, -50.0, -1.0),
        DVec3::new(0.0, 50.0, -1.0),
        DVec3::new(50.0, -50.0, -1.0),
        clear,
        1,
    ));
    // A blue floor at z = -3 and, where Snell's law sends the ray, a small red target.
    s.triangles.push(triangle(
        DVec3::new(-50.0, -50.0, -3.0),
        DVec3::new(50.0, -50.0, -3.0),
        DVec3::new(0.0, 50.0, -3.0),
        DVec3::new(0.0, 0.0, 1.0),
        0,
    ));
    let sin_inside = incidence.sin() / 1.5;
    let shift_inside = sin_inside / (1.0 - sin_inside * sin_inside).sqrt();
    let landing = shift_inside + 2.0 * incidence.tan();
    let unrefracted = 3.0 * incidence.tan();
    assert!(
        unrefracted - landing > 0.2,
        "the target must tell the two apart"
    );
    let red = DVec3::new(1.0, 0.0, 0.0);
    s.spheres
        .push(sphere(DVec3::new(landing, 0.0, -3.0), 0.02, red, 0));
    // No lights: what arrives is the target's ambient colour through two clear surfaces.
    k.assert_close(k.centre_pixel(&s, 2), 0.1 * red);
    // Depth 1 stops inside the slab, and a clear surface has no colour of its own.
    k.assert_close(k.centre_pixel(&s, 1), DVec3::ZERO);
    // Without refraction (index 1) the ray goes straight on, to the blue floor.
    s.materials[1].refraction = 1.0;
    k.assert_close(k.centre_pixel(&s, 2), DVec3::new(0.0, 0.0, 0.1));
}

fn the_depth_limit_cuts_a_chain_of_mirrors(k: &Checker) {
    let half_mirror = Material {
        reflection: 0.5,
        ..MATTE
    };
    let color = DVec3::new(0.4, 0.6, 0.8);
    let mut s = scene(camera(DVec3::ZERO, -DVec3::Z, DVec3::Y), vec![half_mirror]);
    // Two facing mirrors at z = -5 and z = +5; each bounce adds half the previous share.
    s.triangles.push(triangle(
        DVec3::new(-50.0, -40.0, -5.0),
        DVec3::new(50.0, -40.0, -5.0),
        DVec3::new(0.0, 60.0, -5.0),
        color,
        0,
    ));
    s.triangles.push(triangle(
        DVec3::new(-50.0, -40.0, 5.0),
        DVec3::new(0.0, 60.0, 5.0),
        DVec3::new(50.0, -40.0, 5.0),
        color,
        0,
    ));
    for depth in 0..=8 {
        // Every hit shows local_weight 0.5 times ambient 0.1 times its colour.
        let want = 0.05 * color * (2.0 - 0.5f64.powi(depth as i32));
        k.assert_close(k.centre_pixel(&s, depth), want);
    }
}

fn total_internal_reflection_inside_a_glass_sphere_stays_finite(k: &Checker) {
    let glass = Material {
        transparency: 1.0,
        refraction: 1.5,
        reflection: 0.1,
        ..MATTE
    };
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z, DVec3::Y),
        vec![glass],
    );
    s.screen = Some(Screen {
        width: 33,
        height: 33,
        depth: 8,
    });
    s.camera.zoom = 10.0;
    s.spheres.push(sphere(DVec3::ZERO, 1.0, DVec3::ONE, 0));
    s.lights.push(light(DVec3::new(3.0, 3.0, 3.0), DVec3::ONE));
    let image = k.render(&s, &s.settings());
    assert_eq!(image.non_finite_count(), 0);
}
