//! A run's results for people and for machines: the counts, JSON with every number, and
//! JUnit XML that CI dashboards read (one `testcase` per case).

use super::run::{CaseResult, Outcome};
use super::suite::{Shard, Suite};

/// How many cases came out each way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Summary {
    pub passed: usize,
    pub failed: usize,
    pub skipped: usize,
    pub blessed: usize,
    pub broken: usize,
}

impl Summary {
    /// The exit code of the run: 2 when the suite is broken, 1 when a case changed, else 0.
    pub fn exit_code(&self) -> u8 {
        if self.broken > 0 {
            2
        } else if self.failed > 0 {
            1
        } else {
            0
        }
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let all = self.passed + self.failed + self.skipped + self.blessed + self.broken;
        write!(
            f,
            "{all} case{}: {} passed, {} failed, {} skipped",
            if all == 1 { "" } else { "s" },
            self.passed,
            self.failed,
            self.skipped
        )?;
        if self.blessed > 0 {
            write!(f, ", {} blessed", self.blessed)?;
        }
        if self.broken > 0 {
            write!(f, ", {} broken", self.broken)?;
        }
        Ok(())
    }
}

impl Summary {
    /// The counts of outcomes named as `Outcome::name` names them.
    fn of_names<'a>(names: impl Iterator<Item = &'a str>) -> Summary {
        let mut s = Summary::default();
        for name in names {
            match name {
                "passed" => s.passed += 1,
                "failed" => s.failed += 1,
                "skipped" => s.skipped += 1,
                "blessed" => s.blessed += 1,
                _ => s.broken += 1,
            }
        }
        s
    }

    fn to_json(self) -> serde_json::Value {
        serde_json::json!({
            "passed": self.passed,
            "failed": self.failed,
            "skipped": self.skipped,
            "blessed": self.blessed,
            "broken": self.broken,
            "exit_code": self.exit_code(),
        })
    }
}

pub fn summary(results: &[CaseResult]) -> Summary {
    Summary::of_names(results.iter().map(|r| r.outcome.name()))
}

/// What the outcome says beyond its name.
fn detail(outcome: &Outcome) -> Option<String> {
    match outcome {
        Outcome::Passed => None,
        Outcome::Failed { why } => Some(why.clone()),
        Outcome::Skipped { reason } => Some(reason.clone()),
        Outcome::Blessed { path } => Some(path.display().to_string()),
        Outcome::Broken { error } => Some(error.clone()),
    }
}

/// The run as JSON: the suite, the shard, the summary, and every case with its settings,
/// its golden, how it was held to it and every number of the comparison.
pub fn json(suite: &Suite, shard: Option<Shard>, results: &[CaseResult]) -> serde_json::Value {
    let s = summary(results);
    let cases: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            serde_json::json!({
                "name": r.name,
                "scene": r.scene.display().to_string(),
                "outcome": r.outcome.name(),
                "detail": detail(&r.outcome),
                "backend": r.backend.name(),
                "identity": r.identity.as_ref().map(|i| serde_json::json!({
                    "device": i.device,
                    "driver": i.driver,
                })),
                "settings": r.settings.map(|s| serde_json::json!({
                    "width": s.width,
                    "height": s.height,
                    "depth": s.depth,
                })),
                "golden": r.golden.as_ref().map(|g| g.display().to_string()),
                "expectation": r.expectation,
                "comparison": r.comparison.as_ref().map(|c| c.to_json(&r.checks)),
                "seconds": r.seconds,
            })
        })
        .collect();
    serde_json::json!({
        "version": 1,
        "suite": suite.dir.display().to_string(),
        "shard": shard.map(|s| s.to_string()),
        "summary": s.to_json(),
        "cases": cases,
    })
}

/// `text` with XML's five special characters escaped, and control characters XML 1.0
/// cannot hold dropped.
fn xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// The run as JUnit XML: one `testsuite` (the suite), one `testcase` per case, a changed
/// case a `failure`, a broken one an `error`, a skipped one `skipped`.
pub fn junit(suite: &Suite, results: &[CaseResult]) -> String {
    junit_of(&json(suite, None, results))
}

/// JUnit XML of a run's JSON (`json`, or shards merged by [`merge`]).
pub fn junit_of(run: &serde_json::Value) -> String {
    let cases = run["cases"].as_array().map_or(&[][..], |c| c.as_slice());
    let s = Summary::of_names(
        cases
            .iter()
            .map(|c| c["outcome"].as_str().unwrap_or_default()),
    );
    let suite = run["suite"].as_str().unwrap_or("suite");
    let name = xml(std::path::Path::new(suite)
        .file_name()
        .map_or(suite.into(), |n| n.to_string_lossy())
        .as_ref());
    let seconds: f64 = cases.iter().filter_map(|c| c["seconds"].as_f64()).sum();
    let totals = format!(
        "tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{seconds:.3}\"",
        cases.len(),
        s.failed,
        s.broken,
        s.skipped
    );
    let mut out = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"paprsek test\" {totals}>\n  \
         <testsuite name=\"{name}\" {totals}>\n"
    );
    for c in cases {
        let text = |field: &str| c[field].as_str().unwrap_or_default().to_owned();
        out.push_str(&format!(
            "    <testcase classname=\"{name}\" name=\"{}\" file=\"{}\" time=\"{:.3}\"",
            xml(&text("name")),
            xml(&text("scene")),
            c["seconds"].as_f64().unwrap_or(0.0)
        ));
        let detail = xml(&text("detail"));
        let body = match c["outcome"].as_str().unwrap_or_default() {
            "failed" => Some(format!(
                "<failure message=\"{detail}\" type=\"changed\">{}</failure>",
                xml(&failure_text(c))
            )),
            "skipped" => Some(format!("<skipped message=\"{detail}\"/>")),
            "broken" => Some(format!("<error message=\"{detail}\" type=\"broken\"/>")),
            _ => None,
        };
        match body {
            None => out.push_str("/>\n"),
            Some(b) => out.push_str(&format!(">\n      {b}\n    </testcase>\n")),
        }
    }
    out.push_str("  </testsuite>\n</testsuites>\n");
    out
}

/// The numbers of a changed case (its JSON), for a JUnit failure's text.
fn failure_text(c: &serde_json::Value) -> String {
    let n = |field: &str| c["comparison"][field].as_f64().unwrap_or(f64::NAN);
    format!(
        "scene {}; golden {}; held to {}; on {} / {}\nFLIP mean {:.5}, 99th percentile {:.5}; \
         pixels over 2/255 {:.4}%; RMSE {:.6}; largest difference {:.6}",
        c["scene"].as_str().unwrap_or_default(),
        c["golden"].as_str().unwrap_or_default(),
        c["expectation"].as_str().unwrap_or("-"),
        c["identity"]["device"].as_str().unwrap_or_default(),
        c["identity"]["driver"].as_str().unwrap_or_default(),
        n("flip_mean"),
        n("flip_p99"),
        100.0 * n("over_tolerance_share"),
        n("rmse"),
        n("max_difference")
    )
}

/// The shards' JSON (`runs`, each as `json` wrote it) joined into one run: their cases in
/// name order and the summary of them all. An error where they are not shards of one
/// suite, or a case was run twice.
pub fn merge(runs: &[(String, serde_json::Value)]) -> crate::Result<serde_json::Value> {
    let invalid = |why: String| crate::Error::Invalid(why);
    let mut suite: Option<&str> = None;
    let mut cases: Vec<serde_json::Value> = Vec::new();
    for (label, run) in runs {
        if run["version"] != 1 || !run["cases"].is_array() {
            return Err(invalid(format!(
                "{label}: not the JSON of a `paprsek test` run"
            )));
        }
        let this = run["suite"].as_str().unwrap_or_default();
        match suite {
            Some(s) if s != this => {
                return Err(invalid(format!(
                    "{label} is of the suite {this}, the others of {s}"
                )))
            }
            _ => suite = Some(this),
        }
        for case in run["cases"].as_array().expect("checked above") {
            if cases.iter().any(|c| c["name"] == case["name"]) {
                return Err(invalid(format!(
                    "{label}: case {} is in two of the runs",
                    case["name"]
                )));
            }
            cases.push(case.clone());
        }
    }
    cases.sort_by(|a, b| a["name"].as_str().cmp(&b["name"].as_str()));
    let s = Summary::of_names(
        cases
            .iter()
            .map(|c| c["outcome"].as_str().unwrap_or_default()),
    );
    Ok(serde_json::json!({
        "version": 1,
        "suite": suite.unwrap_or_default(),
        "shard": null,
        "merged": runs.len(),
        "summary": s.to_json(),
        "cases": cases,
    }))
}

/// The summary a run's JSON records.
pub fn summary_of(run: &serde_json::Value) -> Summary {
    let n = |field: &str| run["summary"][field].as_u64().unwrap_or(0) as usize;
    Summary {
        passed: n("passed"),
        failed: n("failed"),
        skipped: n("skipped"),
        blessed: n("blessed"),
        broken: n("broken"),
    }
}
