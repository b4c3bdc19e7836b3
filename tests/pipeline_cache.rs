//! The pipeline cache kept on disk between processes (`PAPRSEK_PIPELINE_CACHE`): written by
//! a process that compiled pipelines, read by the next, and a damaged or foreign file
//! passed over and replaced, never a failure; and the pipelines a process keeps, each made
//! once.

mod common;

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

use paprsek::gpu::pipeline_store;

/// `paprsek render` of a small frame, with validation and `env` (the cache's place).
fn render(env: &[(&str, &OsStr)], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args([
            "render",
            "scenes/thesis/example.txt",
            "--width",
            "16",
            "--height",
            "12",
        ])
        .arg("-o")
        .arg(out)
        .env("PAPRSEK_VALIDATION", "1")
        .envs(env.iter().copied())
        .output()
        .expect("the paprsek binary runs")
}

/// `render` with the cache in `cache`.
fn render_cached(cache: &Path, out: &Path) -> Output {
    render(&[("PAPRSEK_PIPELINE_CACHE", cache.as_os_str())], out)
}

/// The cache files in `dir`.
fn cache_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    files.retain(|p| {
        p.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("pipelines-")
    });
    files
}

fn assert_ok(run: &Output) {
    assert!(run.status.success(), "{}", common::stderr(run));
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_process_leaves_its_pipelines_for_the_next_and_survives_a_damaged_file() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let out = dir.path().join("a.pfm");
    assert_ok(&render_cached(&cache, &out));
    let files = cache_files(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    let stored = std::fs::read(&files[0]).unwrap();
    // At least the driver's header: lavapipe (Mesa 22.3) keeps nothing more.
    assert!(stored.starts_with(b"PAPRSEK\x01") && stored.len() >= 24 + 32);
    let first = std::fs::read(&out).unwrap();

    // Warm: the same picture, and the file is kept.
    assert_ok(&render_cached(&cache, &out));
    assert_eq!(std::fs::read(&out).unwrap(), first);

    // Truncated, one byte changed, or a whole file of another device's driver: passed over,
    // the same picture, and a whole file of this device's written again.
    let mut flipped = stored.clone();
    *flipped.last_mut().unwrap() ^= 0xff;
    let mut foreign = stored[..24 + 32].to_vec();
    foreign[24 + 8] ^= 0xff; // the vendor id in the driver's header
                             // Rewrapped with a right checksum, so that only the driver's header is wrong.
    let foreign = pipeline_store::wrap(&foreign[24..]);
    for damaged in [stored[..stored.len() / 2].to_vec(), flipped, foreign] {
        std::fs::write(&files[0], &damaged).unwrap();
        assert_ok(&render_cached(&cache, &out));
        assert_eq!(std::fs::read(&out).unwrap(), first);
        let again = std::fs::read(&files[0]).unwrap();
        assert!(again.starts_with(b"PAPRSEK\x01") && again.len() >= 24 + 32);
        assert_ne!(again, damaged, "a damaged file is replaced");
    }

    // `off`: no file at all.
    let none = dir.path().join("none");
    std::fs::create_dir_all(&none).unwrap();
    let run = render(
        &[
            ("PAPRSEK_PIPELINE_CACHE", OsStr::new("off")),
            ("XDG_CACHE_HOME", none.as_os_str()),
            ("HOME", none.as_os_str()),
        ],
        &out,
    );
    assert_ok(&run);
    // (Mesa keeps its own shader cache under XDG_CACHE_HOME; paprsek writes nothing.)
    assert!(!none.join("paprsek").exists() && cache_files(&none).is_empty());
}

/// A frame makes only the pipelines no earlier frame made: a pipeline is known by the
/// switches its kernel declares, so the wavefront at another depth makes none (no kernel
/// of it reads the depth), another offset method only `trace` (the one kernel that offsets
/// rays), and the first settings again none, with the first picture's bits.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_frame_makes_only_the_pipelines_it_does_not_find_kept() {
    let scene = paprsek::scene::parse_file("scenes/thesis/test.txt".as_ref())
        .unwrap()
        .scene;
    let mut gpu = common::renderer().with_schedule("wavefront").unwrap();
    let mut settings = common::small(&scene, 24);
    settings.depth = 2;
    let made = |gpu: &mut paprsek::gpu::GpuRenderer, settings: &paprsek::RenderSettings| {
        let before = gpu.pipelines_made();
        let (image, _) = gpu.render_profiled(&scene, settings).unwrap();
        (gpu.pipelines_made() - before, common::bits(&image))
    };
    let (first, picture) = made(&mut gpu, &settings);
    // test.txt's glass lets shadow rays through, so the shape that sorts their crossings
    // apart launches shadow_sorted.
    let sorts_apart = paprsek::gpu::KernelShape::of(gpu.device()).sorts_shadows_apart();
    assert_eq!(
        first,
        if sorts_apart { 5 } else { 4 },
        "generate, trace, shadow, (shadow_sorted) and resolve"
    );
    settings.depth = 3;
    assert_eq!(made(&mut gpu, &settings).0, 0, "another depth");
    gpu.options_mut().numerics.offset = paprsek::scene::OffsetMethod::Thesis;
    assert_eq!(made(&mut gpu, &settings).0, 1, "another offset method");
    gpu.options_mut().numerics.offset = paprsek::scene::OffsetMethod::Robust;
    settings.depth = 2;
    let (again, same) = made(&mut gpu, &settings);
    assert_eq!(again, 0, "the first settings again");
    assert!(same == picture, "the first settings' picture changed");
}

/// A pipeline no launch of the frame uses is not made: in a scene whose every surface
/// stops light, no shadow ray crosses one and goes on, so the wavefront has no crossings
/// to sort (no shadow_sorted), and without lights no shadow rays at all (no shadow). The
/// pictures and ray counts are still the CPU reference's.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_frame_makes_no_pipeline_it_does_not_launch() {
    let lit = paprsek::scene::parse_file("scenes/bench/time-matte.txt".as_ref())
        .unwrap()
        .scene;
    let mut dark = lit.clone();
    dark.lights.clear();
    for (scene, wanted, what) in [
        (&lit, 4, "generate, trace, shadow and resolve"),
        (&dark, 3, "generate, trace and resolve"),
    ] {
        let settings = common::small(scene, 24);
        let mut gpu = common::renderer().with_schedule("wavefront").unwrap();
        let (image, profile) = gpu.render_profiled(scene, &settings).unwrap();
        assert_eq!(gpu.pipelines_made(), wanted, "{what}");
        let launches = |k: &str| profile.launches.iter().find(|l| l.0 == k).map(|l| l.1);
        assert_eq!(launches("shadow_sorted"), Some(0), "{what}");
        let recorded: usize = profile.launches.iter().map(|l| l.1).sum();
        assert_eq!(
            recorded as u64, profile.plan.launches,
            "{what}: the plan's launches"
        );
        let (reference, counts) = paprsek::trace::render_counted(scene, &settings);
        common::assert_matches_reference(&format!("unlaunched-{wanted}"), &reference, &image);
        assert_eq!(profile.rays, counts, "{what}");
    }
}
