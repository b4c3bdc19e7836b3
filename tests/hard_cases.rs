//! The hard-case catalogue (docs/NUMERICS.md, after ../shared/research/numerics.md): scenes
//! where float32 ray tracing is known to go wrong, each with its own measurable criterion.
//! The robust methods must pass on the CPU reference (f64) and on the GPU (f32, the test
//! device with validation on), on linear float images; every GPU image is checked for NaN
//! and Inf by bit pattern. Where the thesis's methods fail a case, the test says by how much
//! (run with `--nocapture`), so that docs/NUMERICS.md can record it.

mod common;

use common::{sphere, triangle};

use glam::DVec3;

use paprsek::compare::compare_floats;
use paprsek::gpu::GpuRenderer;
use paprsek::scene::{Camera, Light, Material, Numerics, Scene, Screen, Triangle};
use paprsek::{trace, Image};

const MATTE: Material = Material {
    shininess: 1,
    specular: 0,
    reflection: 0.0,
    refraction: 1.0,
    transparency: 0.0,
};

const GLASS: Material = Material {
    transparency: 1.0,
    refraction: 1.5,
    ..MATTE
};

const ROBUST: Numerics = Numerics {
    intersect: paprsek::scene::IntersectMethod::Robust,
    offset: paprsek::scene::OffsetMethod::Robust,
};
const THESIS: Numerics = Numerics::THESIS;

/// A camera at `position` looking along `direction`, with the horizontal field of view
/// that `zoom` gives at `width` pixels.
fn camera(position: DVec3, direction: DVec3, up: DVec3, zoom: f64) -> Camera {
    let direction = direction.normalize();
    let right = direction.cross(up).normalize();
    Camera {
        position,
        direction,
        up: right.cross(direction),
        right,
        zoom,
    }
}

fn scene(camera: Camera, size: u32, depth: u32, materials: Vec<Material>) -> Scene {
    Scene {
        camera,
        screen: Some(Screen {
            width: size,
            height: size,
            depth,
        }),
        lights: Vec::new(),
        spheres: Vec::new(),
        triangles: Vec::new(),
        materials,
        meshes: Vec::new(),
    }
}

fn light(position: DVec3) -> Light {
    Light {
        position,
        color: DVec3::ONE,
    }
}

/// Keeps `scenes/hard/NAME.txt` in step with the scene a case builds, so that a person can
/// render and look at it: `PAPRSEK_BLESS=1` writes it, otherwise the file must be exactly
/// what the writer makes of the scene, and must read back as the same scene.
fn record(name: &str, scene: &Scene) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/hard")
        .join(format!("{name}.txt"));
    let text = format!(
        "# Hard case {name} of docs/NUMERICS.md, written by tests/hard_cases.rs\n# (PAPRSEK_BLESS=1 cargo test --release --test hard_cases rewrites it).\n{}",
        paprsek::scene::write_scene(scene)
    );
    if std::env::var("PAPRSEK_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; bless with PAPRSEK_BLESS=1 cargo test --release --test hard_cases",
            path.display()
        )
    });
    assert_eq!(stored, text, "{} is not the case's scene", path.display());
    let parsed = paprsek::scene::parse_str(&stored, name).unwrap().scene;
    assert_eq!(
        &parsed,
        scene,
        "{} reads back as another scene",
        path.display()
    );
}

/// Both renderers with both sets of methods.
struct Renderers {
    gpu: [GpuRenderer; 2],
}

impl Renderers {
    fn new() -> Renderers {
        Renderers {
            gpu: [
                common::renderer().with_numerics(ROBUST),
                common::renderer().with_numerics(THESIS),
            ],
        }
    }

    fn cpu(scene: &Scene, numerics: Numerics) -> Image {
        let reference = trace::CpuReference {
            numerics,
            ..Default::default()
        };
        trace::render_with(scene, &scene.settings(), reference, &|| {}).0
    }

    /// The GPU image, checked for NaN and Inf by bit pattern.
    fn gpu(&mut self, scene: &Scene, numerics: Numerics) -> Image {
        let gpu = &mut self.gpu[usize::from(numerics == THESIS)];
        let (image, _) = gpu.render_profiled(scene, &scene.settings()).unwrap();
        assert_eq!(image.non_finite_count(), 0, "NaN or Inf in a GPU image");
        image
    }

    /// The four images: (CPU robust, GPU robust, CPU thesis, GPU thesis).
    fn all(&mut self, scene: &Scene) -> [Image; 4] {
        [
            Renderers::cpu(scene, ROBUST),
            self.gpu(scene, ROBUST),
            Renderers::cpu(scene, THESIS),
            self.gpu(scene, THESIS),
        ]
    }
}

/// Pixels where `a` and `b` disagree on hit (non-black) against miss (black).
fn hit_mismatches(a: &Image, b: &Image) -> usize {
    let hit = |p: &[f32; 3]| p.iter().any(|&v| v != 0.0);
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(x, y)| hit(x) != hit(y))
        .count()
}

/// Pixels of `image` that are black (a miss, where the case says every ray hits).
fn misses(image: &Image) -> usize {
    image
        .pixels
        .iter()
        .filter(|p| p.iter().all(|&v| v == 0.0))
        .count()
}

/// Share of pixels outside the GPU tolerance of the test suite.
fn outside(reference: &Image, test: &Image) -> f64 {
    compare_floats(reference, test, common::GPU_TOLERANCE)
        .unwrap()
        .outlier_fraction()
}

/// Pixels of a white object that show the ambient light alone, 0.1: where the case makes
/// every visible point lit, those are points that shadowed themselves (acne).
fn ambient_only(image: &Image) -> usize {
    image
        .pixels
        .iter()
        .filter(|p| (p[0] - 0.1).abs() < 1e-6)
        .count()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_01_a_far_unit_sphere_is_hit_where_float64_hits_it() {
    let mut r = Renderers::new();
    for distance in [100.0, 200.0, 2000.0, 4100.0, 1e5] {
        // The sphere fills most of a 128-pixel view; ambient light only.
        let zoom = 64.0 * distance / 1.25;
        let mut s = scene(
            camera(DVec3::ZERO, -DVec3::Z, DVec3::Y, zoom),
            128,
            0,
            vec![MATTE],
        );
        s.spheres
            .push(sphere(DVec3::new(0.0, 0.0, -distance), 1.0, DVec3::ONE, 0));
        if distance == 1e5 {
            record("01-far-unit-sphere", &s);
        }
        let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
        let wrong = hit_mismatches(&cpu, &gpu);
        eprintln!(
            "case 1, d = {distance}: robust {wrong} of 16384 pixels hit/miss wrong; thesis {}",
            hit_mismatches(&cpu_thesis, &gpu_thesis)
        );
        // At most 0.01% of the pixels.
        assert!(wrong <= 1, "d = {distance}: {wrong} pixels");
        assert!(
            misses(&cpu) > 0 && misses(&cpu) < 16384 / 2,
            "the view frames it"
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_02_a_huge_ground_sphere_is_where_it_is() {
    let mut r = Renderers::new();
    // Radius 1e5, the camera 1 above its top, looking down 30 degrees; a light high above.
    let down = DVec3::new(0.0, -0.5, -(0.75f64).sqrt());
    let mut s = scene(
        camera(DVec3::new(0.0, 1.0, 0.0), down, DVec3::Y, 80.0),
        96,
        0,
        vec![MATTE],
    );
    s.spheres.push(sphere(
        DVec3::new(0.0, -1e5, 0.0),
        1e5,
        DVec3::splat(0.5),
        0,
    ));
    s.lights.push(light(DVec3::new(0.0, 1e4, 0.0)));
    record("02-huge-ground-sphere", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    let share = outside(&cpu, &gpu);
    eprintln!(
        "case 2: robust {:.4}% of pixels outside the tolerance; thesis {:.4}%",
        100.0 * share,
        100.0 * outside(&cpu_thesis, &gpu_thesis)
    );
    assert!(share <= common::MAX_OUTLIERS, "{share}");
    // The straight-down ray meets the top at distance 1: lit head on, ambient plus diffuse.
    let mut straight = s.clone();
    straight.camera = camera(DVec3::new(0.0, 1.0, 0.0), -DVec3::Y, DVec3::Z, 1.0);
    straight.screen = Some(Screen {
        width: 1,
        height: 1,
        depth: 0,
    });
    let want = 0.5 * (0.1 + 1.0);
    for image in [Renderers::cpu(&straight, ROBUST), r.gpu(&straight, ROBUST)] {
        assert!(
            (f64::from(image.pixels[0][0]) - want).abs() < 1e-5,
            "{:?}",
            image.pixels[0]
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_04_a_lit_sphere_has_no_acne_at_any_size_or_distance() {
    let mut r = Renderers::new();
    for radius in [0.01, 1.0, 100.0] {
        for offset in [0.0, 1e3, 1e5] {
            // Seen from 4 radii away with the light at the eye: every visible point is lit.
            let center = DVec3::splat(offset);
            let eye = center + DVec3::new(0.0, 0.0, 4.0 * radius);
            let mut s = scene(
                camera(eye, -DVec3::Z, DVec3::Y, 64.0 * 3.0),
                64,
                0,
                vec![MATTE],
            );
            s.spheres.push(sphere(center, radius, DVec3::ONE, 0));
            s.lights.push(light(eye));
            if radius == 100.0 && offset == 1e5 {
                record("04-sphere-acne", &s);
            }
            let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
            let sphere_pixels = 4096 - misses(&cpu);
            let counts = [&cpu, &gpu, &cpu_thesis, &gpu_thesis].map(ambient_only);
            eprintln!(
                "case 4, r = {radius}, at {offset}: shadowed of {sphere_pixels} visible \
                 pixels: robust CPU {} GPU {}, thesis CPU {} GPU {}",
                counts[0], counts[1], counts[2], counts[3]
            );
            assert_eq!((counts[0], counts[1]), (0, 0), "r = {radius} at {offset}");
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_05_a_grazing_light_on_a_huge_floor_casts_no_acne() {
    let mut r = Renderers::new();
    for offset in [0.0, 1e5] {
        // A floor of half-size 2e4 (two triangles), lit from 1 degree above the horizon.
        let o = DVec3::splat(offset);
        let h = 2e4;
        let mut s = scene(
            camera(
                o + DVec3::new(0.0, 5.0, 20.0),
                DVec3::new(0.0, -0.3, -1.0),
                DVec3::Y,
                60.0,
            ),
            96,
            0,
            vec![MATTE],
        );
        let corners = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, z)| o + DVec3::new(x, 0.0, z));
        s.triangles
            .push(triangle(corners[0], corners[3], corners[2], DVec3::ONE, 0));
        s.triangles
            .push(triangle(corners[0], corners[2], corners[1], DVec3::ONE, 0));
        let elevation = 1f64.to_radians();
        s.lights.push(light(
            o + 1e4 * DVec3::new(elevation.cos(), elevation.sin(), 0.0),
        ));
        if offset > 0.0 {
            record("05-grazing-light-floor", &s);
        }
        let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
        let floor = 96 * 96 - misses(&cpu);
        // Lit floor: ambient 0.1 plus sin(1 degree) = 0.017 of diffuse; acne shows 0.1.
        let acne = [&cpu, &gpu, &cpu_thesis, &gpu_thesis].map(ambient_only);
        eprintln!(
            "case 5, at {offset}: shadowed of {floor} floor pixels: robust CPU {} GPU {}, \
             thesis CPU {} GPU {}",
            acne[0], acne[1], acne[2], acne[3]
        );
        // Under 0.1% of the floor.
        assert!(
            acne[0] * 1000 <= floor && acne[1] * 1000 <= floor,
            "{acne:?}"
        );
    }
}

/// A closed, perturbed lat-long sphere of `n` x `n` quads (two triangles each) around the
/// origin, radius about 1.
fn sphere_mesh(n: usize) -> Vec<Triangle> {
    let point = |i: usize, j: usize| {
        let theta = std::f64::consts::PI * i as f64 / n as f64;
        let phi = 2.0 * std::f64::consts::PI * (j % n) as f64 / n as f64;
        // Deterministic bumps, the same for a vertex shared by neighbours.
        let bump = 1.0 + 0.05 * ((7 * i + 13 * (j % n)) % 11) as f64 / 11.0;
        let r = if i == 0 || i == n { 1.0 } else { bump };
        r * DVec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    };
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            );
            for [x, y, z] in [[a, b, c], [a, c, d]] {
                let t = triangle(x, y, z, DVec3::ONE, 0);
                if !t.is_degenerate() {
                    out.push(t);
                }
            }
        }
    }
    out
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_07_a_closed_mesh_has_no_cracks() {
    let mut r = Renderers::new();
    // From inside a closed mesh every ray hits it: a black pixel is a crack at an edge or a
    // vertex. 512 x 512 rays from the centre, a wide view, ambient light only.
    let mut s = scene(
        camera(
            DVec3::new(0.013, -0.007, 0.011),
            DVec3::new(0.3, 0.2, -1.0),
            DVec3::Y,
            200.0,
        ),
        512,
        0,
        vec![MATTE],
    );
    s.triangles = sphere_mesh(16);
    record("07-closed-mesh", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    let cracks = [&cpu, &gpu, &cpu_thesis, &gpu_thesis].map(misses);
    eprintln!(
        "case 7: rays through cracks of 262144: robust CPU {} GPU {}, thesis CPU {} GPU {}",
        cracks[0], cracks[1], cracks[2], cracks[3]
    );
    assert_eq!((cracks[0], cracks[1]), (0, 0));
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_08_the_ray_on_a_split_quads_diagonal_hits() {
    let mut r = Renderers::new();
    let direction = DVec3::new(0.30458447, 0.30458447, -0.9024725);
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 10.0), direction, DVec3::Y, 1.0),
        1,
        0,
        vec![MATTE],
    );
    let q = [(-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)]
        .map(|(x, y)| DVec3::new(x, y, 0.0));
    s.triangles.push(triangle(q[0], q[1], q[2], DVec3::ONE, 0));
    s.triangles.push(triangle(q[0], q[2], q[3], DVec3::ONE, 0));
    record("08-split-quad-diagonal", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    eprintln!(
        "case 8: hit by robust CPU {} GPU {}, thesis CPU {} GPU {}",
        misses(&cpu) == 0,
        misses(&gpu) == 0,
        misses(&cpu_thesis) == 0,
        misses(&gpu_thesis) == 0
    );
    assert_eq!((misses(&cpu), misses(&gpu)), (0, 0));
    // Where: (3.375, 3.375, 0) to 1e-6, on the CPU reference's robust test.
    let ray = paprsek::trace::optics::Ray {
        origin: DVec3::new(0.0, 0.0, 10.0),
        direction: direction.normalize(),
    };
    let halves = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
    let (t, weights) = halves
        .iter()
        .find_map(|tri| {
            trace::intersect::triangle_watertight(&ray, tri).map(|(t, w)| (t, (tri, w)))
        })
        .unwrap();
    let p = trace::intersect::triangle_point(weights.0, weights.1);
    assert!(
        (p - DVec3::new(3.375, 3.375, 0.0)).length() < 1e-6 && t > 0.0,
        "{p}"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_09_rays_in_a_triangles_plane_miss_without_nan() {
    let mut r = Renderers::new();
    // The camera in the plane y = 0 of a triangle, looking along it.
    let mut s = scene(
        camera(DVec3::new(-3.0, 0.0, 0.0), DVec3::X, DVec3::Y, 40.0),
        64,
        0,
        vec![MATTE],
    );
    s.triangles.push(triangle(
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::ONE,
        0,
    ));
    record("09-in-plane-rays", &s);
    let images = r.all(&s);
    for image in &images {
        assert_eq!(image.non_finite_count(), 0);
    }
    eprintln!(
        "case 9: pixels hit (of 4096): robust CPU {} GPU {}, thesis CPU {} GPU {}",
        4096 - misses(&images[0]),
        4096 - misses(&images[1]),
        4096 - misses(&images[2]),
        4096 - misses(&images[3])
    );
    assert_eq!((misses(&images[0]), misses(&images[1])), (4096, 4096));
}

/// Pixels that show the floor of case 19: green and nothing else.
fn floor_pixels(image: &Image) -> usize {
    image
        .pixels
        .iter()
        .filter(|p| p[1] > 0.0 && p[0] == 0.0)
        .count()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_19_an_eye_on_a_floors_plane_does_not_see_the_floor() {
    let mut r = Renderers::new();
    // The eye exactly in the plane y = 0 of a large green floor (two triangles, the eye
    // inside one of them, off the diagonal), looking across it at a red sphere that stands
    // on it, lit from above. Every ray from the eye crosses the floor's plane at t = 0
    // exactly, so none may see the floor; with a test that asks only t > 0, the rounding of
    // t (~1e-17) made about 27% of the pixels speckled.
    let mut s = scene(
        camera(DVec3::new(-3.0, 0.0, 0.7), DVec3::X, DVec3::Y, 40.0),
        64,
        1,
        vec![MATTE],
    );
    let green = DVec3::new(0.0, 1.0, 0.0);
    let corners = [
        DVec3::new(-10.0, 0.0, -10.0),
        DVec3::new(-10.0, 0.0, 10.0),
        DVec3::new(10.0, 0.0, 10.0),
        DVec3::new(10.0, 0.0, -10.0),
    ];
    s.triangles
        .push(triangle(corners[0], corners[1], corners[2], green, 0));
    s.triangles
        .push(triangle(corners[0], corners[2], corners[3], green, 0));
    s.spheres.push(sphere(
        DVec3::new(2.0, 1.0, 0.7),
        1.0,
        DVec3::new(1.0, 0.0, 0.0),
        0,
    ));
    s.lights.push(light(DVec3::new(0.0, 8.0, 0.0)));
    record("19-eye-on-floor-plane", &s);
    let images = r.all(&s);
    eprintln!(
        "case 19: floor pixels (of 4096): robust CPU {} GPU {}, thesis CPU {} GPU {}",
        floor_pixels(&images[0]),
        floor_pixels(&images[1]),
        floor_pixels(&images[2]),
        floor_pixels(&images[3])
    );
    assert_eq!((floor_pixels(&images[0]), floor_pixels(&images[1])), (0, 0));
    // The sphere is there, and the GPU agrees with the reference about it.
    assert!(4096 - misses(&images[0]) > 200, "the sphere is in view");
    assert!(outside(&images[0], &images[1]) <= 0.001);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_10_degenerate_triangles_change_nothing() {
    let mut r = Renderers::new();
    let mut s = scene(
        camera(
            DVec3::new(0.0, 1.0, 6.0),
            DVec3::new(0.0, -0.2, -1.0),
            DVec3::Y,
            60.0,
        ),
        64,
        2,
        vec![MATTE, GLASS],
    );
    s.spheres
        .push(sphere(DVec3::ZERO, 1.0, DVec3::new(0.8, 0.3, 0.2), 1));
    s.triangles.push(triangle(
        DVec3::new(-5.0, -1.0, -5.0),
        DVec3::new(-5.0, -1.0, 5.0),
        DVec3::new(5.0, -1.0, 0.0),
        DVec3::ONE,
        0,
    ));
    s.lights.push(light(DVec3::new(2.0, 5.0, 3.0)));
    let plain = s.clone();
    // Collinear, repeated and all-equal vertices, right across the view.
    for t in [
        triangle(
            DVec3::new(-2.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::ONE,
            0,
        ),
        triangle(
            DVec3::new(0.0, 0.5, 1.0),
            DVec3::new(0.0, 0.5, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::ONE,
            0,
        ),
        triangle(
            DVec3::splat(0.3),
            DVec3::splat(0.3),
            DVec3::splat(0.3),
            DVec3::ONE,
            0,
        ),
    ] {
        s.triangles.insert(0, t);
    }
    record("10-degenerate-triangles", &s);
    for numerics in [ROBUST, THESIS] {
        let bits = |i: &Image| common::bits(i);
        assert_eq!(
            bits(&Renderers::cpu(&s, numerics)),
            bits(&Renderers::cpu(&plain, numerics))
        );
        assert_eq!(bits(&r.gpu(&s, numerics)), bits(&r.gpu(&plain, numerics)));
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_11_12_inside_a_glass_sphere_total_internal_reflection_stays_finite() {
    let mut r = Renderers::new();
    // The camera inside a glass sphere (the far root for every primary ray), with rays
    // meeting the wall at every angle, past the critical 41.8 degrees too.
    let mut s = scene(
        camera(
            DVec3::new(0.3, 0.1, 0.0),
            DVec3::new(1.0, 0.2, -0.3),
            DVec3::Y,
            20.0,
        ),
        64,
        6,
        vec![MATTE, GLASS],
    );
    s.spheres.push(sphere(DVec3::ZERO, 1.0, DVec3::ONE, 1));
    s.spheres.push(sphere(
        DVec3::new(4.0, 0.0, 0.0),
        1.0,
        DVec3::new(0.9, 0.2, 0.1),
        0,
    ));
    s.lights.push(light(DVec3::new(3.0, 4.0, 2.0)));
    record("11-12-inside-glass", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    assert_eq!(cpu.non_finite_count() + cpu_thesis.non_finite_count(), 0);
    let share = outside(&cpu, &gpu);
    eprintln!(
        "case 11/12: outside the tolerance: robust {:.3}%, thesis {:.3}%",
        100.0 * share,
        100.0 * outside(&cpu_thesis, &gpu_thesis)
    );
    assert!(share <= common::MAX_OUTLIERS, "{share}");
    // From the centre every ray leaves at distance r, straight through the wall.
    let mut centred = s.clone();
    centred.camera.position = DVec3::ZERO;
    centred.spheres.truncate(1);
    centred.lights.clear();
    for image in [Renderers::cpu(&centred, ROBUST), r.gpu(&centred, ROBUST)] {
        assert_eq!(image.non_finite_count(), 0);
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_13_the_central_ray_through_an_air_bubble_in_glass_is_undeviated() {
    let mut r = Renderers::new();
    // Glass of index 1.5 around an air bubble (relative index 1/1.5), a red target behind
    // both on the axis. The central ray crosses four surfaces head on and goes straight.
    let bubble = Material {
        refraction: 1.0 / 1.5,
        ..GLASS
    };
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z, DVec3::Y, 1.0),
        1,
        6,
        vec![MATTE, GLASS, bubble],
    );
    s.spheres.push(sphere(DVec3::ZERO, 1.0, DVec3::ONE, 1));
    s.spheres.push(sphere(DVec3::ZERO, 0.5, DVec3::ONE, 2));
    s.spheres.push(sphere(
        DVec3::new(0.0, 0.0, -5.0),
        0.1,
        DVec3::new(1.0, 0.0, 0.0),
        0,
    ));
    record("13-air-bubble-in-glass", &s);
    // No lights: what arrives is the target's ambient colour, 0.1 red.
    eprintln!(
        "case 13: thesis CPU {:?}, GPU {:?}",
        Renderers::cpu(&s, THESIS).pixels[0],
        r.gpu(&s, THESIS).pixels[0]
    );
    for (image, tolerance) in [
        (Renderers::cpu(&s, ROBUST), 1e-6),
        (r.gpu(&s, ROBUST), 1e-5),
    ] {
        let p = image.pixels[0];
        assert!(
            (p[0] - 0.1).abs() < tolerance && p[1] == 0.0 && p[2] == 0.0,
            "{p:?}"
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_14_facing_mirrors_terminate_and_never_lose_light() {
    let mut r = Renderers::new();
    let half = Material {
        reflection: 0.5,
        ..MATTE
    };
    let mut s = scene(
        camera(DVec3::ZERO, -DVec3::Z, DVec3::Y, 1.0),
        1,
        0,
        vec![half],
    );
    for z in [-5.0, 5.0] {
        let (a, b, c) = (
            DVec3::new(-50.0, -40.0, z),
            DVec3::new(50.0, -40.0, z),
            DVec3::new(0.0, 60.0, z),
        );
        s.triangles.push(if z < 0.0 {
            triangle(a, b, c, DVec3::ONE, 0)
        } else {
            triangle(a, c, b, DVec3::ONE, 0)
        });
    }
    s.lights.push(light(DVec3::new(0.0, 1.0, 0.0)));
    record("14-facing-mirrors", &s);
    let mut last = [0.0f32; 2];
    for depth in 8..=64 {
        let mut deeper = s.clone();
        deeper.screen = Some(Screen {
            width: 1,
            height: 1,
            depth,
        });
        let cpu = Renderers::cpu(&deeper, ROBUST).pixels[0][0];
        assert!(
            cpu.is_finite() && cpu >= last[0],
            "CPU depth {depth}: {cpu} after {}",
            last[0]
        );
        last[0] = cpu;
        // The thesis schedule walks the full tree: up to its depth limit.
        if depth <= paprsek::gpu::thesis::MAX_THESIS_DEPTH {
            let gpu = r.gpu(&deeper, ROBUST).pixels[0][0];
            assert!(
                gpu >= last[1] && (gpu - cpu).abs() <= 1e-5 * cpu,
                "GPU depth {depth}: {gpu}"
            );
            last[1] = gpu;
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_15_extreme_sizes_give_no_nan_or_inf() {
    let mut r = Renderers::new();
    for radius in [0.0, 1e-30, 1e20] {
        let mut s = scene(
            camera(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z, DVec3::Y, 30.0),
            32,
            3,
            vec![MATTE, GLASS],
        );
        s.spheres.push(sphere(DVec3::ZERO, radius, DVec3::ONE, 1));
        s.spheres
            .push(sphere(DVec3::new(1.0, 0.0, 0.0), 0.5, DVec3::ONE, 0));
        // A light on the second sphere's surface.
        s.lights.push(light(DVec3::new(1.5, 0.0, 0.0)));
        if radius == 1e20 {
            record("15-huge-sphere", &s);
        }
        for numerics in [ROBUST, THESIS] {
            assert_eq!(
                Renderers::cpu(&s, numerics).non_finite_count(),
                0,
                "CPU r = {radius}"
            );
            r.gpu(&s, numerics); // checks NaN and Inf itself
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_16_a_scene_far_from_the_origin_renders_as_at_the_origin() {
    let mut r = Renderers::new();
    for file in [
        "example", "house0", "house1", "house2", "house3", "test", "time",
    ] {
        let scene = paprsek::scene::parse_file(format!("scenes/thesis/{file}.txt").as_ref())
            .unwrap()
            .scene;
        let settings = common::reduced(&scene);
        let mut near = scene.clone();
        near.screen = Some(Screen {
            width: settings.width,
            height: settings.height,
            depth: settings.depth,
        });
        let here = [Renderers::cpu(&near, ROBUST), r.gpu(&near, ROBUST)];
        for shift in [1e5, 1e6] {
            let far = near.translated(DVec3::splat(shift));
            let there = [Renderers::cpu(&far, ROBUST), r.gpu(&far, ROBUST)];
            for (name, a, b) in [("CPU", &here[0], &there[0]), ("GPU", &here[1], &there[1])] {
                // At most 0.1% of the pixels more than 1/255 off.
                let off = a
                    .pixels
                    .iter()
                    .zip(&b.pixels)
                    .filter(|(x, y)| {
                        x.iter()
                            .zip(y.iter())
                            .any(|(u, v)| (u - v).abs() > 1.0 / 255.0)
                    })
                    .count();
                eprintln!("case 16: {file} moved by {shift}, {name}: {off} pixels over 1/255");
                assert!(off * 1000 <= a.pixels.len(), "{file} {shift} {name}: {off}");
            }
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_17_a_tiny_sphere_in_a_mirror() {
    let mut r = Renderers::new();
    let mirror = Material {
        reflection: 1.0,
        ..MATTE
    };
    // A sphere of radius 1e-6 one unit in front of a mirror, seen in it from 1 unit
    // further back, filling the view.
    let mut s = scene(
        camera(
            DVec3::new(0.0, 0.0, 1.0),
            -DVec3::Z,
            DVec3::Y,
            32.0 * 2.0 / 4e-6,
        ),
        32,
        1,
        vec![MATTE, mirror],
    );
    s.triangles.push(triangle(
        DVec3::new(-1.0, -1.0, -1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(0.0, 1.0, -1.0),
        DVec3::ONE,
        1,
    ));
    s.spheres.push(sphere(
        DVec3::new(0.0, 0.0, 0.0),
        1e-6,
        DVec3::new(0.2, 0.9, 0.3),
        0,
    ));
    s.spheres[0].center = DVec3::new(0.0, 0.0, 2.0);
    record("17-tiny-sphere-in-mirror", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    let share = outside(&cpu, &gpu);
    eprintln!(
        "case 17: outside the tolerance: robust {:.2}%, thesis {:.2}%; sphere pixels CPU {}",
        100.0 * share,
        100.0 * outside(&cpu_thesis, &gpu_thesis),
        1024 - misses(&cpu)
    );
    assert!(share <= 0.01, "{share}");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_18_an_occluder_just_before_the_light_shadows_and_one_beyond_does_not() {
    let mut r = Renderers::new();
    for distance in [1e-3, 1.0, 1e3, 1e5] {
        for (beyond, lit) in [(false, false), (true, true)] {
            // A floor point seen straight down; the light straight above at `distance`; a
            // small sphere on the line just before it (between) or just beyond it.
            let mut s = scene(
                camera(
                    DVec3::new(0.0, distance * 3.0, 0.0),
                    -DVec3::Y,
                    DVec3::Z,
                    1.0,
                ),
                1,
                0,
                vec![MATTE],
            );
            let h = 10.0 * distance;
            s.triangles.push(triangle(
                DVec3::new(-h, 0.0, -h),
                DVec3::new(0.0, 0.0, h),
                DVec3::new(h, 0.0, -h),
                DVec3::ONE,
                0,
            ));
            let light_at = DVec3::new(0.0, distance, 0.0);
            s.lights.push(light(light_at));
            // 1e-3 of the distance from the light: ten times the shadow ray's stop.
            let radius = 2e-4 * distance;
            let gap = 1e-3 * distance;
            let centre = if beyond {
                light_at + DVec3::Y * gap
            } else {
                light_at - DVec3::Y * gap
            };
            s.spheres.push(sphere(centre, radius, DVec3::ONE, 0));
            // But the camera must see the floor past the small sphere: it is tiny, on axis.
            s.camera.position = DVec3::new(0.0, distance * 3.0, 0.0) + DVec3::X * (4.0 * radius);
            if distance == 1e-3 && !beyond {
                record("18-occluder-before-light", &s);
            }
            let thesis =
                [Renderers::cpu(&s, THESIS), r.gpu(&s, THESIS)].map(|i| i.pixels[0][0] > 0.5);
            if thesis != [lit, lit] {
                eprintln!(
                    "case 18: thesis wrong (CPU lit {}, GPU lit {}) with the light at \
                     {distance}, occluder beyond {beyond}",
                    thesis[0], thesis[1]
                );
            }
            for (name, image) in [
                ("CPU", Renderers::cpu(&s, ROBUST)),
                ("GPU", r.gpu(&s, ROBUST)),
            ] {
                let v = image.pixels[0][0];
                let is_lit = v > 0.5;
                assert_eq!(
                    is_lit, lit,
                    "{name}, light at {distance}, occluder beyond {beyond}: {v}"
                );
            }
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_03_tangent_rays_agree_with_float64_past_eight_ulps() {
    let mut r = Renderers::new();
    for radius in [1.0f64, 100.0] {
        for k in [2.0, 4.0, 8.0, 16.0] {
            for sign in [-1.0, 1.0] {
                // The ray passes the centre at distance l = r (1 -+ k 2^-20): a hit inside,
                // a miss outside, |r - l| = k 2^-20 r, at least 16 float32 ulps of r.
                let l = radius * (1.0 + sign * k * 2f64.powi(-20));
                let mut s = scene(
                    camera(DVec3::new(l, 0.0, 10.0 * radius), -DVec3::Z, DVec3::Y, 1.0),
                    1,
                    0,
                    vec![MATTE],
                );
                s.spheres.push(sphere(DVec3::ZERO, radius, DVec3::ONE, 0));
                let want_hit = sign < 0.0;
                if radius == 1.0 && k == 2.0 && sign < 0.0 {
                    record("03-tangent-ray", &s);
                }
                let [cpu, gpu, _, gpu_thesis] = r.all(&s);
                let hit = |i: &Image| misses(i) == 0;
                if hit(&gpu_thesis) != want_hit {
                    eprintln!(
                        "case 3: thesis GPU wrong at r = {radius}, l = r(1 {sign:+} {k} 2^-20)"
                    );
                }
                assert_eq!(
                    (hit(&cpu), hit(&gpu)),
                    (want_hit, want_hit),
                    "r = {radius}, k = {k}, {sign}"
                );
            }
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_06_a_thin_glass_shell_keeps_its_inside() {
    let mut r = Renderers::new();
    // A glass shell 4e-5 thick (spheres of radius 1 and 1 + 4e-5) around a coloured core.
    let mut s = scene(
        camera(DVec3::new(0.0, 0.0, 4.0), -DVec3::Z, DVec3::Y, 64.0 * 1.5),
        64,
        6,
        vec![MATTE, GLASS],
    );
    s.spheres
        .push(sphere(DVec3::ZERO, 1.0 + 4e-5, DVec3::ONE, 1));
    s.spheres.push(sphere(DVec3::ZERO, 1.0, DVec3::ONE, 1));
    s.spheres
        .push(sphere(DVec3::ZERO, 0.6, DVec3::new(0.2, 0.4, 0.9), 0));
    s.lights.push(light(DVec3::new(3.0, 3.0, 5.0)));
    record("06-thin-glass-shell", &s);
    let [cpu, gpu, cpu_thesis, gpu_thesis] = r.all(&s);
    let share = outside(&cpu, &gpu);
    eprintln!(
        "case 6: outside the tolerance: robust {:.3}%, thesis {:.3}%",
        100.0 * share,
        100.0 * outside(&cpu_thesis, &gpu_thesis)
    );
    assert!(share <= 0.001, "{share}");
}

// Smooth shading (docs/shading.md, "Smooth shading"): cases 20 to 23. Their meshes are OBJ
// files beside their scenes, since only a mesh carries vertex normals.

use paprsek::scene::procedural::{generate_mesh, mesh_scene, MeshData, MeshShape};
use paprsek::scene::Normals;

/// As [`record`], for a scene of one mesh: `scenes/hard/NAME.txt` and the mesh's OBJ
/// `NAME.obj` beside it must be what the writers make, and must read back as `scene`.
fn record_mesh(name: &str, scene: &Scene, mesh: &MeshData) {
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard");
    let files = [
        (
            folder.join(format!("{name}.txt")),
            format!(
                "# Hard case {name} of docs/NUMERICS.md, written by tests/hard_cases.rs, with its mesh\n# {name}.obj (PAPRSEK_BLESS=1 cargo test --release --test hard_cases rewrites both).\n{}",
                paprsek::scene::write_scene(scene)
            ),
        ),
        (
            folder.join(format!("{name}.obj")),
            mesh.to_obj(&format!("the mesh of hard case {name}")),
        ),
    ];
    for (path, text) in &files {
        if std::env::var("PAPRSEK_BLESS").is_ok_and(|v| v == "1") {
            std::fs::write(path, text).unwrap();
        } else {
            let stored = std::fs::read_to_string(path)
                .unwrap_or_else(|e| panic!("{}: {e}; bless with PAPRSEK_BLESS=1", path.display()));
            assert_eq!(&stored, text, "{} is not the case's", path.display());
        }
    }
    let parsed = paprsek::scene::parse_file(&files[0].0).unwrap().scene;
    assert_eq!(&parsed, scene, "{name} reads back as another scene");
}

/// The unit icosphere of about `triangles` triangles (smooth, with the sphere's normals) in
/// the generator's scene, seen from `eye`, lit by one light at `light`, at `size` pixels,
/// its mesh file `file`; and the same scene with the analytic unit sphere in its place.
fn icosphere_and_sphere(
    triangles: u32,
    (eye, light_at, size): (DVec3, DVec3, u32),
    specular: u32,
    file: &str,
) -> (Scene, Scene, MeshData) {
    let mesh = generate_mesh(MeshShape::Icosphere, triangles).unwrap();
    let settings = paprsek::scene::RenderSettings {
        width: size,
        height: size,
        depth: 0,
    };
    let mut smooth = mesh_scene(MeshShape::Icosphere, &mesh, file, &settings).unwrap();
    smooth.camera = camera(eye, -eye, DVec3::Y, 1.3 * f64::from(size));
    smooth.lights = vec![light(light_at)];
    smooth.materials[0].specular = specular;
    let mut analytic = smooth.clone();
    analytic.meshes.clear();
    analytic.triangles.clear();
    analytic.spheres = vec![sphere(DVec3::ZERO, 1.0, smooth.meshes[0].color, 0)];
    (smooth, analytic, mesh)
}

impl Renderers {
    /// The analytic sphere, the smooth mesh on the CPU and on the GPU (the GPU's rays
    /// counted level by level against the CPU's, to the ray), and the mesh shaded flat.
    fn smooth_and_references(&mut self, smooth: &Scene, analytic: &Scene) -> [Image; 4] {
        let reference = trace::CpuReference {
            numerics: ROBUST,
            ..Default::default()
        };
        let (cpu, cpu_rays) = trace::render_with(smooth, &smooth.settings(), reference, &|| {});
        let gpu = &mut self.gpu[0];
        let (gpu_image, profile) = gpu.render_profiled(smooth, &smooth.settings()).unwrap();
        assert_eq!(gpu_image.non_finite_count(), 0, "NaN or Inf in a GPU image");
        assert_eq!(
            profile.rays.levels, cpu_rays.levels,
            "rays by level, GPU and CPU"
        );
        [
            Renderers::cpu(analytic, ROBUST),
            cpu,
            gpu_image,
            Renderers::cpu(&flat(smooth), ROBUST),
        ]
    }
}

/// The mesh of `scene` shaded flat instead.
fn flat(scene: &Scene) -> Scene {
    let mut flat = scene.clone();
    for t in &mut flat.triangles {
        t.normals = None;
    }
    flat.meshes[0].normals = Normals::Flat;
    flat
}

/// Share of the pixels inside `test`'s silhouette (not black) within `steps`/255 of
/// `reference` on every channel (values clamped to [0, 1], as an 8-bit image shows them).
fn share_within(reference: &Image, test: &Image, steps: f32) -> f64 {
    let inside: Vec<(&[f32; 3], &[f32; 3])> = reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .filter(|(_, t)| t.iter().any(|&v| v != 0.0))
        .collect();
    let close = inside
        .iter()
        .filter(|(r, t)| {
            (0..3).all(|c| (r[c].clamp(0.0, 1.0) - t[c].clamp(0.0, 1.0)).abs() <= steps / 255.0)
        })
        .count();
    close as f64 / inside.len() as f64
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_20_a_smooth_icosphere_shades_as_the_sphere_it_approximates() {
    let mut r = Renderers::new();
    // 1 280 triangles with the sphere's exact normals, lit from above and the front, with
    // a highlight; within 4/255 of the analytic sphere on 99% of its pixels.
    let (smooth, analytic, mesh) = icosphere_and_sphere(
        1280,
        (DVec3::new(0.0, 0.9, 3.2), DVec3::new(2.5, 4.0, 3.0), 160),
        25,
        "20-smooth-icosphere.obj",
    );
    record_mesh("20-smooth-icosphere", &smooth, &mesh);
    let [sphere_image, cpu, gpu, faceted] = r.smooth_and_references(&smooth, &analytic);
    let shares = [&cpu, &gpu, &faceted].map(|i| share_within(&sphere_image, i, 4.0));
    eprintln!(
        "case 20: pixels within 4/255 of the analytic sphere: smooth CPU {:.2}% GPU {:.2}%, flat {:.2}%",
        100.0 * shares[0],
        100.0 * shares[1],
        100.0 * shares[2]
    );
    assert!(shares[0] >= 0.99 && shares[1] >= 0.99, "{shares:?}");
    assert!(shares[2] < 0.99, "flat shading must not pass: {shares:?}");
    common::assert_matches_reference("case-20", &cpu, &gpu);
    // Every schedule at float64 too (float32's are in tests/gpu_vs_cpu.rs).
    for schedule in ["thesis", "megakernel", "wavefront"] {
        let mut f64_gpu = common::renderer()
            .with_schedule(schedule)
            .unwrap()
            .with_precision(paprsek::gpu::Precision::F64);
        let (image, _) = f64_gpu
            .render_profiled(&smooth, &smooth.settings())
            .unwrap();
        assert_eq!(image.non_finite_count(), 0);
        common::assert_matches_reference(&format!("case-20-f64-{schedule}"), &cpu, &image);
    }
}

/// Pixels where `reference` (the analytic sphere) is lit by its light, clearly above the
/// ambient `ambient`, but `test` shows the ambient light alone: a point that a neighbouring
/// facet shadowed, the shadow terminator.
fn shadowed_where_lit(reference: &Image, test: &Image, ambient: f32) -> usize {
    reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .filter(|(r, t)| r[0] > ambient + 0.05 && (t[0] - ambient).abs() < 1e-6)
        .count()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_21_a_coarse_smooth_sphere_lit_from_the_side_has_no_terminator_band() {
    let mut r = Renderers::new();
    // 80 triangles, the light almost at right angles to the view: without Hanika's shadow
    // ray origin the facets beyond each lit one shadow it, in a jagged dark band as wide as
    // flat shading's (measured with the flat hit point as the origin: the same 474 pixels).
    let (smooth, analytic, mesh) = icosphere_and_sphere(
        80,
        (DVec3::new(0.0, 0.0, 4.0), DVec3::new(40.0, 0.0, 8.0), 160),
        0,
        "21-shadow-terminator.obj",
    );
    record_mesh("21-shadow-terminator", &smooth, &mesh);
    let ambient = (0.1 * smooth.meshes[0].color.x) as f32;
    let [sphere_image, cpu, gpu, faceted] = r.smooth_and_references(&smooth, &analytic);
    let band = [&cpu, &gpu, &faceted].map(|i| shadowed_where_lit(&sphere_image, i, ambient));
    eprintln!(
        "case 21: pixels lit on the analytic sphere but shadowed: smooth CPU {} GPU {}, flat {}",
        band[0], band[1], band[2]
    );
    assert_eq!((band[0], band[1]), (0, 0));
    assert!(band[2] > 100, "the case must show the band flat: {band:?}");
    common::assert_matches_reference("case-21", &cpu, &gpu);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_22_a_mirror_whose_normals_point_into_it_reflects_off_its_surface() {
    let mut r = Renderers::new();
    // A square mirror in y = 0 whose vertex normals lean 60 degrees off its plane's normal,
    // seen from straight above, over a red floor. About the leaning normal a ray from the
    // eye would be mirrored down through the mirror and see the floor; it is mirrored
    // about the surface instead, up to the white ball above.
    let lean = DVec3::new(0.75f64.sqrt(), 0.5, 0.0);
    let down = DVec3::NEG_Y;
    assert!(
        paprsek::trace::optics::reflect(down, lean).y < 0.0,
        "the case sends rays through"
    );
    let mesh = MeshData {
        positions: vec![
            DVec3::new(-1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(-1.0, 0.0, 1.0),
        ],
        faces: vec![[0, 3, 2], [0, 2, 1]],
        normals: vec![lean; 4],
    };
    let mirror = Material {
        reflection: 1.0,
        ..MATTE
    };
    let mut s = scene(
        camera(DVec3::new(0.0, 3.0, 0.0), down, DVec3::Z, 2.8 * 64.0),
        64,
        2,
        vec![MATTE, mirror],
    );
    s.lights = vec![light(DVec3::new(2.0, 5.0, 2.0))];
    s.spheres = vec![sphere(DVec3::new(0.0, 10.0, 0.0), 4.0, DVec3::ONE, 0)];
    let red = DVec3::new(1.0, 0.0, 0.0);
    s.triangles = vec![
        triangle(
            DVec3::new(-5.0, -0.5, -5.0),
            DVec3::new(-5.0, -0.5, 5.0),
            DVec3::new(5.0, -0.5, 5.0),
            red,
            0,
        ),
        triangle(
            DVec3::new(-5.0, -0.5, -5.0),
            DVec3::new(5.0, -0.5, 5.0),
            DVec3::new(5.0, -0.5, -5.0),
            red,
            0,
        ),
    ];
    let look = paprsek::scene::Mesh {
        file: "22-leaning-normals-mirror.obj".into(),
        scale: DVec3::ONE,
        rotation: DVec3::ZERO,
        translation: DVec3::ZERO,
        color: DVec3::splat(0.9),
        material: 1,
        groups: Vec::new(),
        triangles: mesh.faces.len(),
        materials: 0,
        normals: Normals::Smooth,
        crease: paprsek::scene::DEFAULT_CREASE_DEGREES,
    };
    for f in &mesh.faces {
        let mut t = triangle(
            look.place(mesh.positions[f[0] as usize]),
            look.place(mesh.positions[f[1] as usize]),
            look.place(mesh.positions[f[2] as usize]),
            look.color,
            1,
        );
        let n = look.place_normal(lean).unwrap();
        t.normals = Some([n; 3]);
        s.triangles.push(t);
    }
    s.meshes = vec![look];
    record_mesh("22-leaning-normals-mirror", &s, &mesh);
    let floor_seen = |image: &Image| {
        image
            .pixels
            .iter()
            .filter(|p| p[0] > 0.0 && p[1] == 0.0 && p[2] == 0.0)
            .count()
    };
    let cpu = Renderers::cpu(&s, ROBUST);
    let gpu = r.gpu(&s, ROBUST);
    let seen = [&cpu, &gpu].map(floor_seen);
    eprintln!(
        "case 22: pixels showing the floor beneath the mirror: CPU {} GPU {}",
        seen[0], seen[1]
    );
    assert_eq!(seen, [0, 0]);
    assert_eq!(
        misses(&cpu),
        0,
        "every pixel sees the white ball in the mirror"
    );
    common::assert_matches_reference("case-22", &cpu, &gpu);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn case_23_vertex_normals_against_the_winding_shade_as_those_along_it() {
    let mut r = Renderers::new();
    // The icosphere with every vertex normal pointing inwards, against its faces' winding:
    // turned to the side the ray meets, they shade it as the outward normals do, to the bit.
    let (outward, _, mut mesh) = icosphere_and_sphere(
        320,
        (DVec3::new(0.0, 0.9, 3.2), DVec3::new(2.5, 4.0, 3.0), 96),
        25,
        "23-inward-normals.obj",
    );
    let mut inward = outward.clone();
    for t in &mut inward.triangles {
        t.normals = t.normals.map(|n| n.map(|v| -v));
    }
    for n in &mut mesh.normals {
        *n = -*n;
    }
    record_mesh("23-inward-normals", &inward, &mesh);
    let cpu = Renderers::cpu(&inward, ROBUST);
    assert!(
        cpu.pixels == Renderers::cpu(&outward, ROBUST).pixels,
        "inward normals shade otherwise on the CPU"
    );
    assert_ne!(
        cpu.pixels,
        Renderers::cpu(&flat(&outward), ROBUST).pixels,
        "the case shades smooth"
    );
    let gpu = r.gpu(&inward, ROBUST);
    common::assert_matches_reference("case-23", &cpu, &gpu);
    common::assert_matches_reference("case-23-outward", &cpu, &r.gpu(&outward, ROBUST));
}
