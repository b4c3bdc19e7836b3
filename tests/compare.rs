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
        "pass: over-tolerance",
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
    assert!(
        text(&run).contains("FAIL: over-tolerance"),
        "{}",
        text(&run)
    );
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

/// test.txt at 200x175 (its own depth 6) from the file, with `edit` applied to the text.
fn render_test_scene(edit: impl Fn(String) -> String, gpu: bool) -> Image {
    let text = edit(std::fs::read_to_string("scenes/thesis/test.txt").unwrap());
    let scene = paprsek::scene::parse_str(&text, "test.txt").unwrap().scene;
    let settings = RenderSettings {
        width: 200,
        height: 175,
        depth: 6,
    };
    if gpu {
        common::renderer()
            .render_profiled(&scene, &settings)
            .unwrap()
            .0
    } else {
        trace::render(&scene, &settings)
    }
}

/// The README's recipe, word for word: `paprsek compare golden.png out.png --diff d.png`.
fn readme_recipe(golden: &Image, out: &Image) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let (g, o, d) = (
        dir.path().join("golden.png"),
        dir.path().join("out.png"),
        dir.path().join("out-diff.png"),
    );
    golden.save(&g).unwrap();
    out.save(&o).unwrap();
    let run = paprsek(&["compare", arg(&g), arg(&o), "--diff", arg(&d)]);
    assert!(
        d.exists(),
        "the difference image is written: {}",
        text(&run)
    );
    run
}

#[test]
fn the_readme_recipe_catches_a_moved_sphere_and_a_changed_index() {
    let golden = render_test_scene(|t| t, false);
    assert_eq!(readme_recipe(&golden, &golden).status.code(), Some(0));
    // One sphere one unit to the right; the glass's index from 1.5 to 1.45.
    let moved = render_test_scene(
        |t| {
            t.replacen(
                "  position: -3.75, 0.5, 0\n",
                "  position: -2.75, 0.5, 0\n",
                1,
            )
        },
        false,
    );
    let index = render_test_scene(|t| t.replace("refraction: 1.5", "refraction: 1.45"), false);
    for (what, changed) in [("moved sphere", &moved), ("changed index", &index)] {
        assert_ne!(bits(&golden), bits(changed), "{what}: the edit took effect");
        let run = readme_recipe(&golden, changed);
        assert_eq!(run.status.code(), Some(1), "{what} passed: {}", text(&run));
        assert!(
            text(&run).contains("FAIL: over-tolerance"),
            "{}",
            text(&run)
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_readme_recipe_passes_another_renderers_rounding() {
    // float32 on the GPU against the f64 reference: 0.063% of pixels over 2/255 here,
    // within the default 0.1%.
    let run = readme_recipe(
        &render_test_scene(|t| t, false),
        &render_test_scene(|t| t, true),
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run));
}

#[test]
fn thresholds_must_mean_something_for_their_metric() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.png");
    render_small("example").save(&a).unwrap();
    for (metric, threshold) in [
        ("flip-mean", "nan"),
        ("over-tolerance", "-0.1"),
        ("over-tolerance", "1.5"),
        ("psnr", "inf"),
        ("rmse", "-1"),
    ] {
        let run = paprsek(&[
            "compare",
            arg(&a),
            arg(&a),
            "--metric",
            metric,
            "--threshold",
            threshold,
        ]);
        assert_eq!(
            run.status.code(),
            Some(2),
            "{metric} {threshold}: {}",
            text(&run)
        );
        assert!(text(&run).contains("threshold"), "{}", text(&run));
    }
    // Every metric has a default that an identical pair passes.
    for m in Metric::ALL {
        let run = paprsek(&["compare", arg(&a), arg(&a), "--metric", m.name()]);
        assert_eq!(run.status.code(), Some(0), "{}: {}", m.name(), text(&run));
    }
}

#[test]
fn a_difference_image_that_cannot_be_written_is_exit_2_not_a_difference() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.png");
    render_small("example").save(&a).unwrap();
    let diff = dir.path().join("no-such-folder").join("d.png");
    let run = paprsek(&["compare", arg(&a), arg(&a), "--diff", arg(&diff)]);
    assert_eq!(run.status.code(), Some(2), "{}", text(&run));
    assert!(text(&run).contains("no-such-folder"), "{}", text(&run));
    assert!(!text(&run).contains(".paprsek-"), "{}", text(&run));
}

#[test]
fn a_16_bit_png_is_reported_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    render_small("example").save(&a).unwrap();
    let wide = image::open(&a).unwrap().to_rgb16();
    wide.save(&b).unwrap();
    let run = paprsek(&["compare", arg(&a), arg(&b)]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run));
    assert!(text(&run).contains("64x48, 8-bit PNG"), "{}", text(&run));
    assert!(text(&run).contains("64x48, 16-bit PNG"), "{}", text(&run));
}

#[test]
fn several_metrics_are_held_in_one_call_and_all_must_pass() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.pfm"));
    let reference = render_small("house0");
    reference.save(&a).unwrap();
    let mut changed = reference.clone();
    for p in changed.pixels.iter_mut().take(600) {
        *p = [1.0, 0.0, 1.0];
    }
    changed.save(&b).unwrap();
    let both = ["--metric", "flip-mean=0.01", "--metric", "flip-p99=0.1"];
    let same = paprsek(&[&["compare", arg(&a), arg(&a)][..], &both].concat());
    assert_eq!(same.status.code(), Some(0), "{}", text(&same));
    for line in ["pass: flip-mean 0.000000", "pass: flip-p99 0.000000"] {
        assert!(
            text(&same).contains(line),
            "{line:?} not in:\n{}",
            text(&same)
        );
    }
    // One passes and one fails: the pair fails, and each says how it came out.
    let mixed = ["--metric", "over-tolerance=0.5", "--metric", "psnr=60"];
    let run = paprsek(&[&["compare", arg(&a), arg(&b)][..], &mixed].concat());
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    assert!(text(&run).contains("pass: over-tolerance") && text(&run).contains("FAIL: psnr"));
    // `--threshold` sets a single metric's threshold, never several.
    for extra in [&["--threshold", "0.5"][..], &["--metric", "rmse=x"]] {
        let run = paprsek(&[&["compare", arg(&a), arg(&b)][..], &mixed, extra].concat());
        assert_eq!(run.status.code(), Some(2), "{extra:?}: {}", text(&run));
    }
    let run = paprsek(&[
        "compare",
        arg(&a),
        arg(&b),
        "--metric",
        "psnr",
        "--threshold",
        "1",
    ]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run));
}

#[test]
fn compare_json_has_every_metric_and_each_check() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, json) = (
        dir.path().join("a.png"),
        dir.path().join("b.exr"),
        dir.path().join("c.json"),
    );
    let reference = render_small("house0");
    reference.save(&a).unwrap();
    let mut changed = reference.clone();
    changed.pixels[0] = [0.5, 0.25, 2.0];
    changed.save(&b).unwrap();
    let checks = ["--metric", "max-diff", "--metric", "over-tolerance"];
    // To a file, with the report on stdout; to stdout, with the report on stderr.
    let run = paprsek(
        &[
            &["compare", arg(&a), arg(&b), "--json", arg(&json)][..],
            &checks,
        ]
        .concat(),
    );
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    let from_file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let run = paprsek(&[&["compare", arg(&a), arg(&b), "--json", "-"][..], &checks].concat());
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert!(String::from_utf8_lossy(&run.stderr).contains("FLIP mean"));
    assert_eq!(v, from_file);
    for field in [
        "version",
        "reference",
        "test",
        "pixels",
        "flip_mean",
        "flip_p50",
        "flip_p90",
        "flip_p99",
        "rmse",
        "psnr",
        "max_difference",
        "max_difference_8bit",
        "tolerance",
        "over_tolerance",
        "over_tolerance_share",
        "non_finite_reference",
        "non_finite_test",
        "checks",
        "pass",
    ] {
        assert!(v.get(field).is_some(), "no {field} in {v}");
    }
    assert_eq!(v["pixels"], 64 * 48);
    assert_eq!(v["test"]["width"], 64);
    assert_eq!(v["pass"], false);
    let checks = v["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 2);
    assert_eq!(checks[0]["metric"], "max-diff");
    assert_eq!(checks[0]["pass"], false);
    assert_eq!(checks[1]["metric"], "over-tolerance");
    assert_eq!(checks[1]["pass"], true, "one pixel in 3072 is under 0.1%");
    assert_eq!(checks[1]["relation"], "<=");
    // PSNR of equal images is infinite: null in JSON, which has no infinity.
    let run = paprsek(&["compare", arg(&a), arg(&a), "--json", "-"]);
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert!(v["psnr"].is_null() && v["pass"] == true, "{v}");
}
