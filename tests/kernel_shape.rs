//! The kernels' two shapes (`KernelShape`: the CPU driver's loop per step and shadow rays
//! sorted in a kernel of their own, the GPU's one-loop walk and `shadow` sorting its own)
//! give the same picture and the same ray counts, bit for bit, under every schedule, with
//! the validation layer on. lavapipe takes the CPU shape of its own accord; these tests ask
//! for both, so that the GPU shape, which CI's driver would never run, is held to the
//! same bits there.

mod common;

use common::generated::{glass_stack, random_scene};
use common::{bits, committed_scenes, renderer, small};
use paprsek::constants::FIRST_LEVEL_BESIDE_SHADOWS;
use paprsek::gpu::{FrameProfile, KernelShape};
use paprsek::profile::aggregate;
use paprsek::scene::{RenderSettings, Scene};
use paprsek::Image;

/// Every committed scene at 40 pixels wide, random scenes full of ties and glass, and the
/// glass stack, whose shadow rays cross more panes than the kernels sort in order, side by
/// side by the effects they call for.
fn scenes() -> Vec<(String, Scene, RenderSettings)> {
    let mut scenes: Vec<(String, Scene, RenderSettings)> = committed_scenes()
        .into_iter()
        .map(|(name, scene)| {
            let settings = small(&scene, 40);
            (name, scene, settings)
        })
        .collect();
    for seed in [5, 23] {
        let scene = random_scene(seed, 30, 60);
        let settings = scene.settings();
        scenes.push((format!("random {seed}"), scene, settings));
    }
    let stack = glass_stack();
    let settings = stack.settings();
    scenes.push(("glass stack".to_owned(), stack, settings));
    common::side_by_side_by_effects(&mut scenes);
    scenes
}

/// A kernel's entry in one of a profile's per-kernel lists (launches, invocations).
fn of_kernel<N: Copy>(list: &[(&str, N)], kernel: &str) -> u64
where
    u64: TryFrom<N>,
{
    list.iter()
        .filter(|(name, _)| *name == kernel)
        .map(|&(_, n)| u64::try_from(n).unwrap_or(u64::MAX))
        .sum()
}

fn invocations(profile: &FrameProfile, kernel: &str) -> u64 {
    of_kernel(&profile.invocations, kernel)
}

/// Rays traced (not shadow rays): one slot of a thesis walk each.
fn traced(profile: &FrameProfile) -> u64 {
    let r = profile.rays.total();
    r.primary + r.reflected + r.refracted
}

fn launches(profile: &FrameProfile, kernel: &str) -> u64 {
    of_kernel(&profile.launches, kernel)
}

/// The GPU shape's wavefront traces level L's rays beside level L - 1's shadow rays in one
/// launch of `trace_shadow` from `FIRST_LEVEL_BESIDE_SHADOWS` on, and the other levels'
/// shadow rays in launches of `shadow`; the CPU shape never launches `trace_shadow`.
/// Returns 1 where some ray or shadow ray was traced so.
fn shadows_beside(label: &str, cpu: &FrameProfile, gpu: &FrameProfile) -> usize {
    let depth = u64::from(gpu.features.effective_depth);
    let first = u64::from(FIRST_LEVEL_BESIDE_SHADOWS);
    let beside_levels = (depth + 1).saturating_sub(first);
    let runs = gpu.plan.tiles * u64::from(gpu.samples);
    assert_eq!(launches(cpu, "trace_shadow"), 0, "{label}");
    assert_eq!(
        launches(gpu, "trace_shadow"),
        beside_levels * runs,
        "{label}"
    );
    assert_eq!(
        launches(gpu, "shadow"),
        (depth + 1 - beside_levels) * runs,
        "{label}"
    );
    assert_eq!(
        launches(gpu, "trace"),
        (depth + 1 - beside_levels) * runs,
        "{label}"
    );
    // One invocation per ray of the levels it traces and per shadow ray of the levels above.
    let levels = gpu.rays.levels.iter().zip(0u64..);
    let side_by_side: u64 = levels
        .map(|(l, level)| {
            let rays = if level >= first {
                l.primary + l.reflected + l.refracted
            } else {
                0
            };
            let shadows = if level + 1 >= first && level < depth {
                l.shadow
            } else {
                0
            };
            rays + shadows
        })
        .sum();
    assert_eq!(invocations(gpu, "trace_shadow"), side_by_side, "{label}");
    usize::from(side_by_side > 0)
}

fn both_shapes_agree(schedule: &str) {
    let mut gpu = renderer().with_schedule(schedule).unwrap();
    let (mut sorted_apart, mut fewer_launched, mut beside) = (0, 0, 0);
    for (name, scene, settings) in &scenes() {
        // The thesis's schedule walks the full tree: it stops at depth 12.
        let mut settings = *settings;
        if schedule == "thesis" {
            settings.depth = settings.depth.min(6);
        }
        let mut run = |shape| -> (Image, FrameProfile) {
            gpu.options_mut().kernel_shape = Some(shape);
            let (image, profile) = gpu.render_profiled(scene, &settings).unwrap();
            assert_eq!(profile.kernel_shape, shape, "{name}: the shape asked for");
            (image, profile)
        };
        let (cpu_image, cpu) = run(KernelShape::Cpu);
        let (gpu_image, gpu_shaped) = run(KernelShape::Gpu);
        let label = format!("{name} ({schedule})");
        assert_eq!(cpu.schedule, gpu_shaped.schedule, "{label}: schedule");
        assert!(
            bits(&cpu_image) == bits(&gpu_image),
            "{label}: the GPU shape changed the picture"
        );
        assert_eq!(cpu.rays, gpu_shaped.rays, "{label}: rays");
        // Only the CPU shape sorts shadow rays in a kernel of its own; the profile shows
        // the kernel the GPU shape never launches at 0 ms (+0, not -0).
        assert_eq!(launches(&gpu_shaped, "shadow_sorted"), 0, "{label}");
        let profile = aggregate(name, &settings, std::slice::from_ref(&gpu_shaped), 0, 0.0);
        for k in profile.kernels.iter().filter(|k| k.launches == 0) {
            let times = [k.total_ms, k.total_min_ms, k.total_max_ms];
            assert!(times.iter().all(|t| t.to_bits() == 0), "{label}: {times:?}");
        }
        if schedule == "thesis" {
            // The GPU shape launches every slot of the full tree; the CPU shape only
            // whole workgroups that hold a ray, so at least every traced ray's slot.
            let pixels = u64::from(settings.width * settings.height);
            let nodes = (2u64 << cpu.features.effective_depth) - 1;
            let all = invocations(&gpu_shaped, "find_intersection");
            let live = invocations(&cpu, "find_intersection");
            assert_eq!(all, nodes * pixels, "{label}");
            assert!(
                traced(&cpu) <= live && live <= all,
                "{label}: {live} of {all}"
            );
            assert_eq!(
                (live - pixels) % 64,
                0,
                "{label}: whole workgroups below the root"
            );
            fewer_launched += usize::from(live < all);
        }
        if gpu_shaped.features.shadows && gpu_shaped.schedule == "wavefront" {
            beside += shadows_beside(&label, &cpu, &gpu_shaped);
        }
        if cpu.features.shadows && cpu.schedule == "wavefront" {
            // Where every surface stops light nothing is to be sorted, and shadow_sorted is
            // neither made nor launched.
            let crossing = cpu.features.shadows_cross;
            assert_eq!(
                launches(&cpu, "shadow_sorted"),
                if crossing {
                    launches(&cpu, "shadow")
                } else {
                    0
                },
                "{label}: shadow_sorted after every shadow where shadow rays cross surfaces"
            );
            sorted_apart += usize::from(crossing);
        }
    }
    if schedule == "wavefront" {
        assert!(sorted_apart > 10, "{sorted_apart} scenes sorted apart");
        assert!(
            beside > 10,
            "{beside} scenes traced shadow rays beside rays"
        );
    }
    if schedule == "thesis" {
        assert!(
            fewer_launched > 10,
            "{fewer_launched} scenes launched where rays are"
        );
    }
}

/// In the CPU shape the thesis schedule launches a node below the root only in the
/// workgroups where its ray was spawned: where every primary ray misses (example.txt's
/// camera turned round), only the root's launches have invocations, and the picture, the
/// background, is the GPU shape's, which launches the whole tree.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_thesis_schedule_launches_nothing_below_a_miss_in_the_cpu_shape() {
    let mut scene = paprsek::scene::parse_file("scenes/thesis/example.txt".as_ref())
        .unwrap()
        .scene;
    scene.camera.direction = -scene.camera.direction;
    scene.camera.right = -scene.camera.right;
    let settings = RenderSettings {
        width: 96,
        height: 40,
        depth: 5,
    };
    let mut gpu = renderer().with_schedule("thesis").unwrap();
    let mut run = |shape| {
        gpu.options_mut().kernel_shape = Some(shape);
        gpu.render_profiled(&scene, &settings).unwrap()
    };
    let (cpu_image, cpu) = run(KernelShape::Cpu);
    let (gpu_image, gpu_shaped) = run(KernelShape::Gpu);
    assert!(bits(&cpu_image) == bits(&gpu_image));
    let pixels = 96 * 40;
    assert_eq!(traced(&cpu), pixels, "the primary rays only");
    assert_eq!(cpu.features.effective_depth, 5);
    for kernel in [
        "find_intersection",
        "direct_light",
        "continue_ray",
        "indirect_light",
    ] {
        assert_eq!(invocations(&cpu, kernel), pixels, "{kernel}: the root's");
        assert_eq!(
            launches(&cpu, kernel),
            launches(&gpu_shaped, kernel),
            "{kernel}"
        );
    }
    assert_eq!(invocations(&gpu_shaped, "find_intersection"), 63 * pixels);
}

// One test per schedule, so that the harness runs them side by side: most of each is
// making pipelines, which one thread does (`common::one_test_per_schedule`).
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn both_shapes_give_the_same_bits_in_the_wavefront() {
    both_shapes_agree("wavefront");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn both_shapes_give_the_same_bits_in_the_megakernel() {
    both_shapes_agree("megakernel");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn both_shapes_give_the_same_bits_in_the_thesis_schedule() {
    both_shapes_agree("thesis");
}

#[test]
fn every_schedule_has_its_shape_test() {
    common::one_test_per_schedule(&["wavefront", "megakernel", "thesis"]);
}

#[test]
fn shapes_are_named_as_the_environment_names_them() {
    for shape in KernelShape::ALL {
        assert_eq!(shape.name().parse::<KernelShape>(), Ok(shape));
    }
    let refused = "vector".parse::<KernelShape>().unwrap_err();
    assert!(refused.contains("cpu or gpu"), "{refused}");
}

/// `PAPRSEK_KERNEL_SHAPE` asks the command for a shape, the profile says which ran, and a
/// value that names none is reported and ignored.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_environment_asks_the_cli_for_a_shape() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("p.json");
    let profile = |shape: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_paprsek"))
            .args([
                "profile",
                "scenes/thesis/time.txt",
                "--width",
                "16",
                "--height",
                "16",
            ])
            .args([
                "--repeat",
                "1",
                "--warmup",
                "0",
                "--json",
                common::arg(&json),
            ])
            .env("PAPRSEK_VALIDATION", "1")
            .env("PAPRSEK_KERNEL_SHAPE", shape)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", common::stderr(&out));
        let text = std::fs::read_to_string(&json).unwrap();
        let p: serde_json::Value = serde_json::from_str(&text).unwrap();
        (
            p["kernel_shape"].as_str().unwrap().to_owned(),
            common::stderr(&out),
        )
    };
    assert_eq!(profile("gpu").0, "gpu");
    assert_eq!(profile("cpu").0, "cpu");
    let (ran, said) = profile("vector");
    let device = renderer();
    assert_eq!(ran, KernelShape::of(device.device()).name());
    assert!(
        said.contains("PAPRSEK_KERNEL_SHAPE: `vector` is not a kernel shape: cpu or gpu"),
        "{said}"
    );
}
