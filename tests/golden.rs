//! Golden images: paprsek's own suite of `paprsek test` (tests/golden/, docs/testing.md):
//! every scene of scenes/thesis/, rendered small by the Vulkan backend, held to its float
//! golden through the same runner users run, so that the runner is tested on real scenes
//! every day. On the device and driver the goldens were blessed on (tests/golden/golden/
//! blessed.toml) every bit must match; any other driver is held to the calibrated checks.
//! Re-bless with `PAPRSEK_BLESS=1 cargo test --release --test golden`.

mod common;

use std::path::{Path, PathBuf};

use common::{arg, paprsek, stderr, stdout};
use paprsek::compare::{compare, Check};
use paprsek::regress::{Goldens, Identity, DEFAULT_CHECKS};
use paprsek::scene::parse_file;
use paprsek::Image;

fn suite() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn blessing() -> bool {
    std::env::var("PAPRSEK_BLESS").is_ok_and(|v| v == "1")
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn every_scene_matches_its_golden_image() {
    let report = common::failure_dir().join("golden-report");
    let json = common::failure_dir().join("golden.json");
    let suite = suite();
    let mut args = vec!["test", arg(&suite), "--quiet", "--json", arg(&json)];
    if blessing() {
        args.push("--bless");
    } else {
        args.extend(["--report", arg(&report)]);
    }
    let run = paprsek(&args);
    let said = format!("{}{}", stdout(&run), stderr(&run));
    assert_eq!(
        run.status.code(),
        Some(0),
        "{said}\nthe report: {}\nIf the change is intended, re-bless: PAPRSEK_BLESS=1 cargo test \
         --release --test golden",
        report.join("index.html").display()
    );
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cases = run["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 7, "every thesis scene is a case: {said}");
    let expectation = cases[0]["expectation"].as_str().unwrap_or("blessed");
    eprintln!(
        "golden expectation on {} / {}: {expectation}",
        cases[0]["identity"]["device"], cases[0]["identity"]["driver"]
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_moved_light_fails_the_checks_other_drivers_are_held_to() {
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
    let goldens = Goldens::of_suite(&suite());
    let blessed: Identity = goldens.blessed().unwrap().expect("blessed goldens");
    let golden = goldens.golden("house0", &blessed).unwrap().unwrap();
    let c = compare(&Image::load(&golden.path).unwrap(), &image, 2).unwrap();
    let failed: Vec<&str> = DEFAULT_CHECKS
        .iter()
        .copied()
        .filter(|k| {
            let check = Check::parse(k).unwrap();
            !c.passes(check.metric, check.threshold)
        })
        .collect();
    assert_eq!(
        failed, DEFAULT_CHECKS,
        "moving the light went unnoticed by some check"
    );
}

#[test]
fn goldens_are_small() {
    fn size(dir: &Path) -> u64 {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| {
                if p.is_dir() {
                    size(&p)
                } else {
                    p.metadata().unwrap().len()
                }
            })
            .sum()
    }
    let total = size(&suite());
    assert!(total < 3 * 1024 * 1024, "tests/golden holds {total} bytes");
}
