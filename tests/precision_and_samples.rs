//! The accuracy knobs on the GPU against the CPU reference, on the test device (lavapipe in
//! CI) with the validation layer on: float64 kernels (`--precision f64`) and stratified
//! samples per pixel (`--spp`), under every schedule.

mod common;

use common::{assert_matches_reference, bits, reduced, renderer};
use paprsek::gpu::{Precision, SCHEDULES};
use paprsek::image::Image;
use paprsek::scene::{parse_file, RenderSettings, Scene};
use paprsek::trace;

fn load(path: &str) -> Scene {
    parse_file(path.as_ref()).unwrap().scene
}

fn stream_schedules() -> impl Iterator<Item = &'static str> {
    SCHEDULES.iter().copied().filter(|&s| s != "auto")
}

/// Largest channel difference and root mean square difference, with no NaN or Inf in
/// either image (by bit pattern).
fn differences(label: &str, reference: &Image, image: &Image) -> (f64, f64) {
    let (mut max, mut squares) = (0f64, 0f64);
    for (a, b) in reference
        .pixels
        .iter()
        .flatten()
        .zip(image.pixels.iter().flatten())
    {
        assert!(
            a.to_bits() & 0x7f80_0000 != 0x7f80_0000 && b.to_bits() & 0x7f80_0000 != 0x7f80_0000,
            "{label}: a NaN or Inf value"
        );
        let d = f64::from(a - b).abs();
        max = max.max(d);
        squares += d * d;
    }
    let n = (reference.pixels.len() * 3) as f64;
    (max, (squares / n).sqrt())
}

/// With float64 kernels every schedule gives the f64 reference's picture to within the
/// rounding of the float32 image, and far closer than float32 kernels do.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn float64_kernels_match_the_reference_far_more_closely_than_float32() {
    // One renderer per schedule, its precision switched between frames: drivers need not
    // like a test opening dozens of devices.
    let mut gpus: Vec<_> = stream_schedules()
        .map(|s| (s, renderer().with_schedule(s).unwrap()))
        .collect();
    if !gpus[0].1.device().features.float64 {
        eprintln!("this device has no shaderFloat64: nothing to compare");
        return;
    }
    for file in [
        "scenes/thesis/test.txt",
        "scenes/thesis/time.txt",
        "scenes/thesis/house2.txt",
        "scenes/hard/02-huge-ground-sphere.txt",
        "scenes/hard/15-huge-sphere.txt",
    ] {
        let scene = load(file);
        let mut settings = reduced(&scene);
        settings.width = settings.width.min(96);
        settings.height = settings.height.min(96);
        let (reference, counts) = trace::render_counted(&scene, &settings);
        for (schedule, gpu) in &mut gpus {
            let label = format!("{file}-{schedule}");
            let mut at = |precision| {
                gpu.options_mut().precision = precision;
                gpu.render_profiled(&scene, &settings).unwrap()
            };
            let (single, _) = at(Precision::F32);
            let (double, profile) = at(Precision::F64);
            let (max32, rms32) = differences(&label, &reference, &single);
            let (max64, rms64) = differences(&label, &reference, &double);
            eprintln!(
                "{label}: f32 max {max32:.2e} rms {rms32:.2e}; f64 max {max64:.2e} rms {rms64:.2e}"
            );
            // A float32 image of values below 4 rounds by at most 2^-22.
            assert!(max64 <= 2f64.powi(-21), "{label}: f64 off by {max64:e}");
            // Where float32 kernels are off by more than the image's own rounding, float64
            // ones are off by a tenth of that at most.
            assert!(
                rms64 * 10.0 <= rms32 || rms32 <= 1e-7,
                "{label}: f64 rms {rms64:e} is not far below f32's {rms32:e}"
            );
            assert_eq!(
                profile.rays, counts,
                "{label}: f64 traces the reference's rays"
            );
        }
    }
}

/// Stratified samples: every schedule, in both precisions, gives the reference's picture at
/// 4 and 3 samples per pixel (a square and a ragged stratification), the same bits on every
/// run and whether the frame is one tile or many.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn samples_per_pixel_match_the_reference_in_every_schedule() {
    let scene = load("scenes/thesis/test.txt");
    let settings = RenderSettings {
        width: 80,
        height: 60,
        depth: 3,
    };
    let mut gpus: Vec<_> = stream_schedules()
        .map(|s| (s, renderer().with_schedule(s).unwrap()))
        .collect();
    let float64 = gpus[0].1.device().features.float64;
    for samples in [3, 4] {
        let cpu = trace::CpuReference {
            samples,
            ..Default::default()
        };
        let (reference, counts) = trace::render_with(&scene, &settings, cpu, &|| {});
        let (centre, _) = trace::render_counted(&scene, &settings);
        let (_, rms_moved) = differences("centre", &reference, &centre);
        assert!(
            rms_moved > 1e-3,
            "{samples} samples changed nothing: {rms_moved:e}"
        );
        assert_eq!(
            counts.total().primary,
            samples as u64 * settings.pixel_count() as u64
        );
        for (schedule, gpu) in &mut gpus {
            for precision in Precision::ALL {
                if precision == Precision::F64 && !float64 {
                    continue;
                }
                let label = format!("spp{samples}-{schedule}-{precision}");
                let options = gpu.options_mut();
                options.precision = precision;
                options.samples = samples;
                options.tile_budget = None;
                let (image, profile) = gpu.render_profiled(&scene, &settings).unwrap();
                assert_matches_reference(&label, &reference, &image);
                if precision == Precision::F64 {
                    let (max, _) = differences(&label, &reference, &image);
                    assert!(max <= 2f64.powi(-20), "{label}: off by {max:e}");
                }
                assert_eq!(
                    profile.rays.total().primary,
                    counts.total().primary,
                    "{label}"
                );
                let (again, _) = gpu.render_profiled(&scene, &settings).unwrap();
                assert_eq!(
                    bits(&image),
                    bits(&again),
                    "{label}: not the same bits again"
                );
                // A third of the buffers: each tile takes all its samples before the next.
                gpu.options_mut().tile_budget = Some(profile.plan.tile_bytes() / 3);
                let (split, tiled_profile) = gpu.render_profiled(&scene, &settings).unwrap();
                assert!(tiled_profile.plan.tiles > 1, "{label}: one tile");
                assert_eq!(
                    bits(&image),
                    bits(&split),
                    "{label}: tiling changed the bits"
                );
            }
        }
    }
}

/// Refusals: no samples, too many, and float64 where the device has none (simulated by
/// withholding the feature), each before any work.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_knobs_refuse_what_cannot_be_done() {
    let scene = load("scenes/thesis/example.txt");
    let settings = reduced(&scene);
    for samples in [0, paprsek::scene::MAX_SAMPLES + 1] {
        let error = renderer()
            .with_samples(samples)
            .render_profiled(&scene, &settings)
            .err()
            .unwrap_or_else(|| panic!("{samples} samples were accepted"));
        assert!(error.is_bad_input(), "{error}");
    }
    let options = paprsek::vk::ContextOptions {
        device: std::env::var("PAPRSEK_TEST_DEVICE").ok(),
        validation: true,
        sync_validation: true,
        withhold: paprsek::vk::DeviceFeatures {
            float64: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut gpu = paprsek::gpu::GpuRenderer::new(&options)
        .unwrap()
        .with_precision(Precision::F64);
    let error = gpu
        .render_profiled(&scene, &settings)
        .expect_err("f64 without the feature");
    assert!(
        !error.is_bad_input(),
        "a device's limit is a runtime failure: {error}"
    );
    assert!(error.to_string().contains("shaderFloat64"), "{error}");
}
