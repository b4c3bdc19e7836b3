//! The committed scenes and the generator: valid, with the thesis's numbers, and rendered
//! by the CPU reference into finite, deterministic images.

mod common;

use common::bits;
use paprsek::scene::generate::{generate, GenerateOptions};
use paprsek::scene::{parse_file, parse_str, write_scene, RenderSettings, Scene};
use paprsek::trace;

fn load(path: &str) -> Scene {
    let parsed = parse_file(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    assert!(parsed.warnings.is_empty(), "{path}: {:?}", parsed.warnings);
    parsed.scene
}

/// Appendix A of the thesis: file, resolution, depth, objects, lights.
const APPENDIX: [(&str, u32, u32, u32, usize, usize); 6] = [
    ("house0", 800, 600, 3, 96, 4),
    ("house1", 800, 600, 3, 96, 4),
    ("house2", 800, 600, 3, 96, 4),
    ("house3", 800, 600, 3, 96, 4),
    ("test", 800, 700, 6, 50, 4),
    ("time", 700, 700, 4, 111, 5),
];

#[test]
fn appendix_scenes_have_the_thesis_numbers() {
    for (name, width, height, depth, objects, lights) in APPENDIX {
        let scene = load(&format!("scenes/thesis/{name}.txt"));
        let s = scene.settings();
        assert_eq!(
            (s.width, s.height, s.depth),
            (width, height, depth),
            "{name}"
        );
        assert_eq!(scene.object_count(), objects, "{name}");
        assert_eq!(scene.lights.len(), lights, "{name}");
    }
    // sceneTest is spheres only, as the thesis's CPU comparison was.
    assert!(load("scenes/thesis/test.txt").triangles.is_empty());
}

#[test]
fn the_example_is_the_thesis_example_completed() {
    let scene = load("scenes/thesis/example.txt");
    assert_eq!(
        (
            scene.lights.len(),
            scene.object_count(),
            scene.materials.len()
        ),
        (1, 3, 2)
    );
    assert_eq!(scene.camera.zoom, 3400.0);
    assert_eq!(scene.triangles.len(), 2);
}

/// A reduced-resolution render with the file's depth.
fn small(scene: &Scene) -> RenderSettings {
    RenderSettings {
        width: 96,
        height: 72,
        depth: scene.settings().depth,
    }
}

#[test]
fn every_scene_renders_finite_and_not_black() {
    for (name, ..) in APPENDIX.iter().chain(&[("example", 0, 0, 0, 0, 0)]) {
        let scene = load(&format!("scenes/thesis/{name}.txt"));
        let image = trace::render(&scene, &small(&scene));
        assert_eq!(image.non_finite_count(), 0, "{name}");
        let lit = image
            .pixels
            .iter()
            .filter(|p| p.iter().any(|&c| c > 0.05))
            .count();
        assert!(
            lit * 5 > image.pixels.len(),
            "{name}: only {lit} lit pixels"
        );
    }
}

#[test]
fn the_cpu_reference_is_deterministic_across_runs_and_thread_counts() {
    let scene = load("scenes/thesis/test.txt");
    let settings = small(&scene);
    let first = trace::render(&scene, &settings);
    let second = trace::render(&scene, &settings);
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| trace::render(&scene, &settings));
    assert_eq!(bits(&first), bits(&second));
    assert_eq!(bits(&first), bits(&single));
}

#[test]
fn reflection_and_refraction_show_in_the_appendix_scenes() {
    // Depth 0 against the file's depth: mirrors and glass must change many pixels.
    for name in ["house0", "test", "time"] {
        let scene = load(&format!("scenes/thesis/{name}.txt"));
        let deep = trace::render(&scene, &small(&scene));
        let flat = trace::render(
            &scene,
            &RenderSettings {
                depth: 0,
                ..small(&scene)
            },
        );
        let changed = deep
            .pixels
            .iter()
            .zip(&flat.pixels)
            .filter(|(a, b)| {
                a.iter()
                    .zip(b.iter())
                    .any(|(x, y)| (x - y).abs() > 4.0 / 255.0)
            })
            .count();
        assert!(
            changed * 20 > deep.pixels.len(),
            "{name}: only {changed} pixels show secondary rays"
        );
    }
}

fn options(objects: u32, lights: u32, spheres_only: bool, seed: u64) -> GenerateOptions {
    GenerateOptions {
        objects,
        lights,
        spheres_only,
        settings: RenderSettings {
            width: 700,
            height: 700,
            depth: 4,
        },
        seed,
    }
}

#[test]
fn generated_series_have_exact_counts_and_parse_back() {
    let series = [20, 40, 60, 80, 100, 111, 222]
        .map(|n| (n, 1, false))
        .into_iter()
        .chain((1..=8).map(|l| (111, l, false)))
        .chain([20, 30, 40, 50].map(|n| (n, 3, true)))
        .chain((1..=8).map(|l| (50, l, true)))
        .chain([(0, 0, false), (1, 1, false), (1, 1, true), (2, 1, false)]);
    for (objects, lights, spheres_only) in series {
        let scene = generate(&options(objects, lights, spheres_only, 7)).unwrap();
        assert_eq!(scene.object_count(), objects as usize);
        assert_eq!(scene.lights.len(), lights as usize);
        if spheres_only {
            assert!(scene.triangles.is_empty());
        }
        let text = write_scene(&scene);
        let parsed = parse_str(&text, "generated").unwrap();
        assert!(parsed.warnings.is_empty(), "{:?}", parsed.warnings);
        assert_eq!(parsed.scene, scene);
    }
}

#[test]
fn generation_is_deterministic_and_seeded() {
    let a = write_scene(&generate(&options(111, 5, false, 42)).unwrap());
    let b = write_scene(&generate(&options(111, 5, false, 42)).unwrap());
    let c = write_scene(&generate(&options(111, 5, false, 43)).unwrap());
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn generated_scenes_render_finite() {
    for spheres_only in [false, true] {
        let scene = generate(&options(60, 3, spheres_only, 3)).unwrap();
        let image = trace::render(
            &scene,
            &RenderSettings {
                width: 64,
                height: 64,
                depth: 3,
            },
        );
        assert_eq!(image.non_finite_count(), 0);
        let lit = image
            .pixels
            .iter()
            .filter(|p| p.iter().any(|&c| c > 0.05))
            .count();
        assert!(lit * 4 > image.pixels.len(), "only {lit} lit pixels");
    }
}

#[test]
fn generator_limits_are_errors() {
    assert!(generate(&options(2_000_000, 1, false, 1)).is_err());
    assert!(generate(&options(10, 5_000, false, 1)).is_err());
    let mut zero = options(10, 1, false, 1);
    zero.settings.width = 0;
    assert!(generate(&zero).is_err());
}
