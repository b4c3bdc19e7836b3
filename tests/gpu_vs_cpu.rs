//! The Vulkan backend against the CPU reference on every scene, on the test device
//! (lavapipe in CI), with the validation layer on.

mod common;

use common::{assert_matches_reference, bits, reduced, renderer};
use paprsek::gpu::layout::Binding;
use paprsek::gpu::thesis::walk::{launches_per_tile, ThesisKernel};
use paprsek::gpu::SCHEDULES;
use paprsek::render::RayStats;
use paprsek::scene::generate::{generate, GenerateOptions};
use paprsek::scene::{parse_file, RenderSettings, Scene, DEFAULT_CUTOFF};
use paprsek::trace;

fn load(path: &str) -> Scene {
    parse_file(path.as_ref()).unwrap().scene
}

fn scene_files() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir("scenes/thesis")
        .unwrap()
        .map(|e| e.unwrap().path().to_str().unwrap().to_owned())
        .filter(|p| p.ends_with(".txt"))
        .collect();
    files.sort();
    files
}

/// The schedules `--schedule` names, `auto` last.
fn schedules() -> Vec<&'static str> {
    let mut names: Vec<&str> = SCHEDULES.iter().copied().filter(|&s| s != "auto").collect();
    names.push("auto");
    names
}

/// Every schedule gives the CPU reference's picture, with and without the cutoff, and
/// counts the same rays, level by level (float32 may turn a few hits at edges).
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn every_schedule_matches_the_cpu_reference_on_every_scene() {
    let files = scene_files();
    assert!(files.len() >= 7);
    for cutoff in [0.0, DEFAULT_CUTOFF] {
        let mut gpus: Vec<_> = schedules()
            .into_iter()
            .map(|s| (s, renderer().with_schedule(s).unwrap().with_cutoff(cutoff)))
            .collect();
        for file in &files {
            let scene = load(file);
            let settings = reduced(&scene);
            let name = std::path::Path::new(file)
                .file_stem()
                .unwrap()
                .to_str()
                .unwrap()
                .to_owned();
            let cpu = trace::CpuReference {
                cutoff,
                ..Default::default()
            };
            let (reference, counts) = trace::render_with(&scene, &settings, cpu, &|| {});
            for (schedule, gpu) in &mut gpus {
                let label = format!("{name}-{schedule}-cutoff{cutoff}");
                let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
                assert_matches_reference(&label, &reference, &image);
                assert_eq!(profile.plan.tiles, 1, "{label}");
                assert_rays_match(&label, &profile.rays, &counts, settings.pixel_count());
            }
        }
    }
}

/// The other committed scenes under every schedule, without the cutoff, at 160 pixels wide
/// or less: the benchmarks' own against the CPU reference; the numerical hard cases, whose
/// float32 limits `tests/hard_cases.rs` judges case by case (a sphere of radius 1e20 is
/// beyond float32's squares), against the megakernel, so every schedule meets what the
/// hard-case tests hold the default renderer to.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn every_schedule_matches_the_cpu_reference_on_the_other_committed_scenes() {
    let mut files: Vec<String> = ["scenes/hard", "scenes/bench"]
        .iter()
        .flat_map(|dir| std::fs::read_dir(dir).unwrap())
        .map(|e| e.unwrap().path().to_str().unwrap().to_owned())
        .filter(|p| p.ends_with(".txt"))
        .collect();
    files.sort();
    assert!(files.len() >= 19, "{files:?}");
    let mut gpus: Vec<_> = schedules()
        .into_iter()
        .map(|s| (s, renderer().with_schedule(s).unwrap().with_cutoff(0.0)))
        .collect();
    let cpu = trace::CpuReference {
        cutoff: 0.0,
        ..Default::default()
    };
    for file in &files {
        let scene = load(file);
        let file_settings = scene.settings();
        let settings = if file_settings.width > 160 {
            reduced(&scene)
        } else {
            file_settings
        };
        let (mut reference, mut counts) = trace::render_with(&scene, &settings, cpu, &|| {});
        if file.starts_with("scenes/hard") {
            let (image, profile) = gpus[0].1.render_profiled(&scene, &settings).unwrap();
            (reference, counts) = (image, profile.rays);
        }
        for (schedule, gpu) in &mut gpus {
            if *schedule == "thesis" && settings.depth > paprsek::gpu::thesis::MAX_THESIS_DEPTH {
                continue;
            }
            let label = format!("{file}-{schedule}");
            let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
            assert_matches_reference(&label, &reference, &image);
            assert_rays_match(&label, &profile.rays, &counts, settings.pixel_count());
        }
    }
}

/// The GPU's ray counts against the CPU's, kind by kind and level by level.
fn assert_rays_match(label: &str, gpu: &RayStats, cpu: &RayStats, pixels: usize) {
    assert_eq!(gpu.total().primary, pixels as u64, "{label}");
    assert_eq!(
        gpu.levels.len(),
        cpu.levels.len(),
        "{label}: levels GPU {:?}, CPU {:?}",
        gpu.levels,
        cpu.levels
    );
    for (level, (g, c)) in gpu.levels.iter().zip(&cpu.levels).enumerate() {
        for (kind, gpu, cpu) in [
            ("primary", g.primary, c.primary),
            ("shadow", g.shadow, c.shadow),
            ("reflected", g.reflected, c.reflected),
            ("refracted", g.refracted, c.refracted),
        ] {
            let allowed = (0.005 * cpu as f64).max(2.0);
            assert!(
                gpu.abs_diff(cpu) as f64 <= allowed,
                "{label}: level {level} {kind} rays: GPU {gpu}, CPU {cpu}"
            );
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn generated_scenes_match_the_cpu_reference() {
    let mut gpu = renderer();
    for (objects, lights, spheres_only) in [(111, 3, false), (50, 3, true), (20, 1, false)] {
        let scene = generate(&GenerateOptions {
            objects,
            lights,
            spheres_only,
            settings: RenderSettings {
                width: 128,
                height: 128,
                depth: 4,
            },
            seed: 5,
        })
        .unwrap();
        let settings = scene.settings();
        let (image, _) = gpu.render_profiled(&scene, &settings).unwrap();
        let name = format!("generated-{objects}-{lights}-{spheres_only}");
        assert_matches_reference(&name, &trace::render(&scene, &settings), &image);
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn depth_zero_and_deep_trees_match_too() {
    let mut gpu = renderer();
    let scene = load("scenes/thesis/test.txt");
    for depth in [0, 1, 8] {
        let settings = RenderSettings {
            width: 96,
            height: 84,
            depth,
        };
        let (image, _) = gpu.render_profiled(&scene, &settings).unwrap();
        assert_matches_reference(
            &format!("test-depth{depth}"),
            &trace::render(&scene, &settings),
            &image,
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_small_memory_budget_splits_the_frame_into_tiles_with_the_same_result() {
    let scene = load("scenes/thesis/time.txt");
    let settings = RenderSettings {
        width: 150,
        height: 150,
        depth: 4,
    };
    let thesis = || renderer().with_schedule("thesis").unwrap();
    let (whole, one) = thesis().render_profiled(&scene, &settings).unwrap();
    // At depth 4 a pixel needs 5 x 48 + 9 x 16 + 12 = 396 bytes: 1 MiB holds 2647 pixels,
    // so tiles of 2624 (a multiple of 64), 9 of them for 22 500 pixels.
    let (tiled, many) = thesis()
        .with_stack_budget(1 << 20)
        .render_profiled(&scene, &settings)
        .unwrap();
    assert_eq!(one.plan.tiles, 1);
    assert_eq!((many.plan.tiles, many.plan.tile_pixels), (9, 2624));
    assert_eq!(
        bits(&whole),
        bits(&tiled),
        "tiling must not change a single bit"
    );
    // Every tile walks the whole tree: the recording says what it launched.
    let launches = |p: &paprsek::gpu::FrameProfile| {
        p.launches
            .iter()
            .find(|(k, _)| *k == "find_intersection")
            .unwrap()
            .1 as u64
    };
    let per_tile = launches_per_tile(ThesisKernel::FindIntersection, 4);
    assert_eq!(launches(&one), per_tile);
    assert_eq!(launches(&many), 9 * per_tile);
    if !many.dispatches.is_empty() {
        let tiles_timed: std::collections::BTreeSet<u32> =
            many.dispatches.iter().map(|d| d.tile).collect();
        assert_eq!(tiles_timed.len(), 9, "every tile's launches are timed");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn full_hd_at_depth_six_renders_by_tiling_on_this_device() {
    let scene = load("scenes/thesis/example.txt");
    let settings = RenderSettings {
        width: 1920,
        height: 1080,
        depth: 6,
    };
    let mut gpu = renderer().with_schedule("thesis").unwrap();
    let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
    eprintln!("1920x1080 depth 6: {:?}", profile.plan);
    let range = u64::from(gpu.device().max_storage_buffer_range);
    assert!(
        profile.plan.bytes(Binding::HitStack) <= range
            && profile.plan.bytes(Binding::ColorStack) <= range
    );
    assert_matches_reference(
        "example-1080p-depth6",
        &trace::render(&scene, &settings),
        &image,
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn timestamps_cover_every_launch_and_add_up() {
    let mut gpu = renderer().with_schedule("thesis").unwrap().with_cutoff(0.0);
    let scene = load("scenes/thesis/house0.txt");
    let depth = 3;
    let (_, profile) = gpu
        .render_profiled(
            &scene,
            &RenderSettings {
                width: 64,
                height: 48,
                depth,
            },
        )
        .unwrap();
    if !gpu.device().has_timestamps() {
        assert!(profile.frame_ms.is_none() && profile.dispatches.is_empty());
        return;
    }
    let frame = profile.frame_ms.unwrap();
    let totals = profile.kernel_totals();
    assert_eq!(
        totals.iter().map(|t| t.0).collect::<Vec<_>>(),
        ThesisKernel::ALL.map(|k| k.name()),
        "the schedule's kernels, in its order"
    );
    for (name, _, launches) in totals {
        let kernel = ThesisKernel::from_name(name).unwrap();
        assert_eq!(launches as u64, launches_per_tile(kernel, depth), "{name}");
    }
    // One timing per launch, and the launches (serial, barriers between) fit in the frame.
    assert_eq!(
        profile.dispatches.len() as u64,
        paprsek::gpu::thesis::launches_per_tile(depth)
    );
    let sum: f64 = profile.dispatches.iter().map(|d| d.ms).sum();
    assert!(
        sum <= frame * (1.0 + 1e-9) && frame > 0.0,
        "kernels {sum} ms, frame {frame} ms"
    );
    for pair in profile.dispatches.windows(2) {
        assert!(
            pair[1].start_ms >= pair[0].start_ms + pair[0].ms - 1e-6,
            "launches overlap: {pair:?}"
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn depths_beyond_the_full_tree_limit_are_refused() {
    // Without the cutoff, example's mirrors reach depth 13.
    let mut gpu = renderer().with_schedule("thesis").unwrap().with_cutoff(0.0);
    let scene = load("scenes/thesis/example.txt");
    let err = gpu
        .render_profiled(
            &scene,
            &RenderSettings {
                width: 8,
                height: 8,
                depth: 13,
            },
        )
        .unwrap_err();
    assert!(
        err.is_bad_input() && err.to_string().contains("depths up to 12"),
        "{err}"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn every_schedule_is_deterministic() {
    let scene = load("scenes/thesis/house2.txt");
    let settings = RenderSettings {
        width: 120,
        height: 90,
        depth: 3,
    };
    for schedule in schedules() {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let (first, _) = gpu.render_profiled(&scene, &settings).unwrap();
        let (second, _) = gpu.render_profiled(&scene, &settings).unwrap();
        assert_eq!(bits(&first), bits(&second), "{schedule}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_frame_left_on_the_device_is_the_rendered_one() {
    // What `paprsek view` presents: the frame kept in device memory, tiles and all, read
    // back on request, is render's frame bit for bit, and so matches the CPU reference.
    let scene = load("scenes/thesis/time.txt");
    let settings = RenderSettings {
        width: 150,
        height: 150,
        depth: 4,
    };
    let (reference, _) = trace::render_with(&scene, &settings, Default::default(), &|| {});
    for schedule in schedules() {
        // The thesis schedule in nine tiles (a_small_memory_budget_... above), the others
        // in one.
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        if schedule == "thesis" {
            gpu = gpu.with_stack_budget(1 << 20);
        }
        let prepared = gpu.prepare(&scene).unwrap();
        let (host, _) = gpu.render_prepared(&prepared, &settings).unwrap();
        let (frame, profile) = gpu.render_on_device(&prepared, &settings).unwrap();
        assert_eq!((frame.width, frame.height), (150, 150));
        let downloaded = gpu.download(&frame).unwrap();
        assert_eq!(bits(&host), bits(&downloaded), "{schedule}");
        assert_matches_reference(&format!("device-frame-{schedule}"), &reference, &downloaded);
        if schedule == "thesis" {
            assert_eq!(profile.plan.tiles, 9);
        }
    }
}
