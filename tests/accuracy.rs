//! `paprsek accuracy` end to end on the test device (lavapipe in CI), with the validation
//! layer on: the files it writes and their structure, that a second run reads the cached
//! reference and measures the same errors, that a setting the device cannot run is a row
//! and not a failure, and that bad input costs nothing. Never its speed.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{arg, stderr, stdout};

fn accuracy(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_paprsek"));
    command
        .arg("accuracy")
        .args(args)
        .env("PAPRSEK_VALIDATION", "1");
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().expect("the paprsek binary runs")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The error columns of every row, which depend only on the pictures.
fn errors(report: &serde_json::Value) -> Vec<(String, String)> {
    report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let e = [
                "flip_mean",
                "flip_p99",
                "rmse",
                "max_difference",
                "share_over_1_255",
                "rays",
            ]
            .map(|k| r[k].to_string())
            .join(" ");
            (r["setting"]["label"].as_str().unwrap().to_owned(), e)
        })
        .collect()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_quick_run_writes_every_file_and_repeats_itself_from_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cache = dir.path().join("cache");
    let args = [
        "scenes/thesis/test.txt",
        "scenes/thesis/example.txt",
        "--quick",
        "--width",
        "24",
        "-o",
        arg(&out),
        "--cache",
        arg(&cache),
    ];
    let first = accuracy(&args, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    for scene in ["test", "example"] {
        for file in [
            "accuracy.md",
            "accuracy.csv",
            "accuracy.json",
            "accuracy.svg",
            "accuracy.png",
        ] {
            let path = out.join(scene).join(file);
            assert!(
                std::fs::metadata(&path).is_ok_and(|m| m.len() > 0),
                "{path:?}"
            );
        }
    }
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(
        summary.matches("\n| scenes/thesis/").count(),
        2,
        "{summary}"
    );

    let report = json(&out.join("test").join("accuracy.json"));
    assert_eq!(report["version"], 2);
    assert_eq!(
        (report["width"].as_u64(), report["height"].as_u64()),
        (Some(24), Some(21))
    );
    let rows = report["rows"].as_array().unwrap();
    assert!(rows.len() >= 8);
    assert_eq!(rows[0]["setting"]["is_default"], true);
    assert!(rows.iter().any(|r| r["pareto"] == true));
    for r in rows {
        assert_eq!(r["status"], "ok", "{r}");
        let flip = r["flip_mean"].as_f64().unwrap();
        assert!(
            (0.0..=1.0).contains(&flip) && r["frame_ms"].as_f64().unwrap() > 0.0,
            "{r}"
        );
    }
    // The schedule rows make the default's picture (to float32 rounding: the schedules add
    // a pixel's light in other orders), and f64 beats f32 against the CPU.
    let by_label = |l: &str| rows.iter().find(|r| r["setting"]["label"] == l).unwrap();
    let rmse = |l: &str| by_label(l)["rmse"].as_f64().unwrap();
    assert!((rmse("megakernel") - rmse("default")).abs() <= 1e-5 * rmse("default"));
    let cpu = |l: &str| {
        by_label(l)["against_cpu"]["max_difference"]
            .as_f64()
            .unwrap()
    };
    assert!(
        cpu("f64") < cpu("default") && cpu("f64") < 1e-6,
        "{} {}",
        cpu("f64"),
        cpu("default")
    );
    assert!(!report["reference"]["key"].as_str().unwrap().is_empty());
    let csv = std::fs::read_to_string(out.join("test").join("accuracy.csv")).unwrap();
    assert_eq!(csv.lines().count(), rows.len() + 1);
    let text = stdout(&first);
    assert!(text.contains("cheapest within FLIP 0.01") || text.contains("no setting came within"));

    // Again, into another folder: the reference comes from the cache, the errors repeat.
    let again_out = dir.path().join("again");
    let mut again_args = args;
    again_args[6] = arg(&again_out);
    let second = accuracy(&again_args, &[]);
    assert!(second.status.success(), "{}", stderr(&second));
    assert!(
        stderr(&second).contains("Read from the cache"),
        "{}",
        stderr(&second)
    );
    let repeated = json(&again_out.join("test").join("accuracy.json"));
    assert_eq!(
        errors(&report),
        errors(&repeated),
        "the same pictures, the same errors"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_setting_the_device_cannot_run_is_a_failed_row() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = accuracy(
        &[
            "scenes/thesis/example.txt",
            "--quick",
            "--width",
            "16",
            "--no-cache",
            "-o",
            arg(&out),
        ],
        &[("PAPRSEK_WITHHOLD", "float64")],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let report = json(&out.join("example").join("accuracy.json"));
    let rows = report["rows"].as_array().unwrap();
    let f64_row = rows
        .iter()
        .find(|r| r["setting"]["knobs"]["precision"] == "f64")
        .unwrap();
    assert_eq!(f64_row["status"], "failed");
    assert!(
        f64_row["error"].as_str().unwrap().contains("shaderFloat64"),
        "{f64_row}"
    );
    assert!(rows.iter().filter(|r| r["status"] == "ok").count() >= 5);
    assert!(stdout(&run).contains("1 setting(s) failed"));
    let md = std::fs::read_to_string(out.join("example").join("accuracy.md")).unwrap();
    assert!(md.contains("| f64 | failed: "), "{md}");
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "scene file version 1.0\nNumber of lights: x\n").unwrap();
    // The good scene first: nothing of it may be measured or written either.
    let run = accuracy(
        &[
            "scenes/thesis/example.txt",
            arg(&bad),
            "-o",
            arg(&out),
            "--no-cache",
        ],
        &[],
    );
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).contains("bad.txt:2:"), "{}", stderr(&run));
    assert!(
        !out.join("example").exists(),
        "no results for a run that was refused"
    );
    let zero = accuracy(&["scenes/thesis/example.txt", "--repeat", "0"], &[]);
    assert_eq!(zero.status.code(), Some(2));
}
