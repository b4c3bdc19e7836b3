//! Whatever legal scene comes in, a render gives a finite image and no validation error:
//! random scenes with extreme but legal values (radii from 1e-30 to 1e30, coordinates as
//! far as the format allows, coincident objects, lights inside objects, zero colours,
//! depth up to 64), rendered small on the f64 CPU reference (both numerical methods, the
//! tree and brute force) and on the GPU (every schedule that takes the depth, both
//! precisions where the device has float64).

mod common;

use glam::DVec3;
use proptest::prelude::*;

use paprsek::bvh::Accel;
use paprsek::gpu::Precision;
use paprsek::image::is_non_finite_bits;
use paprsek::scene::{
    parse_str, write_scene, Camera, IntersectMethod, Light, Material, Numerics, OffsetMethod,
    Scene, Sphere, Triangle,
};
use paprsek::trace::CpuReference;
use paprsek::{Image, RenderSettings, Renderer};

/// 10^e for e uniform in [lo, hi]: every scale from the tiny to the huge equally often.
fn magnitude(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..=hi).prop_map(|e: f64| 10f64.powf(e).clamp(1e-30, 1e30))
}

fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        2 => (magnitude(-30.0, 30.0), any::<bool>()).prop_map(|(m, neg)| if neg { -m } else { m }),
        1 => Just(0.0),
    ]
}

fn point() -> impl Strategy<Value = DVec3> {
    (coordinate(), coordinate(), coordinate()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// Colours from black to white, black often.
fn color() -> impl Strategy<Value = DVec3> {
    prop_oneof![
        1 => Just(DVec3::ZERO),
        3 => (0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64).prop_map(|(r, g, b)| DVec3::new(r, g, b)),
    ]
}

fn material() -> impl Strategy<Value = Material> {
    (
        prop_oneof![Just(0u32), 1..=100_000u32],
        0..=100u32,
        prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64],
        prop_oneof![Just(1.0), magnitude(-3.0, 1.0)],
        prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64],
    )
        .prop_map(
            |(shininess, specular, reflection, refraction, transparency)| Material {
                shininess,
                specular,
                reflection,
                refraction,
                transparency,
            },
        )
}

/// What goes into a scene beyond its objects' own values.
#[derive(Debug, Clone)]
struct Twists {
    /// Every object twice, at the very same place.
    coincident: bool,
    /// The first light at the first sphere's centre.
    light_inside: bool,
    depth: u32,
}

prop_compose! {
    fn scene()(materials in prop::collection::vec(material(), 1..4))(
        eye in prop_oneof![Just(DVec3::new(0.0, 0.0, 10.0)), point()],
        ahead in (-1.0..1.0f64, -1.0..1.0f64, 0.1..1.0f64),
        zoom in magnitude(-2.0, 4.0),
        lights in prop::collection::vec((point(), color()), 0..3),
        spheres in prop::collection::vec((point(), magnitude(-30.0, 30.0), color(), 0..materials.len()), 0..4),
        triangles in prop::collection::vec((point(), point(), point(), color(), 0..materials.len()), 0..4),
        twists in (any::<bool>(), any::<bool>(), prop_oneof![Just(0u32), Just(1), Just(3), Just(64)])
            .prop_map(|(coincident, light_inside, depth)| Twists { coincident, light_inside, depth }),
        materials in Just(materials),
    ) -> (Scene, u32) {
        // The camera looks from the eye back towards the origin, roughly.
        let direction = -DVec3::new(ahead.0, ahead.1, ahead.2).normalize();
        let right = direction.cross(DVec3::Y).try_normalize().unwrap_or(DVec3::X);
        let up = right.cross(direction);
        let mut scene = Scene {
            camera: Camera { position: eye, direction, up, right, zoom },
            screen: None,
            lights: lights.into_iter().map(|(position, color)| Light { position, color }).collect(),
            spheres: spheres.into_iter().map(|(center, radius, color, material)| Sphere { center, radius, color, material }).collect(),
            triangles: triangles.into_iter().map(|(a, b, c, color, material)| Triangle { vertices: [a, b, c], color, material, normals: None }).collect(),
            materials,
            meshes: Vec::new(),
        };
        if twists.coincident {
            scene.spheres.extend(scene.spheres.clone());
            scene.triangles.extend(scene.triangles.clone());
        }
        if twists.light_inside {
            if let (Some(light), Some(sphere)) = (scene.lights.first_mut(), scene.spheres.first()) {
                light.position = sphere.center;
            }
        }
        (scene, twists.depth)
    }
}

/// The scene as the parser would give it: a generated scene the format refuses is a
/// mistake of the generator, and fails the test.
fn legal(scene: &Scene) -> Result<Scene, TestCaseError> {
    parse_str(&write_scene(scene), "generated.txt")
        .map(|p| p.scene)
        .map_err(|e| TestCaseError::fail(format!("the generator made an illegal scene: {e}")))
}

fn assert_finite(image: &Image, what: &str) -> Result<(), TestCaseError> {
    let bad = image
        .pixels
        .iter()
        .flatten()
        .filter(|&&v| is_non_finite_bits(v))
        .count();
    prop_assert!(bad == 0, "{}: {} NaN or infinite values", what, bad);
    Ok(())
}

const SIZE: RenderSettings = RenderSettings {
    width: 6,
    height: 4,
    depth: 0,
};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    #[test]
    fn the_cpu_reference_always_gives_a_finite_image((scene, depth) in scene()) {
        let scene = legal(&scene)?;
        let settings = RenderSettings { depth, ..SIZE };
        for intersect in [IntersectMethod::Robust, IntersectMethod::Thesis] {
            for offset in [OffsetMethod::Robust, OffsetMethod::Thesis] {
                for accel in [Accel::Bvh, Accel::None] {
                    let reference = CpuReference {
                        numerics: Numerics { intersect, offset },
                        accel,
                        ..CpuReference::default()
                    };
                    let (image, _) = paprsek::trace::render_with(&scene, &settings, reference, &|| {});
                    assert_finite(&image, &format!("{intersect:?}/{offset:?}/{accel:?}"))?;
                }
            }
        }
    }
}

// One test per schedule, so that the harness runs two side by side: most of each is
// making pipelines, which one thread does (`common::one_test_per_schedule`).
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_megakernel_always_gives_a_finite_image_and_no_validation_error() {
    gpu_always_gives_a_finite_image("megakernel");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_wavefront_always_gives_a_finite_image_and_no_validation_error() {
    gpu_always_gives_a_finite_image("wavefront");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_thesis_schedule_always_gives_a_finite_image_and_no_validation_error() {
    gpu_always_gives_a_finite_image("thesis");
}

#[test]
fn every_schedule_has_its_finite_image_test() {
    common::one_test_per_schedule(&["megakernel", "wavefront", "thesis"]);
}

/// Random scenes under `schedule` at both precisions: finite pixels, no validation error.
fn gpu_always_gives_a_finite_image(schedule: &str) {
    // One renderer for every case: its pipelines are made once per variant, not per case
    // (on lavapipe a variant takes a second or so the first time it is met).
    let renderer = std::cell::RefCell::new(common::renderer().with_schedule(schedule).unwrap());
    let float64 = renderer.borrow().device().features.float64;
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(24));
    let result = runner.run(&scene(), |(scene, depth)| {
        let scene = legal(&scene)?;
        let settings = RenderSettings { depth, ..SIZE };
        let mut renderer = renderer.borrow_mut();
        let mut precisions = vec![Precision::F32];
        if float64 {
            precisions.push(Precision::F64);
        }
        // The thesis schedule takes depths up to its limit only.
        if schedule == "thesis" && depth > paprsek::gpu::thesis::MAX_THESIS_DEPTH {
            return Ok(());
        }
        for &precision in &precisions {
            renderer.options_mut().precision = precision;
            let rendered = renderer
                .render(&scene, &settings)
                .map_err(|e| TestCaseError::fail(format!("{schedule}/{precision}: {e}")))?;
            assert_finite(&rendered.image, &format!("{schedule}/{precision}"))?;
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// The first finding: a mirror ray that hit a sphere of radius 1.2e-19 on its very
/// centre, from inside a sphere of radius 1.2e24 (the thesis's offsets), got a NaN normal.
const SPHERE_BELOW_PRECISION: &str = "scene file version 1.0
Number of lights: 1
Number of objects: 2
Number of materials: 1
<Camera>
  position: 0, 0, 10
  direction: -0.386051771290648, -0.9146271318003873, -0.12008846596551298
  up direction: -0.8733485210091216, 0.4042984167352093, -0.2716710346661623
  right direction: 0.29702927588797257, 0, -0.9548683727433153
  zoom: 1
<end>
<Material>
  shininess: 12827
  specular: 51
  reflection: 1
  refraction: 1
  transparency: 0
<end>
<Light>
  position: 0, 0, 0
  color: 0, 0, 0
<end>
<Sphere>
  position: 0, 0, 0
  radius: 1157395040871767600000000
  color: 0, 0, 0
  material: 1
<next>
  position: 0, 0, 7.415521874515818
  radius: 0.00000000000000000012434971800692216
  color: 0, 0, 0
  material: 1
<end>
";

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_sphere_below_the_precision_of_its_centre_renders_finite() {
    let scene = parse_str(SPHERE_BELOW_PRECISION, "finding-1.txt")
        .unwrap()
        .scene;
    let settings = RenderSettings { depth: 1, ..SIZE };
    let thesis_offsets = CpuReference {
        numerics: Numerics {
            intersect: IntersectMethod::Robust,
            offset: OffsetMethod::Thesis,
        },
        ..CpuReference::default()
    };
    let (image, _) = paprsek::trace::render_with(&scene, &settings, thesis_offsets, &|| {});
    assert_finite(&image, "cpu").unwrap();
    let mut gpu = common::renderer().with_numerics(thesis_offsets.numerics);
    for schedule in ["megakernel", "wavefront", "thesis"] {
        gpu.set_schedule(schedule).unwrap();
        let rendered = gpu.render(&scene, &settings).unwrap();
        assert_finite(&rendered.image, schedule).unwrap();
    }
}
