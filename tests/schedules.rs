//! What the megakernel and wavefront schedules add over the thesis's: depths to 64, queues
//! that grow when a tree branches more than planned, the effects analysis driving the
//! kernels, and the same bits whatever the tiling. On the test device (lavapipe in CI),
//! with the validation layer on.

mod common;

use common::{assert_matches_reference, bits, renderer};
use paprsek::scene::{parse_str, RenderSettings, Scene};
use paprsek::trace;

/// Two spheres in front of a wall of two triangles, lit by two lights: `reflection` (of
/// everything) and `transparency` (of the spheres) choose how the tree branches.
fn scene(reflection: f64, transparency: f64, depth: u32) -> Scene {
    let text = format!(
        "scene file version 1.0\nNumber of lights: 2\nNumber of objects: 4\n\
         Number of materials: 2\n\
         <Camera>\n position: 0, 0, 6\n direction: 0, 0, -1\n up direction: 0, 1, 0\n\
         right direction: 1, 0, 0\n zoom: 48\n<end>\n\
         <Screen>\n width: 48\n height: 40\n depth: {depth}\n<end>\n\
         <Material>\n shininess: 20\n specular: 50\n reflection: {reflection}\n\
         refraction: 1.5\n transparency: {transparency}\n<end>\n\
         <Material>\n shininess: 1\n specular: 0\n reflection: {reflection}\n refraction: 1\n\
         transparency: 0\n<end>\n\
         <Light>\n position: 3, 4, 5\n color: 1, 1, 1\n<end>\n\
         <Light>\n position: -4, 2, 3\n color: 0.5, 0.6, 0.7\n<end>\n\
         <Sphere>\n position: 0, 0, 0\n radius: 1\n color: 0.9, 0.3, 0.2\n material: 1\n<end>\n\
         <Sphere>\n position: 1.5, 0.5, -1\n radius: 0.7\n color: 0.2, 0.8, 0.3\n material: 1\n<end>\n\
         <Triangle>\n vertices: -5, -3, -3; 5, -3, -3; 5, 4, -3\n\
         color: 0.6, 0.6, 0.9\n material: 2\n<end>\n\
         <Triangle>\n vertices: -5, -3, -3; 5, 4, -3; -5, 4, -3\n\
         color: 0.6, 0.6, 0.9\n material: 2\n<end>\n"
    );
    parse_str(&text, "schedules test").unwrap().scene
}

/// Two mirrors facing each other, and a lit sphere between them: a ray that starts between
/// them bounces to any depth, and with `reflection` 1 no cutoff stops it.
fn facing_mirrors(depth: u32, reflection: f64) -> Scene {
    let text = format!(
        "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 5\n\
         Number of materials: 2\n\
         <Camera>\n position: 0, 0, 0.5\n direction: 0.3, 0, -1\n up direction: 0, 1, 0\n\
         right direction: 1, 0, 0.3\n zoom: 40\n<end>\n\
         <Screen>\n width: 48\n height: 32\n depth: {depth}\n<end>\n\
         <Material>\n shininess: 1\n specular: 0\n reflection: {reflection}\n refraction: 1\n\
         transparency: 0\n<end>\n\
         <Material>\n shininess: 10\n specular: 30\n reflection: 0\n refraction: 1\n\
         transparency: 0\n<end>\n\
         <Light>\n position: 0, 3, 0\n color: 1, 1, 1\n<end>\n\
         <Triangle>\n vertices: -10, -10, -2; 10, -10, -2; 10, 10, -2\n\
         color: 1, 1, 1\n material: 1\n<end>\n\
         <Triangle>\n vertices: -10, -10, -2; 10, 10, -2; -10, 10, -2\n\
         color: 1, 1, 1\n material: 1\n<end>\n\
         <Triangle>\n vertices: -10, -10, 2; 10, 10, 2; 10, -10, 2\n\
         color: 1, 1, 1\n material: 1\n<end>\n\
         <Triangle>\n vertices: -10, -10, 2; -10, 10, 2; 10, 10, 2\n\
         color: 1, 1, 1\n material: 1\n<end>\n\
         <Sphere>\n position: 0.5, -0.3, 0\n radius: 0.4\n color: 0.9, 0.5, 0.1\n material: 2\n<end>\n"
    );
    parse_str(&text, "facing mirrors").unwrap().scene
}

/// The camera inside two concentric spheres of mirroring glass: every ray splits in two
/// at every hit, and most of both halves stay inside to split again.
fn nested_glass(depth: u32) -> Scene {
    let text = format!(
        "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 3\n\
         Number of materials: 2\n\
         <Camera>\n position: 0, 0, 0\n direction: 0, 0, -1\n up direction: 0, 1, 0\n\
         right direction: 1, 0, 0\n zoom: 20\n<end>\n\
         <Screen>\n width: 32\n height: 24\n depth: {depth}\n<end>\n\
         <Material>\n shininess: 10\n specular: 40\n reflection: 0.4\n refraction: 1.4\n\
         transparency: 0.8\n<end>\n\
         <Material>\n shininess: 1\n specular: 0\n reflection: 0\n refraction: 1\n\
         transparency: 0\n<end>\n\
         <Light>\n position: 0.5, 2, 0\n color: 1, 1, 1\n<end>\n\
         <Sphere>\n position: 0, 0, 0\n radius: 1\n color: 0.8, 0.9, 1\n material: 1\n<end>\n\
         <Sphere>\n position: 0, 0, 0\n radius: 3\n color: 0.9, 0.8, 0.7\n material: 1\n<end>\n\
         <Sphere>\n position: 0, -1.8, -1\n radius: 0.5\n color: 0.3, 0.9, 0.3\n material: 2\n<end>\n"
    );
    parse_str(&text, "nested glass").unwrap().scene
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn facing_mirrors_render_at_depth_64_and_the_thesis_schedule_refuses() {
    let scene = facing_mirrors(64, 1.0);
    let settings = scene.settings();
    let (reference, counts) = trace::render_counted(&scene, &settings);
    assert_eq!(
        counts.levels.len(),
        65,
        "rays reach level 64: {:?}",
        counts.levels
    );
    for schedule in ["megakernel", "wavefront", "auto"] {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
        assert_eq!(profile.features.effective_depth, 64);
        assert_matches_reference(&format!("mirrors-64-{schedule}"), &reference, &image);
        assert_eq!(profile.rays.levels.len(), 65, "{schedule}");
    }
    let err = renderer()
        .with_schedule("thesis")
        .unwrap()
        .render_profiled(&scene, &settings)
        .unwrap_err();
    assert!(
        err.is_bad_input() && err.to_string().contains("go to 64"),
        "{err}"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn wavefront_queues_grow_when_the_tree_branches_more_than_planned() {
    // Glass that also mirrors, at depth 6 and no cutoff: a pixel can have 2^6 rays at the
    // last level, and the first plan gives each queue 2 per pixel.
    let scene = nested_glass(6);
    let settings = scene.settings();
    let cpu = trace::CpuReference {
        cutoff: 0.0,
        ..Default::default()
    };
    let (reference, _) = trace::render_with(&scene, &settings, cpu, &|| {});
    let mut gpu = renderer()
        .with_schedule("wavefront")
        .unwrap()
        .with_cutoff(0.0);
    let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
    assert!(profile.features.branching);
    assert!(
        profile.regrown > 0 && profile.plan.queue_rays_per_pixel > 2,
        "the queues should have grown: {:?}",
        profile.plan
    );
    assert_matches_reference("wavefront-grown", &reference, &image);
    // Fixed-point sums: the same bits again, and with the frame cut into tiles.
    let (again, _) = gpu.render_profiled(&scene, &settings).unwrap();
    assert_eq!(bits(&image), bits(&again));
    let (tiled, many) = renderer()
        .with_schedule("wavefront")
        .unwrap()
        .with_cutoff(0.0)
        .with_stack_budget(2 << 20)
        .render_profiled(&scene, &settings)
        .unwrap();
    assert!(many.plan.tiles > 1, "{:?}", many.plan);
    assert_eq!(bits(&image), bits(&tiled), "tiling must not change a bit");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_matte_scene_traces_only_depth_zero_whatever_depth_is_asked() {
    let scene = scene(0.0, 0.0, 8);
    let settings = scene.settings();
    let flat = RenderSettings {
        depth: 0,
        ..settings
    };
    for schedule in ["thesis", "megakernel", "wavefront"] {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let (deep, deep_profile) = gpu.render_profiled(&scene, &settings).unwrap();
        let (shallow, shallow_profile) = gpu.render_profiled(&scene, &flat).unwrap();
        assert_eq!(deep_profile.features.effective_depth, 0, "{schedule}");
        assert!(!deep_profile.features.reflection && !deep_profile.features.refraction);
        assert_eq!(
            deep_profile.launches, shallow_profile.launches,
            "{schedule}: depth 8 launches what depth 0 does"
        );
        assert_eq!(bits(&deep), bits(&shallow), "{schedule}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_cutoff_stops_faint_rays_in_every_renderer_alike() {
    // Mirrors of reflection 0.5: the cutoff 1/16 keeps levels 1 to 4 (0.5^4 = 1/16).
    let scene = facing_mirrors(10, 0.5);
    let settings = scene.settings();
    let cutoff = 1.0 / 16.0;
    let cpu = trace::CpuReference {
        cutoff,
        ..Default::default()
    };
    let (reference, counts) = trace::render_with(&scene, &settings, cpu, &|| {});
    assert_eq!(counts.levels.len(), 5, "{:?}", counts.levels);
    for schedule in ["thesis", "megakernel", "wavefront"] {
        let mut gpu = renderer()
            .with_schedule(schedule)
            .unwrap()
            .with_cutoff(cutoff);
        let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
        assert_eq!(profile.features.effective_depth, 4, "{schedule}");
        assert_matches_reference(&format!("cutoff-{schedule}"), &reference, &image);
        assert_eq!(profile.rays.levels.len(), 5, "{schedule}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn full_hd_at_depth_64_renders_with_both_stream_schedules() {
    let scene = paprsek::scene::parse_file("scenes/bench/facing-mirrors.txt".as_ref())
        .unwrap()
        .scene;
    let settings = scene.settings();
    assert_eq!(
        (settings.width, settings.height, settings.depth),
        (1920, 1080, 64)
    );
    let (reference, counts) = trace::render_counted(&scene, &settings);
    assert_eq!(counts.levels.len(), 65);
    for schedule in ["megakernel", "wavefront"] {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
        eprintln!("{schedule}: {:?}", profile.plan);
        assert_eq!(image.non_finite_count(), 0, "NaN or Inf in a GPU image");
        assert_matches_reference(&format!("mirrors-1080p-{schedule}"), &reference, &image);
        assert_eq!(profile.rays.levels.len(), 65, "{schedule}");
    }
}
