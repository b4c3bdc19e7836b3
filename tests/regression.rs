//! `paprsek test` on suites made here, as a new user would make them: bless, pass, catch a
//! real change in that case only, shards that split the suite, a broken suite (exit 2),
//! skips, the calibration of the rule for other drivers, and the HTML report in a real
//! browser (headless Chromium).

mod common;

use std::path::Path;

use common::{arg, paprsek, stderr, stdout};

/// A suite of four scenes in `dir`, rendered at 48x36.
fn four_scene_suite(dir: &Path) {
    std::fs::create_dir_all(dir.join("glass")).unwrap();
    for (from, to) in [
        ("scenes/thesis/example.txt", "example.txt"),
        ("scenes/thesis/house0.txt", "house0.txt"),
        ("scenes/thesis/test.txt", "glass/test.txt"),
        ("scenes/hard/14-facing-mirrors.txt", "mirrors.txt"),
    ] {
        std::fs::copy(from, dir.join(to)).unwrap();
    }
    std::fs::write(
        dir.join("paprsek-test.toml"),
        "[defaults]\nwidth = 48\nheight = 36\n",
    )
    .unwrap();
}

/// The four-scene suite in `dir/suite`, blessed on this device.
fn blessed_four_scene_suite(dir: &Path) -> std::path::PathBuf {
    let suite = dir.join("suite");
    four_scene_suite(&suite);
    let bless = paprsek(&["test", arg(&suite), "--bless", "--quiet"]);
    assert_eq!(bless.status.code(), Some(0), "{}", stderr(&bless));
    suite
}

fn json_of(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The names of the cases of a run's JSON, and their outcomes.
fn outcomes(json: &serde_json::Value) -> Vec<(String, String)> {
    json["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().to_owned(),
                c["outcome"].as_str().unwrap().to_owned(),
            )
        })
        .collect()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_blessed_suite_passes_and_a_changed_glass_fails_in_that_case_only() {
    let dir = tempfile::tempdir().unwrap();
    let suite = blessed_four_scene_suite(dir.path());
    assert!(suite.join("golden/glass/test.exr").is_file());
    assert!(std::fs::read_to_string(suite.join("golden/blessed.toml"))
        .unwrap()
        .contains("device = "));
    let (json, junit) = (dir.path().join("r.json"), dir.path().join("r.xml"));
    let run = paprsek(&[
        "test",
        arg(&suite),
        "--json",
        arg(&json),
        "--junit",
        arg(&junit),
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}{}",
        stdout(&run),
        stderr(&run)
    );
    assert!(
        stderr(&run).contains("4 cases: 4 passed, 0 failed"),
        "{}",
        stderr(&run)
    );
    let all_passed = json_of(&json);
    assert!(outcomes(&all_passed).iter().all(|(_, o)| o == "passed"));
    assert_eq!(all_passed["cases"][0]["expectation"], "exact");

    // The glass's index from 1.5 to 1.45: only that case changes.
    let scene = suite.join("glass/test.txt");
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, text.replace("refraction: 1.5", "refraction: 1.45")).unwrap();
    let report = dir.path().join("report");
    let run = paprsek(&[
        "test",
        arg(&suite),
        "--json",
        arg(&json),
        "--junit",
        arg(&junit),
        "--report",
        arg(&report),
    ]);
    assert_eq!(
        run.status.code(),
        Some(1),
        "{}{}",
        stdout(&run),
        stderr(&run)
    );
    let changed: Vec<(String, String)> = outcomes(&json_of(&json))
        .into_iter()
        .filter(|(_, o)| o != "passed")
        .collect();
    assert_eq!(changed, [("glass/test".to_owned(), "failed".to_owned())]);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("tests=\"4\" failures=\"1\" errors=\"0\""),
        "{xml}"
    );
    assert_eq!(xml.matches("<failure").count(), 1, "{xml}");
    let failing = xml.find("name=\"glass/test\"").unwrap();
    assert!(xml[failing..].find("<failure").unwrap() < xml[failing..].find("</testcase>").unwrap());
    let page = std::fs::read_to_string(report.join("index.html")).unwrap();
    let first_case = page.find("<section").unwrap();
    assert!(page[first_case..].starts_with("<section class=\"case failed\" id=\"glass__test\""));
    for image in ["golden.png", "new.png", "flip.png", "abs.png"] {
        assert!(report.join("glass__test").join(image).is_file(), "{image}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn shards_run_disjoint_halves_whose_union_is_the_suite() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    four_scene_suite(&suite);
    let mut seen = Vec::new();
    for shard in ["1/2", "2/2"] {
        let json = dir.path().join(format!("{}.json", &shard[..1]));
        let run = paprsek(&[
            "test",
            arg(&suite),
            "--bless",
            "--shard",
            shard,
            "--json",
            arg(&json),
        ]);
        assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
        let part: Vec<String> = outcomes(&json_of(&json))
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        assert_eq!(part.len(), 2, "{shard}: {part:?}");
        assert_eq!(json_of(&json)["shard"], shard);
        seen.extend(part);
    }
    seen.sort();
    assert_eq!(seen, ["example", "glass/test", "house0", "mirrors"]);
    // The shards' JSON merge into one run of the whole suite.
    let (merged, junit) = (dir.path().join("all.json"), dir.path().join("all.xml"));
    let (one, two) = (dir.path().join("1.json"), dir.path().join("2.json"));
    let run = paprsek(&[
        "test",
        "--merge",
        arg(&one),
        arg(&two),
        "--json",
        arg(&merged),
        "--junit",
        arg(&junit),
    ]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    let names: Vec<String> = outcomes(&json_of(&merged))
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(names, seen);
    assert_eq!(json_of(&merged)["summary"]["blessed"], 4);
    assert!(std::fs::read_to_string(&junit)
        .unwrap()
        .contains("tests=\"4\""));
    // A shard given twice is refused.
    let run = paprsek(&["test", "--merge", arg(&one), arg(&one)]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("in two of the runs"),
        "{}",
        stderr(&run)
    );
    // Blessed shard by shard, the whole suite passes.
    let run = paprsek(&["test", arg(&suite), "--filter", "o"]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("2 cases: 2 passed"),
        "{}",
        stderr(&run)
    );
}

#[test]
fn a_broken_suite_exits_2_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    four_scene_suite(&suite);
    // No goldens yet, on the CPU reference so that no device is needed.
    let run = paprsek(&[
        "test",
        arg(&suite),
        "--backend",
        "cpu",
        "--filter",
        "example",
    ]);
    assert_eq!(run.status.code(), Some(2), "{}", stdout(&run));
    assert!(stdout(&run).contains("no golden for example") && stdout(&run).contains("--bless"));
    assert!(stderr(&run).contains("1 broken"), "{}", stderr(&run));
    for (manifest, says) in [
        ("[defaults]\nwidht = 48\n", "paprsek-test.toml:2:1: "),
        (
            "[cases.\"nonesuch\"]\nwidth = 8\n",
            "names no scene of the suite",
        ),
        (
            "[defaults]\nchecks = [\"flip-p99=2\"]\n",
            "threshold 2 for flip-p99",
        ),
    ] {
        std::fs::write(suite.join("paprsek-test.toml"), manifest).unwrap();
        let run = paprsek(&["test", arg(&suite), "--backend", "cpu", "--bless"]);
        assert_eq!(run.status.code(), Some(2), "{manifest}: {}", stderr(&run));
        let said = format!("{}{}", stdout(&run), stderr(&run));
        assert!(said.contains(says), "{says:?} not in {said}");
    }
    let run = paprsek(&["test", arg(&dir.path().join("missing"))]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    let run = paprsek(&["test", arg(&suite), "--shard", "3/2"]);
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
}

#[test]
fn a_case_is_skipped_on_a_driver_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    four_scene_suite(&suite);
    std::fs::write(
        suite.join("paprsek-test.toml"),
        "[defaults]\nwidth = 24\nheight = 18\n\n[cases.\"house0\"]\nskip = [{ driver = \"f64 \
         reference\", reason = \"not this one\" }]\n",
    )
    .unwrap();
    let junit = dir.path().join("r.xml");
    let run = paprsek(&[
        "test",
        arg(&suite),
        "--backend",
        "cpu",
        "--bless",
        "--junit",
        arg(&junit),
    ]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    assert!(
        stdout(&run).contains("skipped house0: not this one"),
        "{}",
        stdout(&run)
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("skipped=\"1\"") && xml.contains("<skipped message=\"not this one\"/>"));
}

/// The rule for other drivers, calibrated (docs/regression-testing.md): test.txt blessed on
/// this device, then the f64 CPU reference's render of it held to the default checks
/// passes, and a sphere moved by one unit, the glass's index 1.5 to 1.45 and the brightest
/// light 5% dimmer each fail them.
#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_rule_for_other_drivers_passes_rounding_and_fails_real_changes() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    let original = std::fs::read_to_string("scenes/thesis/test.txt").unwrap();
    let scene = suite.join("test.txt");
    std::fs::write(&scene, &original).unwrap();
    std::fs::write(
        suite.join("paprsek-test.toml"),
        "[defaults]\nwidth = 160\nheight = 140\n",
    )
    .unwrap();
    let bless = paprsek(&["test", arg(&suite), "--bless"]);
    assert_eq!(bless.status.code(), Some(0), "{}", stderr(&bless));
    let changes = [
        ("unchanged", ("", ""), 0),
        (
            "moved",
            ("position: -3.75, 0.5, -3.75", "position: -2.75, 0.5, -3.75"),
            1,
        ),
        ("index", ("refraction: 1.5", "refraction: 1.45"), 1),
        (
            "dimmer",
            ("color: 0.7, 0.7, 0.65", "color: 0.665, 0.665, 0.6175"),
            1,
        ),
    ];
    for (what, (from, to), code) in changes {
        let edited = if from.is_empty() {
            original.clone()
        } else {
            assert!(original.contains(from), "{what}");
            original.replacen(from, to, 1)
        };
        std::fs::write(&scene, edited).unwrap();
        let json = dir.path().join(format!("{what}.json"));
        let run = paprsek(&[
            "test",
            arg(&suite),
            "--backend",
            "cpu",
            "--json",
            arg(&json),
        ]);
        assert_eq!(run.status.code(), Some(code), "{what}: {}", stdout(&run));
        let case = &json_of(&json)["cases"][0];
        assert_eq!(case["expectation"], "checks", "{what}");
        if code == 1 {
            let checks = case["comparison"]["checks"].as_array().unwrap();
            assert!(
                checks.iter().all(|c| c["pass"] == false),
                "{what} fails every default check: {checks:?}"
            );
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_report_renders_in_headless_chromium_with_every_image() {
    let dir = tempfile::tempdir().unwrap();
    let suite = blessed_four_scene_suite(dir.path());
    let report = dir.path().join("report");
    let run = paprsek(&["test", arg(&suite), "--report", arg(&report), "--quiet"]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    let index = report.join("index.html");
    let url = format!("file://{}", index.display());
    let chromium = |extra: &[&str]| {
        let profile = dir.path().join("chromium-profile");
        std::process::Command::new("chromium")
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--hide-scrollbars",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .args(["--virtual-time-budget=10000", "--window-size=1200,1600"])
            .args(extra)
            .arg(&url)
            .output()
            .unwrap_or_else(|e| panic!("chromium: {e}; install it with .ci/setup"))
    };
    let dom = chromium(&["--dump-dom"]);
    assert!(
        dom.status.success(),
        "{}",
        String::from_utf8_lossy(&dom.stderr)
    );
    let dom = String::from_utf8_lossy(&dom.stdout);
    // Four cases, each with its golden, new render, FLIP map, FLIP scale and difference.
    assert!(
        dom.contains("<p id=\"images\">20 of 20 images loaded</p>"),
        "{dom}"
    );
    assert!(dom.contains("4 cases: 4 passed"));
    let shot = dir.path().join("shot.png");
    let run = chromium(&[&format!("--screenshot={}", shot.display())]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let image = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (1200, 1600));
    // Not a blank page: the renders put colours on it that the white page has not.
    let colourful = image.pixels().filter(|p| {
        let [r, g, b] = p.0;
        r.max(g).max(b) - r.min(g).min(b) > 40
    });
    assert!(colourful.count() > 10_000, "the screenshot shows no images");
}
