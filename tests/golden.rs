//! Golden images: every scene in scenes/thesis/, rendered small by the Vulkan backend,
//! against the PNG blessed under tests/golden/, with per-driver expectations (as wgpu
//! keeps them): the driver and device the goldens were blessed on (tests/golden/blessed.txt)
//! must reproduce every 8-bit value exactly; any other driver must stay within FLIP
//! bounds. Re-bless with `PAPRSEK_BLESS=1 cargo test --release --test golden`.

mod common;

use std::path::{Path, PathBuf};

use paprsek::compare::{compare, flip_image, Comparison};
use paprsek::scene::parse_file;
use paprsek::Image;

/// The thresholds a render on a driver other than the blessing one must meet. Other
/// drivers round float32 differently: the bound is what the CPU reference (f64) against
/// lavapipe gives on the hardest scene (test.txt, depth 6: FLIP mean 0.001, 99th percentile
/// 0.019), with room to spare. docs/testing.md lists the drivers.
const FLIP_MEAN: f32 = 0.01;
const FLIP_P99: f32 = 0.1;

/// Where the goldens were blessed: the device name (llvmpipe's names its vector width,
/// which follows the host CPU's features) and the driver. llvmpipe's generated code can
/// differ with either, so only a match is held to exact equality.
fn blessed_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/blessed.txt")
}

fn device_line(gpu: &paprsek::gpu::GpuRenderer) -> [String; 2] {
    let d = gpu.device();
    [
        format!("device: {}", d.name),
        format!("driver: {} {}", d.driver_name, d.driver_info),
    ]
}

/// Whether this device is the one the goldens were blessed on.
fn is_blessing_device(gpu: &paprsek::gpu::GpuRenderer) -> bool {
    let recorded = std::fs::read_to_string(blessed_path())
        .unwrap_or_else(|e| panic!("{}: {e}", blessed_path().display()));
    let lines: Vec<&str> = recorded.lines().collect();
    device_line(gpu).iter().all(|l| lines.contains(&l.as_str()))
}

/// The expectation a comparison is held to on this device.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expectation {
    /// Every 8-bit channel value as blessed.
    Exact,
    /// Within FLIP_MEAN and FLIP_P99.
    Flip,
}

fn meets(c: &Comparison, expectation: Expectation) -> bool {
    c.non_finite == (0, 0)
        && match expectation {
            Expectation::Exact => c.max_difference_8bit == 0,
            Expectation::Flip => within(c),
        }
}

fn golden_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.png"))
}

fn blessing() -> bool {
    std::env::var("PAPRSEK_BLESS").is_ok_and(|v| v == "1")
}

/// A file-name-safe label of the driver, for failure images.
fn driver_slug(gpu: &paprsek::gpu::GpuRenderer) -> String {
    let d = gpu.device();
    format!("{}-{}", d.driver_name, d.name)
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect::<String>()
        .split('-')
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

fn within(c: &Comparison) -> bool {
    c.flip_mean <= FLIP_MEAN && c.flip_p99 <= FLIP_P99 && c.non_finite == (0, 0)
}

/// The 8-bit image as the golden file stores it.
fn as_stored(image: &Image) -> Image {
    Image {
        width: image.width,
        height: image.height,
        pixels: image
            .pixels
            .iter()
            .map(|p| p.map(|v| f32::from(paprsek::image::quantize(v)) / 255.0))
            .collect(),
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn every_scene_matches_its_golden_image() {
    let mut gpu = common::renderer();
    let slug = driver_slug(&gpu);
    if blessing() {
        let mut record = device_line(&gpu).join("\n");
        record.push_str(
            "\n# The device and driver the PNGs beside this file were blessed on (tests/golden.rs);\n\
             # on them the golden test demands every 8-bit value, elsewhere FLIP bounds.\n",
        );
        std::fs::write(blessed_path(), record).unwrap();
    }
    let expectation = if is_blessing_device(&gpu) {
        Expectation::Exact
    } else {
        Expectation::Flip
    };
    eprintln!("golden expectation on {slug}: {expectation:?}");
    let mut failures = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir("scenes/thesis")
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    for file in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
    {
        let name = file.file_stem().unwrap().to_str().unwrap();
        let scene = parse_file(file).unwrap().scene;
        let (image, _) = gpu
            .render_profiled(&scene, &common::reduced(&scene))
            .unwrap();
        let golden = golden_path(name);
        if blessing() {
            image.save(&golden).unwrap();
            eprintln!("blessed {}", golden.display());
            continue;
        }
        let expected = Image::load(&golden).unwrap_or_else(|e| {
            panic!("{e}\nno golden image for {name}: bless with PAPRSEK_BLESS=1 cargo test --release --test golden")
        });
        let c = compare(&expected, &as_stored(&image), 2).unwrap();
        if meets(&c, expectation) {
            continue;
        }
        let dir = common::failure_dir();
        let actual = dir.join(format!("{name}-{slug}-actual.png"));
        let difference = dir.join(format!("{name}-{slug}-difference.png"));
        image.save(&actual).unwrap();
        flip_image(&c, image.width, image.height)
            .save(&difference)
            .unwrap();
        failures.push(format!(
            "{name} ({expectation:?}): largest difference {}/255, {} pixels over 2/255; FLIP mean {:.5} (at most {FLIP_MEAN}), 99th percentile {:.5} (at most {FLIP_P99})\n  \
             expected   {}\n  actual     {}\n  difference {} (FLIP error in magma)\n  \
             compare:   paprsek compare {} {}",
            c.max_difference_8bit,
            c.over_tolerance(),
            c.flip_mean,
            c.flip_p99,
            golden.display(),
            actual.display(),
            difference.display(),
            golden.display(),
            actual.display()
        ));
    }
    assert!(
        failures.is_empty(),
        "{} golden image(s) differ on {slug}:\n{}\nIf the change is intended, re-bless: PAPRSEK_BLESS=1 cargo test --release --test golden",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_moved_light_fails_the_golden_comparison() {
    if blessing() {
        return;
    }
    let mut scene = parse_file("scenes/thesis/house0.txt".as_ref())
        .unwrap()
        .scene;
    // The sun moves a little to the right: shadows and highlights shift.
    scene.lights[0].position.x += 6.0;
    let (image, _) = common::renderer()
        .render_profiled(&scene, &common::reduced(&scene))
        .unwrap();
    let expected = Image::load(&golden_path("house0")).unwrap();
    let c = compare(&expected, &as_stored(&image), 2).unwrap();
    assert!(
        !within(&c),
        "moving the light went unnoticed: FLIP mean {}, p99 {}",
        c.flip_mean,
        c.flip_p99
    );
}

#[test]
fn goldens_are_small() {
    let total: u64 = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden"))
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    assert!(total < 3 * 1024 * 1024, "tests/golden holds {total} bytes");
}
