//! `paprsek compare` and the float outputs it reads: exit codes (0 within, 1 over, 2 bad
//! input), the metrics it prints, difference images, and exact float round trips.

mod common;

use std::process::{Command, Output};

use common::{arg, bits, paprsek};
use paprsek::compare::{compare, Metric};
use paprsek::scene::{parse_file, RenderSettings};
use paprsek::{trace, Image};

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn render_small(name: &str) -> Image {
    let scene = parse_file(format!("scenes/thesis/{name}.txt").as_ref())
        .unwrap()
        .scene;
    trace::render(
        &scene,
        &RenderSettings {
            width: 64,
            height: 48,
            depth: 3,
        },
    )
}

#[test]
fn float_formats_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let mut image = render_small("test");
    // Values above 1 must survive: float outputs are not clamped.
    image.pixels[5] = [1.5, 2.25, 100.0];
    for ext in ["pfm", "exr"] {
        let path = dir.path().join(format!("img.{ext}"));
        image.save(&path).unwrap();
        let back = Image::load(&path).unwrap();
        assert_eq!((back.width, back.height), (64, 48));
        assert_eq!(bits(&back), bits(&image), "{ext}");
    }
    let png = dir.path().join("img.png");
    image.save(&png).unwrap();
    let back = Image::load(&png).unwrap();
    assert_eq!(back.pixels[5], [1.0, 1.0, 1.0]);
    assert_eq!(back.to_rgb8(), image.to_rgb8());
}

#[test]
fn render_writes_float_images_that_hold_the_reference_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("time.pfm");
    let run = paprsek(&[
        "render",
        "scenes/thesis/time.txt",
        "--backend",
        "cpu",
        "--width",
        "50",
        "--height",
        "50",
        "-o",
        arg(&out),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let scene = parse_file("scenes/thesis/time.txt".as_ref()).unwrap().scene;
    let reference = trace::render(
        &scene,
        &RenderSettings {
            width: 50,
            height: 50,
            depth: 4,
        },
    );
    assert_eq!(bits(&Image::load(&out).unwrap()), bits(&reference));
}

#[test]
fn broken_float_files_are_refused_without_allocating_from_their_header() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8]); 5] = [
        ("huge.pfm", b"PF\n100000 100000\n-1.0\n\0\0\0\0"),
        ("short.pfm", b"PF\n2 2\n-1.0\n\0\0\0\0"),
        ("grey.pfm", b"Pf\n1 1\n-1.0\n\0\0\0\0"),
        ("junk.pfm", b"P6\n1 1\n255\n\0\0\0"),
        ("junk.exr", b"not an exr file"),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = Image::load(&path).unwrap_err();
        assert!(err.is_bad_input(), "{name}: {err}");
        assert!(err.to_string().contains(name), "{name}: {err}");
        let run = paprsek(&["compare", arg(&path), arg(&path)]);
        assert_eq!(run.status.code(), Some(2), "{name}: {}", text(&run));
    }
}

#[test]
fn identical_images_pass_and_print_every_metric() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.png");
    render_small("house0").save(&a).unwrap();
    let run = paprsek(&["compare", arg(&a), arg(&a)]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run));
    let out = text(&run);
    for part in [
        "FLIP mean 0.00000",
        "50th",
        "90th",
        "99th",
        "RMSE 0.000000",
        "PSNR inf dB",
        "largest difference 0.00000 (0/255)",
        "pixels over 2/255 in some channel: 0 of 3072",
        "pass: flip-mean",
    ] {
        assert!(out.contains(part), "{part:?} not in:\n{out}");
    }
}

#[test]
fn a_changed_image_fails_its_threshold_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, diff) = (
        dir.path().join("a.png"),
        dir.path().join("b.pfm"),
        dir.path().join("d.png"),
    );
    let reference = render_small("house0");
    reference.save(&a).unwrap();
    let mut changed = reference.clone();
    for p in changed.pixels.iter_mut().take(600) {
        *p = [1.0, 0.0, 1.0];
    }
    changed.save(&b).unwrap();
    let run = paprsek(&["compare", arg(&a), arg(&b), "--diff", arg(&diff)]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    assert!(text(&run).contains("FAIL: flip-mean"), "{}", text(&run));
    let d = image::open(&diff).unwrap();
    assert_eq!((d.width(), d.height()), (64, 48));
    // A generous threshold on another metric passes the same pair; PSNR passes when at
    // least the threshold.
    for (metric, threshold, code) in [("over-tolerance", "0.5", 0), ("psnr", "60", 1)] {
        let run = paprsek(&[
            "compare",
            arg(&a),
            arg(&b),
            "--metric",
            metric,
            "--threshold",
            threshold,
        ]);
        assert_eq!(run.status.code(), Some(code), "{metric}: {}", text(&run));
    }
    let run = paprsek(&[
        "compare",
        arg(&a),
        arg(&b),
        "--metric",
        "psnr",
        "--threshold",
        "1",
        "--diff",
        arg(&diff),
        "--diff-kind",
        "abs",
    ]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run));
}

#[test]
fn bad_compare_input_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    render_small("example").save(&a).unwrap();
    Image::new(10, 10).save(&b).unwrap();
    for args in [
        vec!["compare", arg(&a), arg(&b)],
        vec!["compare", arg(&a), "missing.png"],
        vec!["compare", arg(&a), arg(&a), "--metric", "sharpness"],
        vec!["compare", arg(&a), arg(&a), "--diff", "d.gif"],
        vec!["compare", arg(&a)],
    ] {
        let run = paprsek(&args);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", text(&run));
    }
    assert!(
        text(&paprsek(&["compare", arg(&a), arg(&b)])).contains("differ in size: 64x48 and 10x10")
    );
}

#[test]
fn nan_in_the_test_image_always_fails() {
    let reference = render_small("example");
    let mut broken = reference.clone();
    broken.pixels[0][1] = f32::NAN;
    let c = compare(&reference, &broken, 2).unwrap();
    assert_eq!(c.non_finite, (0, 1));
    assert!(!c.passes(Metric::FlipMean, 1.0));
    // ... and such an image is never written.
    let dir = tempfile::tempdir().unwrap();
    assert!(broken.save(&dir.path().join("x.pfm")).is_err());
}

#[test]
fn outputs_get_ordinary_file_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let run = Command::new("sh")
        .arg("-c")
        .arg(format!("umask 022; exec '{}' render scenes/thesis/example.txt --backend cpu --width 8 --height 6 -o '{}'", env!("CARGO_BIN_EXE_paprsek"), out.display()))
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run));
    assert_eq!(
        std::fs::metadata(&out).unwrap().permissions().mode() & 0o777,
        0o644
    );
}
