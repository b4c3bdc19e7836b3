//! No silent truncation on any driver. llvmpipe caps an invocation's loop turns (Mesa's
//! `LP_MAX_TGSI_LOOP_ITERATIONS`) and leaves every loop past the cap without a word; a
//! picture that matches on NVIDIA can then be wrong on lavapipe (docs/gpu.md, "Loop
//! turns"). These tests measure the cap, check that the guard every kernel ends with sees
//! it, and hold every schedule, acceleration and precision to the CPU reference's rays (by
//! level and kind) and picture on scenes made to run long loops.

mod common;

use glam::DVec3;

use common::{renderer, sphere, triangle};
use paprsek::bvh::Accel;
use paprsek::constants::LOOP_GUARD_TURNS;
use paprsek::gpu::{loop_cap, Precision, SCHEDULES};
use paprsek::render::RayStats;
use paprsek::scene::{parse_file, Light, Material, Scene, Screen};
use paprsek::trace::{self, CpuReference};
use paprsek::vk::{DeviceFeatures, Recorder};
use paprsek::RenderSettings;

/// The cap of llvmpipe in Mesa 22.3 (`LP_MAX_TGSI_LOOP_ITERATIONS`).
const LLVMPIPE_CAP: u32 = 65_535;

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_probe_measures_the_drivers_cap_and_the_guard_sees_every_cut() {
    let ctx = common::context(DeviceFeatures::default());
    let mut recorder = Recorder::new(&ctx).unwrap();
    let cap = loop_cap::measure(&ctx, &mut recorder).unwrap();
    let driver = ctx.info.driver_name.clone();
    eprintln!("{} ({driver}): loop cap {:?}", ctx.info.name, cap.turns);
    if driver == "llvmpipe" {
        assert_eq!(
            cap.turns,
            Some(LLVMPIPE_CAP),
            "this Mesa caps loops elsewhere: update LLVMPIPE_CAP and docs/gpu.md"
        );
    }
    assert_eq!(cap.guard_saw_cut, cap.turns.is_some(), "{cap:?}");
    // Around the cap: the loop takes what it asks for below it, and the guard is quiet
    // exactly while its two turns are left. The probe's loop takes one turn more than it
    // counts: the one that finds it done (a SIMD vector's loop runs its last turn with
    // every lane masked off).
    let limit = cap.turns.unwrap_or(loop_cap::PROBE_TURNS);
    for asked in [1, 1000, limit - 3, limit - 2, limit - 1, limit, limit + 1] {
        let (taken, cut) = loop_cap::probe(&ctx, &mut recorder, asked).unwrap();
        eprintln!("asked {asked}: took {taken}, guard saw a cut: {cut}");
        match cap.turns {
            Some(cap) => {
                assert_eq!(taken, asked.min(cap), "asked {asked}");
                assert_eq!(cut, asked + 1 + LOOP_GUARD_TURNS > cap, "asked {asked}");
            }
            None => assert_eq!((taken, cut), (asked, false), "asked {asked}"),
        }
    }
    assert!(ctx.take_validation_errors().is_empty());
}

/// Whether the GPU's ray counts are the CPU's, level by level and kind by kind: within
/// 0.5% (float32 rounding moves a few rays across an edge), or 2 rays for small counts.
fn rays_agree(cpu: &RayStats, gpu: &RayStats) -> Result<(), String> {
    let levels = cpu.levels.len().max(gpu.levels.len());
    for level in 0..levels {
        let c = cpu.levels.get(level).copied().unwrap_or_default();
        let g = gpu.levels.get(level).copied().unwrap_or_default();
        for (kind, a, b) in [
            ("primary", c.primary, g.primary),
            ("shadow", c.shadow, g.shadow),
            ("reflected", c.reflected, g.reflected),
            ("refracted", c.refracted, g.refracted),
        ] {
            let allowed = (a as f64 * 0.005).max(2.0);
            if (a as f64 - b as f64).abs() > allowed {
                return Err(format!(
                    "level {level} {kind}: CPU {a}, GPU {b} (of {} and {} in all)",
                    cpu.total().total(),
                    gpu.total().total()
                ));
            }
        }
    }
    Ok(())
}

/// Renders `scene` at `settings` (cutoff 0: every ray the depth allows) in every schedule
/// that takes the depth, with and without the BVH, in both precisions where the device
/// has float64, and holds each frame to the CPU reference's rays and picture. Returns how
/// many frames the engine rendered again with the wavefront.
fn every_path_matches_the_reference(name: &str, scene: &Scene, settings: &RenderSettings) -> u32 {
    let cpu = |accel| {
        trace::render_with(
            scene,
            settings,
            CpuReference {
                cutoff: 0.0,
                accel,
                ..Default::default()
            },
            &|| {},
        )
    };
    let (cpu_image, cpu_rays) = cpu(Accel::Bvh);
    let mut rendered_again = 0;
    for schedule in SCHEDULES {
        // The thesis's schedule keeps the whole tree: it stops at depth 12.
        if schedule == "thesis" && settings.depth > 12 {
            continue;
        }
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let float64 = gpu.device().features.float64;
        for accel in [Accel::Bvh, Accel::None] {
            for precision in Precision::ALL {
                if precision == Precision::F64 && !float64 {
                    continue;
                }
                let options = gpu.options_mut();
                options.cutoff = 0.0;
                options.accel = accel;
                options.precision = precision;
                let label = format!("{name} {schedule} {accel:?} {precision}");
                let (image, profile) = gpu
                    .render_profiled(scene, settings)
                    .unwrap_or_else(|e| panic!("{label}: {e}"));
                if let Some(asked) = profile.instead_of {
                    eprintln!(
                        "{label}: the {asked} was cut short; {} instead",
                        profile.schedule
                    );
                    rendered_again += 1;
                }
                if let Err(why) = rays_agree(&cpu_rays, &profile.rays) {
                    panic!(
                        "{label} ({} schedule): rays differ: {why}",
                        profile.schedule
                    );
                }
                common::assert_matches_reference(&label, &cpu_image, &image);
            }
        }
    }
    rendered_again
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_knot_at_depth_24_traces_every_ray_in_every_schedule() {
    let scene = parse_file(std::path::Path::new("scenes/meshes/knot.txt"))
        .unwrap()
        .scene;
    let settings = RenderSettings {
        width: 48,
        height: 36,
        depth: 24,
    };
    every_path_matches_the_reference("knot", &scene, &settings);
}

/// A camera at `position` looking at `target`, up as near +y as it can be; `zoom` as the
/// scene format has it (the image plane's distance in pixels).
fn camera(position: DVec3, target: DVec3, zoom: f64) -> paprsek::scene::Camera {
    let direction = (target - position).normalize();
    let right = direction.cross(DVec3::Y).normalize();
    paprsek::scene::Camera {
        position,
        direction,
        up: right.cross(direction),
        right,
        zoom,
    }
}

/// `n` spheres on a grid in front of a mirror floor, a third of them glass: thousands of
/// objects for brute force, and a branching tree.
fn many_spheres(n: u32) -> Scene {
    let matte = Material {
        shininess: 20,
        specular: 30,
        reflection: 0.2,
        refraction: 1.0,
        transparency: 0.0,
    };
    let glass = Material {
        reflection: 0.1,
        refraction: 1.5,
        transparency: 0.8,
        ..matte
    };
    let mut scene = Scene {
        camera: camera(DVec3::new(0.0, 3.0, 12.0), DVec3::ZERO, 60.0),
        screen: Some(Screen {
            width: 64,
            height: 48,
            depth: 6,
        }),
        lights: vec![Light {
            position: DVec3::new(4.0, 10.0, 8.0),
            color: DVec3::ONE,
        }],
        spheres: Vec::new(),
        triangles: Vec::new(),
        materials: vec![matte, glass],
        meshes: Vec::new(),
    };
    let side = (n as f64).sqrt().ceil() as u32;
    for i in 0..n {
        let (x, z) = (i % side, i / side);
        let at = DVec3::new(
            -6.0 + 12.0 * f64::from(x) / f64::from(side),
            0.2 + 0.1 * f64::from(i % 3),
            -12.0 + 14.0 * f64::from(z) / f64::from(side),
        );
        let color = DVec3::new(0.3 + 0.7 * f64::from(x) / f64::from(side), 0.5, 0.8);
        scene
            .spheres
            .push(sphere(at, 0.12, color, usize::from(i % 3 == 0)));
    }
    scene
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn three_thousand_spheres_by_brute_force_trace_every_ray() {
    let scene = many_spheres(3000);
    every_path_matches_the_reference("3000 spheres", &scene, &scene.settings());
}

/// The corners of a square of half-size `r` at depth z, facing +z, as two triangles.
fn square(r: f64, z: f64, color: DVec3) -> [paprsek::scene::Triangle; 2] {
    let p = |x: f64, y: f64| DVec3::new(x, y, z);
    [
        triangle(p(-r, -r), p(r, -r), p(r, r), color, 0),
        triangle(p(-r, -r), p(r, r), p(-r, r), color, 0),
    ]
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn past_65535_objects_brute_force_still_finds_the_last_one() {
    // 70 000 small triangles off to the side, hidden from every ray, and then a visible
    // square: before brute force tested several objects a turn, every schedule on
    // llvmpipe stopped at object 65 535 and the square was never found.
    let mut scene = many_spheres(0);
    scene.screen = Some(Screen {
        width: 24,
        height: 16,
        depth: 0,
    });
    scene.camera = camera(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 20.0);
    scene.lights[0].position = DVec3::new(0.0, 0.0, 6.0);
    for i in 0..70_000 {
        let at = DVec3::new(100.0 + f64::from(i % 300), f64::from(i / 300), 0.0);
        let tiny = triangle(at, at + DVec3::X * 0.5, at + DVec3::Y * 0.5, DVec3::ONE, 0);
        scene.triangles.push(tiny);
    }
    scene
        .triangles
        .extend(square(1.0, 0.0, DVec3::new(0.2, 0.9, 0.3)));
    let settings = scene.settings();
    let (cpu, _) = trace::render_with(
        &scene,
        &settings,
        CpuReference {
            accel: Accel::None,
            ..Default::default()
        },
        &|| {},
    );
    let lit = |image: &paprsek::Image| image.pixels.iter().filter(|p| p[1] > 0.5).count();
    assert!(lit(&cpu) > 30, "the square is in view: {}", lit(&cpu));
    for schedule in SCHEDULES {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        gpu.options_mut().accel = Accel::None;
        let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
        let label = format!(
            "70 002 triangles by brute force, {schedule} ({})",
            profile.schedule
        );
        assert_eq!(lit(&image), lit(&cpu), "{label}");
        common::assert_matches_reference(&label, &cpu, &image);
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_fan_of_a_hundred_thousand_slivers_renders_whole_through_the_bvh() {
    // One OBJ face of 100 000 corners on a circle: a disc fanned into 99 998 slivers that
    // all meet at its first corner, whose boxes the tree cannot pull apart.
    let dir = tempfile::tempdir().unwrap();
    let corners = 100_000;
    let mut obj = String::new();
    for i in 0..corners {
        let a = std::f64::consts::TAU * f64::from(i) / f64::from(corners);
        obj.push_str(&format!("v {} {} 0\n", a.cos(), a.sin()));
    }
    obj.push('f');
    for i in 1..=corners {
        obj.push_str(&format!(" {i}"));
    }
    obj.push('\n');
    std::fs::write(dir.path().join("fan.obj"), obj).unwrap();
    let text = "scene file version 1.0\nNumber of lights: 1\nNumber of objects: 0\n\
        Number of materials: 1\n\
        <Camera>\n position: 0.2, -0.3, 2.5\n look at: 0, 0, 0\n up: 0, 1, 0\n field of view: 60\n<end>\n\
        <Screen>\n width: 80\n height: 80\n depth: 1\n<end>\n\
        <Material>\n shininess: 10\n specular: 20\n reflection: 0.3\n refraction: 1\n transparency: 0\n<end>\n\
        <Light>\n position: 1, 2, 4\n color: 1, 1, 1\n<end>\n\
        <Mesh>\n file: fan.obj\n color: 0.9, 0.6, 0.2\n material: 1\n<end>\n";
    std::fs::write(dir.path().join("fan.txt"), text).unwrap();
    let scene = parse_file(&dir.path().join("fan.txt")).unwrap().scene;
    assert_eq!(scene.triangles.len(), corners as usize - 2);
    let settings = scene.settings();
    let (cpu, cpu_rays) = trace::render_with(&scene, &settings, CpuReference::default(), &|| {});
    for schedule in SCHEDULES {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
        let label = format!("100 000-corner fan, {schedule} ({})", profile.schedule);
        if let Err(why) = rays_agree(&cpu_rays, &profile.rays) {
            panic!("{label}: rays differ: {why}");
        }
        common::assert_matches_reference(&label, &cpu, &image);
    }
}
