//! The BVH against brute force: the same picture and the same ray counts, bit for bit, on
//! every committed scene and on random scenes full of ties (coincident objects) and
//! transparent crossings; on the CPU reference and on the GPU under every schedule, with
//! the validation layer on.

mod common;

use common::generated::{glass_stack, random_scene};
use common::{bits, committed_scenes, renderer, small};
use paprsek::bvh::Accel;
use paprsek::gpu::Precision;
use paprsek::scene::{IntersectMethod, Numerics, OffsetMethod};
use paprsek::scene::{RenderSettings, Scene};
use paprsek::trace::{self, CpuReference};

const METHODS: [Numerics; 2] = [
    Numerics {
        intersect: IntersectMethod::Robust,
        offset: OffsetMethod::Robust,
    },
    Numerics {
        intersect: IntersectMethod::Thesis,
        offset: OffsetMethod::Thesis,
    },
];

fn cpu_pair(scene: &Scene, settings: &RenderSettings, numerics: Numerics, label: &str) {
    let run = |accel| {
        let reference = CpuReference {
            numerics,
            accel,
            ..Default::default()
        };
        trace::render_with(scene, settings, reference, &|| {})
    };
    let (brute, brute_rays) = run(Accel::None);
    let (tree, tree_rays) = run(Accel::Bvh);
    assert!(
        bits(&brute) == bits(&tree),
        "{label}: the BVH changed the picture"
    );
    assert_eq!(brute_rays, tree_rays, "{label}: the BVH changed the rays");
}

#[test]
fn the_cpu_bvh_matches_brute_force_on_every_committed_scene() {
    for (name, scene) in committed_scenes() {
        let settings = small(&scene, 96);
        for numerics in METHODS {
            cpu_pair(&scene, &settings, numerics, &format!("{name} {numerics:?}"));
        }
    }
}

#[test]
fn the_cpu_bvh_matches_brute_force_on_random_scenes() {
    for seed in 0..24 {
        let scene = random_scene(seed, 5 + seed as usize * 7, 3 + seed as usize * 11);
        let settings = scene.settings();
        for numerics in METHODS {
            cpu_pair(
                &scene,
                &settings,
                numerics,
                &format!("seed {seed} {numerics:?}"),
            );
        }
    }
}

#[test]
fn the_cpu_bvh_multiplies_many_crossings_in_object_order() {
    let scene = glass_stack();
    cpu_pair(&scene, &scene.settings(), METHODS[0], "glass stack");
}

// One test per schedule, so that the harness runs two side by side: most of each is
// making pipelines, which one thread does (`common::one_test_per_schedule`).
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_gpu_bvh_matches_brute_force_in_the_megakernel_with_robust_numerics() {
    gpu_bvh_matches_brute_force("megakernel", &METHODS[..1]);
}

// The megakernel's one pipeline per frame is the longest to make: its two numerics are
// two tests.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_gpu_bvh_matches_brute_force_in_the_megakernel_with_the_thesis_numerics() {
    gpu_bvh_matches_brute_force("megakernel", &METHODS[1..]);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_gpu_bvh_matches_brute_force_in_the_wavefront() {
    gpu_bvh_matches_brute_force("wavefront", &METHODS);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_gpu_bvh_matches_brute_force_in_the_thesis_schedule() {
    gpu_bvh_matches_brute_force("thesis", &METHODS);
}

#[test]
fn every_schedule_has_its_bvh_test() {
    common::one_test_per_schedule(&["megakernel", "wavefront", "thesis"]);
}

/// Brute force and the tree under `schedule` with each of `methods`, both precisions.
fn gpu_bvh_matches_brute_force(schedule: &str, methods: &[Numerics]) {
    let mut scenes: Vec<(String, Scene, RenderSettings)> = committed_scenes()
        .into_iter()
        .map(|(name, scene)| {
            let settings = small(&scene, 48);
            (name, scene, settings)
        })
        .collect();
    for seed in [3, 11, 17] {
        let scene = random_scene(seed, 30, 60);
        let settings = scene.settings();
        scenes.push((format!("random {seed}"), scene, settings));
    }
    common::side_by_side_by_effects(&mut scenes);
    let mut gpu = renderer().with_schedule(schedule).unwrap();
    let float64 = gpu.device().features.float64;
    for (name, scene, settings) in &scenes {
        for precision in Precision::ALL {
            // float64 on the random scenes and one thesis scene: enough to cover the
            // variant without doubling the suite's time.
            if precision == Precision::F64
                && !(float64 && (name.starts_with("random") || name == "test.txt"))
            {
                continue;
            }
            for &numerics in methods {
                let label = format!("{name} {schedule} {precision} {numerics:?}");
                // The thesis's schedule walks the full tree: it stops at depth 12.
                let mut settings = *settings;
                if schedule == "thesis" {
                    settings.depth = settings.depth.min(6);
                }
                let mut run = |accel| {
                    let options = gpu.options_mut();
                    options.accel = accel;
                    options.precision = precision;
                    options.numerics = numerics;
                    gpu.render_profiled(scene, &settings).unwrap()
                };
                let (brute, brute_profile) = run(Accel::None);
                let (tree, tree_profile) = run(Accel::Bvh);
                if brute_profile.schedule != tree_profile.schedule {
                    // The driver cut one of them short and the engine rendered it again
                    // with the wavefront (docs/gpu.md, "Loop turns"): two schedules'
                    // pictures, each the CPU's.
                    let cpu = trace::render_with(
                        scene,
                        &settings,
                        CpuReference {
                            numerics,
                            ..Default::default()
                        },
                        &|| {},
                    )
                    .0;
                    common::assert_matches_reference(&label, &cpu, &tree);
                    common::assert_matches_reference(&label, &cpu, &brute);
                    continue;
                }
                assert!(
                    bits(&brute) == bits(&tree),
                    "{label}: the BVH changed the picture"
                );
                assert_eq!(brute_profile.rays, tree_profile.rays, "{label}: rays");
                assert!(tree_profile.bvh.is_some() && brute_profile.bvh.is_none());
            }
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_gpu_bvh_keeps_many_crossings_to_rounding() {
    let scene = glass_stack();
    let settings = scene.settings();
    let mut gpu = renderer().with_schedule("megakernel").unwrap();
    gpu.options_mut().accel = Accel::None;
    let (brute, _) = gpu.render_profiled(&scene, &settings).unwrap();
    gpu.options_mut().accel = Accel::Bvh;
    let (tree, _) = gpu.render_profiled(&scene, &settings).unwrap();
    let worst = brute
        .pixels
        .iter()
        .flatten()
        .zip(tree.pixels.iter().flatten())
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-6))
        .fold(0.0f32, f32::max);
    // Past MAX_SORTED_CROSSINGS the product's order differs: a few float32 units at most.
    assert!(worst <= 1e-5, "relative difference {worst:e}");
    let lit = brute.pixels.iter().flatten().filter(|&&v| v > 0.0).count();
    assert!(lit > 0, "the stack lets light through");
}
