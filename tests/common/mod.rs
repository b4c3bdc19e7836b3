//! Helpers shared by the tests: the GPU renderer they use, and the binary they run.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use paprsek::compare::{compare, difference_image};
use paprsek::gpu::GpuRenderer;
use paprsek::vk::ContextOptions;
use paprsek::Image;

/// A renderer on the test device (`PAPRSEK_TEST_DEVICE`, default: the preferred one) with
/// the validation layer on: its errors fail the test. Without a device the test fails
/// with the fix; `PAPRSEK_NO_GPU=1` marks GPU tests as ignored instead.
pub fn renderer() -> GpuRenderer {
    let options = ContextOptions {
        device: std::env::var("PAPRSEK_TEST_DEVICE").ok(),
        validation: true,
    };
    match GpuRenderer::new(&options) {
        Ok(r) => {
            let d = r.device();
            eprintln!(
                "GPU tests on {} ({}), driver {} {}",
                d.name, d.kind, d.driver_name, d.driver_info
            );
            r
        }
        Err(e) => panic!(
            "the GPU tests need a Vulkan device (lavapipe will do) and the validation layer: {e}\n\
             Run .ci/setup to install them, or set PAPRSEK_NO_GPU=1 to mark these tests as ignored."
        ),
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

/// Asserts the GPU image matches the CPU reference: FLIP mean at most 0.01, at least 99.5%
/// of pixels within 2/255 in every channel, no NaN or Inf. On failure writes both images
/// and their difference under target/test-failures/ and names them.
#[track_caller]
pub fn assert_matches_reference(name: &str, cpu: &Image, gpu: &Image) {
    assert_eq!(
        gpu.non_finite_count(),
        0,
        "{name}: the GPU image has NaN or Inf values"
    );
    let c = compare(cpu, gpu, 2).unwrap();
    let ok = c.flip_mean <= 0.01 && c.fraction_within() >= 0.995;
    if !ok {
        let dir = failure_dir();
        let paths = ["cpu", "gpu", "difference"].map(|kind| dir.join(format!("{name}-{kind}.png")));
        cpu.save(&paths[0]).unwrap();
        gpu.save(&paths[1]).unwrap();
        difference_image(cpu, gpu, 8.0).save(&paths[2]).unwrap();
        panic!(
            "{name}: GPU differs from the CPU reference: FLIP mean {:.5} (at most 0.01), {:.3}% of \
             pixels within 2/255 (at least 99.5%), largest difference {}/255.\n  look at: {}\n  {}\n  {}",
            c.flip_mean,
            100.0 * c.fraction_within(),
            c.max_difference_8bit,
            paths[0].display(),
            paths[1].display(),
            paths[2].display()
        );
    }
    eprintln!(
        "{name}: FLIP mean {:.5}, {:.3}% within 2/255, largest difference {}/255",
        c.flip_mean,
        100.0 * c.fraction_within(),
        c.max_difference_8bit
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
