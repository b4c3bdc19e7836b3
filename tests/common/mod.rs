//! Helpers shared by the tests: the GPU renderer they use, and the binary they run.
#![allow(dead_code)]

pub mod generated;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use paprsek::compare::{compare_floats, difference_image, FloatTolerance};
use paprsek::gpu::GpuRenderer;
use paprsek::image::is_non_finite_bits;
use paprsek::vk::{
    Context, ContextOptions, DescriptorKind, DeviceFeatures, PipelineCache, PipelineLayout,
    Recorder,
};
use paprsek::Image;

/// What opens the test device (`PAPRSEK_TEST_DEVICE`, default: the preferred one) with
/// `features`, the validation layer and its synchronization validation on: their errors
/// fail the test.
pub fn device_options(features: DeviceFeatures) -> ContextOptions {
    ContextOptions {
        device: std::env::var("PAPRSEK_TEST_DEVICE").ok(),
        validation: true,
        sync_validation: true,
        features,
        ..ContextOptions::default()
    }
}

/// What a GPU test says when there is no device to open.
fn no_device(e: impl std::fmt::Display) -> ! {
    panic!(
        "the GPU tests need a Vulkan device (lavapipe will do) and the validation layer: {e}\n\
         Run .ci/setup to install them, or set PAPRSEK_NO_GPU=1 to mark these tests as ignored."
    )
}

/// The test device (`device_options`) for the vk layer's own work.
pub fn context(features: DeviceFeatures) -> Context {
    Context::new(&device_options(features)).unwrap_or_else(|e| no_device(e))
}

/// What a test that runs kernels of its own needs: a context on the test device
/// (`context`), a pipeline layout of one storage buffer and push constants, a pipeline
/// cache and a recorder.
pub struct Kernels {
    pub ctx: Context,
    pub layout: std::sync::Arc<PipelineLayout>,
    pub cache: PipelineCache,
    pub recorder: Recorder,
}

impl Kernels {
    /// Opens the test device with `features`; the layout has `push_bytes` of push constants.
    pub fn open(features: DeviceFeatures, push_bytes: u32) -> Kernels {
        let ctx = context(features);
        let layout =
            PipelineLayout::new(&ctx, &[DescriptorKind::StorageBuffer], push_bytes).unwrap();
        let cache = PipelineCache::new(&ctx).unwrap();
        let recorder = Recorder::new(&ctx).unwrap();
        Kernels {
            ctx,
            layout,
            cache,
            recorder,
        }
    }
}

/// A renderer on the test device (`device_options`). Without a device the test fails with
/// the fix; `PAPRSEK_NO_GPU=1` marks GPU tests as ignored instead.
pub fn renderer() -> GpuRenderer {
    match GpuRenderer::new(&device_options(DeviceFeatures::default())) {
        Ok(r) => {
            let d = r.device();
            eprintln!(
                "GPU tests on {} ({}), driver {} {}",
                d.name, d.kind, d.driver_name, d.driver_info
            );
            r
        }
        Err(e) => no_device(e),
    }
}

/// The scene's own depth at 160 pixels wide: the size GPU tests and goldens use.
pub fn reduced(scene: &paprsek::Scene) -> paprsek::RenderSettings {
    let file = scene.settings();
    paprsek::RenderSettings {
        width: 160,
        height: 160 * file.height / file.width,
        depth: file.depth,
    }
}

/// The image's channel values as bit patterns, for exact comparisons.
pub fn bits(image: &Image) -> Vec<u32> {
    image.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}

/// Where failing tests leave their images.
pub fn failure_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("test-failures");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The GPU (float32) against the CPU reference (float64), per channel of the linear float
/// image, unclamped: within 0.1% of the reference value or 1e-4, whichever is larger. At
/// this bound every case of the suite has at most 0.036% of its pixels outside it on
/// lavapipe with the robust methods (docs/testing.md has the measurements); the few
/// outliers are single pixels where one path of the ray tree meets another object.
pub const GPU_TOLERANCE: FloatTolerance = FloatTolerance {
    relative: 1e-3,
    floor: 1e-4,
};

/// Pixels allowed outside [`GPU_TOLERANCE`]: 0.05%.
pub const MAX_OUTLIERS: f64 = 0.0005;

/// Asserts the GPU image matches the CPU reference on the linear float values: at most
/// [`MAX_OUTLIERS`] of the pixels outside [`GPU_TOLERANCE`], no NaN or Inf (by bit
/// pattern). On failure writes both images (PFM, lossless) and their difference under
/// target/test-failures/ and names them.
#[track_caller]
pub fn assert_matches_reference(name: &str, cpu: &Image, gpu: &Image) {
    let c = compare_floats(cpu, gpu, GPU_TOLERANCE).unwrap();
    let allowed = MAX_OUTLIERS;
    let ok = c.non_finite == (0, 0) && c.outlier_fraction() <= allowed;
    if !ok {
        let dir = failure_dir();
        let paths = [("cpu", "pfm"), ("gpu", "pfm"), ("difference", "png")]
            .map(|(kind, ext)| dir.join(format!("{name}-{kind}.{ext}")));
        // The GPU image may hold NaN, which no format writes: zero them for viewing.
        let viewable = Image {
            pixels: gpu
                .pixels
                .iter()
                .map(|p| p.map(|v| if is_non_finite_bits(v) { 0.0 } else { v }))
                .collect(),
            ..gpu.clone()
        };
        cpu.save(&paths[0]).unwrap();
        viewable.save(&paths[1]).unwrap();
        difference_image(cpu, &viewable, 8.0)
            .save(&paths[2])
            .unwrap();
        panic!(
            "{name}: GPU differs from the CPU reference: {} of {} pixels ({:.4}%, at most \
             {:.4}%) outside {GPU_TOLERANCE:?}; NaN/Inf values (CPU, GPU) {:?}; the worst \
             pixel {:?}; largest difference {}.\n  look at: {}\n  {}\n  {}",
            c.outliers,
            c.pixels,
            100.0 * c.outlier_fraction(),
            100.0 * allowed,
            c.non_finite,
            c.worst,
            c.max_difference,
            paths[0].display(),
            paths[1].display(),
            paths[2].display()
        );
    }
    eprintln!(
        "{name}: {} of {} pixels ({:.4}%) outside the tolerance; largest difference within \
         it {:.2e}",
        c.outliers,
        c.pixels,
        100.0 * c.outlier_fraction(),
        c.max_difference_within
    );
}

/// Runs the binary with the validation layer on, as the whole suite does.
pub fn paprsek(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(args)
        .env("PAPRSEK_VALIDATION", "1")
        .output()
        .expect("the paprsek binary runs")
}

/// A path as a command-line argument (the tests' paths are UTF-8).
pub fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A sphere of the scene model, for tests that build scenes in code.
pub fn sphere(
    center: glam::DVec3,
    radius: f64,
    color: glam::DVec3,
    material: usize,
) -> paprsek::scene::Sphere {
    paprsek::scene::Sphere {
        center,
        radius,
        color,
        material,
    }
}

/// A triangle of the scene model, vertices in winding order.
pub fn triangle(
    a: glam::DVec3,
    b: glam::DVec3,
    c: glam::DVec3,
    color: glam::DVec3,
    material: usize,
) -> paprsek::scene::Triangle {
    paprsek::scene::Triangle {
        vertices: [a, b, c],
        color,
        material,
        normals: None,
    }
}

/// With `PAPRSEK_SEED_CORPUS=FOLDER` set, keeps `input` as a fuzzing seed in
/// `FOLDER/TARGET/` (named by its hash): how `fuzz/seed` turns every malformed input the
/// tests try into the fuzzer's starting corpus. Does nothing otherwise.
pub fn record_seed(target: &str, input: &[u8]) {
    use std::hash::{Hash, Hasher};
    let Some(root) = std::env::var_os("PAPRSEK_SEED_CORPUS") else {
        return;
    };
    let dir = Path::new(&root).join(target);
    std::fs::create_dir_all(&dir).expect("making the seed folder");
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    input.hash(&mut hasher);
    std::fs::write(dir.join(format!("test-{:016x}", hasher.finish())), input)
        .expect("writing a seed");
}

/// The scene's own aspect and depth at `width` pixels wide.
pub fn small(scene: &paprsek::Scene, width: u32) -> paprsek::RenderSettings {
    let file = scene.settings();
    paprsek::RenderSettings {
        width,
        height: (width * file.height / file.width).max(1),
        depth: file.depth,
    }
}

/// Orders named scenes so that those calling for the same effects to the same depth lie
/// side by side: they share their pipelines, and next to each other they still find them
/// kept, where lavapipe compiles every specialization anew (most of a GPU test's time).
pub fn side_by_side_by_effects(scenes: &mut [(String, paprsek::Scene, paprsek::RenderSettings)]) {
    scenes.sort_by_key(|(_, scene, settings)| {
        let f = paprsek::scene::Features::of(scene, settings, paprsek::scene::DEFAULT_CUTOFF);
        (
            f.reflection,
            f.refraction,
            f.shadows,
            f.specular,
            f.effective_depth,
        )
    });
}

/// Every scene under scenes/ (the meshes' OBJ files resolved).
pub fn committed_scenes() -> Vec<(String, paprsek::Scene)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut paths = Vec::new();
    let mut dirs = vec![root];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "txt") {
                paths.push(path);
            }
        }
    }
    paths.sort();
    assert!(paths.len() >= 20, "only {} scenes found", paths.len());
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, paprsek::scene::parse_file(&p).unwrap().scene)
        })
        .collect()
}

/// Holds a test file's per-schedule tests to the schedules there are: a GPU test that
/// covers every schedule is one test per schedule (so that the harness runs two side by
/// side, most of each being pipelines that one thread makes), and a new schedule must get
/// its own.
pub fn one_test_per_schedule(tested: &[&str]) {
    let mut tested = tested.to_vec();
    tested.sort_unstable();
    let mut schedules: Vec<&str> = paprsek::gpu::SCHEDULES
        .iter()
        .copied()
        .filter(|&s| s != "auto")
        .collect();
    schedules.sort_unstable();
    assert_eq!(tested, schedules, "a test per schedule");
}
