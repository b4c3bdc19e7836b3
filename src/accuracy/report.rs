//! An accuracy run's results as `accuracy.md` (a table and the answers), `accuracy.csv`
//! and `accuracy.json` (schema in docs/ACCURACY.md), and the answers one line per scene for
//! a summary of several.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Measured, ReferenceInfo, Row};

/// Version of the JSON layout (`version` in accuracy.json).
pub const JSON_VERSION: u32 = 2;

/// Everything one scene's run found.
#[derive(Debug, Clone, Serialize)]
pub struct AccuracyReport {
    pub version: u32,
    pub scene: String,
    pub device: String,
    pub driver: String,
    pub width: u32,
    pub height: u32,
    /// Timed frames per setting.
    pub repeat: u32,
    pub quick: bool,
    pub reference: ReferenceInfo,
    pub rows: Vec<Row>,
    pub answers: Answers,
}

/// A cost and what it buys: the time ratio against a base setting, and the FLIP mean and
/// RMSE of both.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trade {
    pub base: f64,
    pub time_ratio: f64,
    pub flip_before: f64,
    pub flip_after: f64,
    pub rmse_before: f64,
    pub rmse_after: f64,
}

impl Trade {
    fn between(base: &Measured, other: &Measured) -> Trade {
        Trade {
            base: base.frame_ms,
            time_ratio: other.frame_ms / base.frame_ms,
            flip_before: base.flip_mean,
            flip_after: other.flip_mean,
            rmse_before: base.rmse,
            rmse_after: other.rmse,
        }
    }

    fn describe(&self) -> String {
        format!(
            "{:.2}x the time; FLIP {:.4} -> {:.4}, RMSE {:.2e} -> {:.2e}",
            self.time_ratio, self.flip_before, self.flip_after, self.rmse_before, self.rmse_after
        )
    }
}

/// The questions docs/ACCURACY.md answers, for one scene; `None` where the grid lacked the
/// settings (a failed row, or `--quick`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Answers {
    /// float64 against the default (float32).
    pub float64: Option<Trade>,
    /// Each step up the grid's samples per pixel (doublings in the full grid): (from, to,
    /// trade).
    pub samples: Vec<(u32, u32, Trade)>,
    /// Where the scene stops changing visibly (from the reference's depth search).
    pub visible_depth: u32,
    /// No cutoff against the default cutoff: what the cutoff saves is 1 - 1/time_ratio.
    pub no_cutoff: Option<Trade>,
    /// The thesis's numerics against the robust default.
    pub thesis_numerics: Option<Trade>,
    /// The fastest setting within FLIP mean 0.01 of the converged picture, and those that
    /// cannot be told from it by their times.
    pub cheapest_within_flip_001: Option<Cheapest>,
}

/// The recommendation: of the settings within FLIP mean 0.01, the fastest, unless others
/// are within its measured noise (their timed frames' ranges overlap its): then the first
/// of them in the grid's order (the default first), so that runs whose timings differ by
/// their noise give the same answer, and the others are named.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cheapest {
    pub label: String,
    /// Its median frame time and FLIP mean.
    pub frame_ms: f64,
    pub flip_mean: f64,
    /// The other settings within FLIP 0.01 whose times are within the measured noise.
    pub within_noise: Vec<String>,
}

/// The shortest and longest of a setting's timed frames.
fn time_range(m: &Measured) -> (f64, f64) {
    let lo = m.frames_ms.iter().copied().fold(m.frame_ms, f64::min);
    let hi = m.frames_ms.iter().copied().fold(m.frame_ms, f64::max);
    (lo, hi)
}

/// The recommendation among `rows` (see [`Cheapest`]).
fn cheapest(rows: &[Row]) -> Option<Cheapest> {
    let good: Vec<(&Row, &Measured)> = rows
        .iter()
        .filter_map(|r| r.measured().map(|m| (r, m)))
        .filter(|(_, m)| m.flip_mean <= 0.01)
        .collect();
    let (_, fastest) = good
        .iter()
        .min_by(|x, y| x.1.frame_ms.total_cmp(&y.1.frame_ms))?;
    let (lo, hi) = time_range(fastest);
    let tied: Vec<&(&Row, &Measured)> = good
        .iter()
        .filter(|(_, m)| {
            let (l, h) = time_range(m);
            l <= hi && lo <= h
        })
        .collect();
    // The grid lists the default first: it wins a tie, then the grid's order.
    let (chosen, m) = tied
        .iter()
        .find(|(r, _)| r.setting.is_default)
        .or_else(|| tied.first())
        .map(|(r, m)| (*r, *m))?;
    Some(Cheapest {
        label: chosen.setting.label.clone(),
        frame_ms: m.frame_ms,
        flip_mean: m.flip_mean,
        within_noise: tied
            .iter()
            .filter(|(r, _)| r.setting.label != chosen.setting.label)
            .map(|(r, _)| r.setting.label.clone())
            .collect(),
    })
}

/// The answers the rows give.
pub fn answers(rows: &[Row], reference: &ReferenceInfo) -> Answers {
    let find = |pred: &dyn Fn(&Row) -> bool| rows.iter().find(|r| pred(r)).and_then(Row::measured);
    let default = find(&|r| r.setting.is_default);
    let mut a = Answers {
        visible_depth: reference.visible_depth,
        ..Answers::default()
    };
    let Some(base) = default else {
        return a;
    };
    let d = rows[0].setting.knobs;
    let only = |r: &Row, group: &str| r.setting.group == group;
    a.float64 = find(&|r| only(r, "precision")).map(|m| Trade::between(base, m));
    let mut by_samples: Vec<(u32, &Measured)> = vec![(1, base)];
    by_samples.extend(
        rows.iter()
            .filter(|r| only(r, "samples"))
            .filter_map(|r| r.measured().map(|m| (r.setting.knobs.samples, m))),
    );
    by_samples.sort_by_key(|(n, _)| *n);
    for pair in by_samples.windows(2) {
        let ((n0, m0), (n1, m1)) = (pair[0], pair[1]);
        a.samples.push((n0, n1, Trade::between(m0, m1)));
    }
    a.no_cutoff = find(&|r| only(r, "cutoff") && r.setting.knobs.cutoff == 0.0)
        .map(|m| Trade::between(base, m));
    a.thesis_numerics = find(&|r| {
        only(r, "numerics")
            && r.setting.knobs.numerics.intersect != d.numerics.intersect
            && r.setting.knobs.numerics.offset != d.numerics.offset
    })
    .map(|m| Trade::between(base, m));
    a.cheapest_within_flip_001 = cheapest(rows);
    a
}

impl AccuracyReport {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plain data serializes") + "\n"
    }

    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "label,group,is_default,precision,samples,depth,cutoff,intersect,offset,schedule,\
             status,frame_ms,flip_mean,flip_p99,rmse,max_difference,share_over_1_255,rays,\
             pareto,error\n",
        );
        for r in &self.rows {
            let k = &r.setting.knobs;
            let mut fields = vec![
                csv_text(&r.setting.label),
                r.setting.group.to_owned(),
                r.setting.is_default.to_string(),
                k.precision.to_string(),
                k.samples.to_string(),
                k.depth.to_string(),
                k.cutoff.to_string(),
                k.numerics.intersect.name().to_owned(),
                k.numerics.offset.name().to_owned(),
            ];
            match &r.outcome {
                super::Outcome::Ok(m) => fields.extend([
                    m.schedule.to_owned(),
                    "ok".to_owned(),
                    format!("{:.6}", m.frame_ms),
                    format!("{:.6}", m.flip_mean),
                    format!("{:.6}", m.flip_p99),
                    format!("{:.3e}", m.rmse),
                    format!("{:.3e}", m.max_difference),
                    format!("{:.6}", m.share_over_1_255),
                    m.rays.to_string(),
                    r.pareto.to_string(),
                    String::new(),
                ]),
                super::Outcome::Failed { error } => {
                    fields.extend([k.schedule.to_owned(), "failed".to_owned()]);
                    fields.extend(std::iter::repeat_n(String::new(), 7));
                    fields.extend([r.pareto.to_string(), csv_text(error)]);
                }
            }
            let _ = writeln!(out, "{}", fields.join(","));
        }
        out
    }

    /// The table and the answers in Markdown.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# What accuracy costs: {}\n", self.scene);
        let _ = writeln!(
            out,
            "Device: {} ({}); {}x{}; median of {} GPU frame(s) per setting{}.\n",
            self.device,
            self.driver,
            self.width,
            self.height,
            self.repeat,
            if self.quick { "; --quick grid" } else { "" }
        );
        let _ = writeln!(out, "{}\n", self.reference.explain());
        let _ = writeln!(
            out,
            "Errors are against the converged reference. FLIP (mean, 99th percentile) is on \
             the images as a display shows them; RMSE, the largest difference and the share \
             of pixels off by more than 1/255 are on the linear float images, unclamped. \
             `P` marks the Pareto front (no setting is both faster and closer), `*` the \
             default.\n"
        );
        out.push_str(
            "| setting | ran as | ms | x default | FLIP mean | FLIP p99 | RMSE | max diff | > 1/255 | rays | |\n\
             |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
        );
        let base = self
            .rows
            .iter()
            .find(|r| r.setting.is_default)
            .and_then(Row::measured)
            .map(|m| m.frame_ms);
        for r in &self.rows {
            let mark = format!(
                "{}{}",
                if r.setting.is_default { "*" } else { "" },
                if r.pareto { "P" } else { "" }
            );
            match &r.outcome {
                super::Outcome::Ok(m) => {
                    let _ = writeln!(
                        out,
                        "| {} | {} {} | {:.3} | {} | {:.4} | {:.4} | {:.2e} | {:.2e} | {:.3}% | {} | {mark} |",
                        r.setting.label,
                        m.schedule,
                        r.setting.knobs.precision,
                        m.frame_ms,
                        base.map_or("-".into(), |b| format!("{:.2}", m.frame_ms / b)),
                        m.flip_mean,
                        m.flip_p99,
                        m.rmse,
                        m.max_difference,
                        100.0 * m.share_over_1_255,
                        m.rays
                    );
                }
                super::Outcome::Failed { error } => {
                    let _ = writeln!(
                        out,
                        "| {} | failed: {} | | | | | | | | | {mark} |",
                        r.setting.label,
                        error.replace('|', "/").replace('\n', " ")
                    );
                }
            }
        }
        out.push_str("\n## Answers\n\n");
        for line in self.answer_lines() {
            let _ = writeln!(out, "- {line}");
        }
        out
    }

    /// The answers as sentences.
    pub fn answer_lines(&self) -> Vec<String> {
        let a = &self.answers;
        let mut out = Vec::new();
        match &a.float64 {
            Some(t) => out.push(format!("float64: {}", t.describe())),
            None => out.push("float64: not measured (see the table)".into()),
        }
        let same = |group: &str| {
            self.rows
                .iter()
                .find(|r| r.setting.group == group)
                .and_then(Row::measured)
                .and_then(|m| m.against_cpu)
        };
        if let (Some(single), Some(double)) = (same("default"), same("precision")) {
            out.push(format!(
                "against the CPU reference at the same settings: f32 off by at most {:.2e} \
                 (RMSE {:.2e}), f64 by at most {:.2e} (RMSE {:.2e})",
                single.max_difference, single.rmse, double.max_difference, double.rmse
            ));
        }
        for (from, to, t) in &a.samples {
            out.push(format!("spp {from} -> {to}: {}", t.describe()));
        }
        out.push(format!(
            "the picture stops changing visibly (1/255) at depth {} (the scene asks for {})",
            a.visible_depth, self.rows[0].setting.knobs.depth
        ));
        if let Some(t) = &a.no_cutoff {
            out.push(format!(
                "the default cutoff saves {:.1}% of the time against none; without it {}",
                100.0 * (1.0 - 1.0 / t.time_ratio),
                t.describe()
            ));
        }
        if let Some(t) = &a.thesis_numerics {
            out.push(format!(
                "the robust methods cost {:.2}x the thesis's time; the thesis's numerics: {}",
                1.0 / t.time_ratio,
                t.describe()
            ));
        }
        match &a.cheapest_within_flip_001 {
            Some(c) => out.push(format!(
                "cheapest within FLIP 0.01 of the converged picture: {} ({:.3} ms, FLIP \
                 {:.4}){}",
                c.label,
                c.frame_ms,
                c.flip_mean,
                if c.within_noise.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; within its measured noise (timed frames that overlap): {}",
                        c.within_noise.join(", ")
                    )
                }
            )),
            None => out.push("no setting came within FLIP 0.01 of the converged picture".into()),
        }
        out
    }

    /// One line of a several-scene summary table (`summary_header`).
    pub fn summary_row(&self) -> String {
        let a = &self.answers;
        let trade = |t: &Option<Trade>| {
            t.map_or("-".into(), |t| {
                format!(
                    "{:.2}x; FLIP {:.4} -> {:.4}",
                    t.time_ratio, t.flip_before, t.flip_after
                )
            })
        };
        let doubling = a
            .samples
            .iter()
            .map(|(f, to, t)| format!("{f}->{to} {:.2}x/{:.4}", t.time_ratio, t.flip_after))
            .collect::<Vec<_>>()
            .join(", ");
        format!(
            "| {} | {} | {} | {} of {} | {} | {} | {} |",
            self.scene,
            trade(&a.float64),
            if doubling.is_empty() {
                "-".into()
            } else {
                doubling
            },
            a.visible_depth,
            self.rows[0].setting.knobs.depth,
            a.no_cutoff.map_or("-".into(), |t| format!(
                "saves {:.1}%; FLIP {:.4} -> {:.4}",
                100.0 * (1.0 - 1.0 / t.time_ratio),
                t.flip_after,
                t.flip_before
            )),
            a.thesis_numerics.map_or("-".into(), |t| format!(
                "{:.2}x; FLIP {:.4} (thesis {:.4})",
                1.0 / t.time_ratio,
                t.flip_before,
                t.flip_after
            )),
            a.cheapest_within_flip_001
                .as_ref()
                .map_or("none".into(), |c| format!(
                    "{} ({:.2} ms, {:.4}){}",
                    c.label,
                    c.frame_ms,
                    c.flip_mean,
                    if c.within_noise.is_empty() {
                        String::new()
                    } else {
                        format!(", {} more within noise", c.within_noise.len())
                    }
                ))
        )
    }
}

/// A CSV field: quoted, with quotes doubled.
fn csv_text(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\"").replace('\n', " "))
}

/// The header of the summary table whose lines `summary_row` writes.
pub const SUMMARY_HEADER: &str = "| scene | f64: time, FLIP f32 -> f64 | each doubling of spp: time x / FLIP | visible depth | cutoff (default against none) | robust methods: time x, FLIP (thesis) | cheapest within FLIP 0.01 |\n|---|---|---|---|---|---|---|";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accuracy::{grid, Measured, Outcome};

    fn report() -> AccuracyReport {
        let rows: Vec<Row> = grid(3, 5, true)
            .into_iter()
            .enumerate()
            .map(|(i, setting)| {
                let outcome = if setting.group == "precision" {
                    Outcome::Failed {
                        error: "no \"float64\", here".into(),
                    }
                } else {
                    Outcome::Ok(Measured {
                        schedule: "wavefront",
                        frame_ms: 10.0 + i as f64,
                        frames_ms: vec![10.0 + i as f64],
                        flip_mean: 0.02 / (1.0 + i as f64),
                        flip_p99: 0.1,
                        rmse: 0.01,
                        max_difference: 0.5,
                        share_over_1_255: 0.1,
                        rays: 100,
                        against_cpu: None,
                    })
                };
                Row {
                    setting,
                    outcome,
                    pareto: false,
                }
            })
            .collect();
        let info: ReferenceInfo = serde_json::from_str(
            r#"{"key":"k","width":4,"height":3,"depth":64,"cutoff":0.0,"samples":16,
                "convergence":{"tree_max_change":0.0002,"rays_per_pixel":100.0,
                "samples_rmse_change":0.0004,"max_samples":64},"branching":false,
                "cutoff_steps":[],"cutoff_converged":true,"rays_per_pixel":2.0,
                "visible_depth":2,"sample_steps":[{"value":1,"change_to_next":0.1}],
                "samples_converged":true,"build_seconds":1.0}"#,
        )
        .unwrap();
        let answers = answers(&rows, &info);
        AccuracyReport {
            version: JSON_VERSION,
            scene: "s".into(),
            device: "d".into(),
            driver: "v".into(),
            width: 4,
            height: 3,
            repeat: 1,
            quick: true,
            reference: info,
            rows,
            answers,
        }
    }

    #[test]
    fn every_output_has_a_row_per_setting_and_says_why_one_failed() {
        let r = report();
        let csv = r.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), r.rows.len() + 1);
        let columns = lines[0].split(',').count();
        for line in &lines[1..] {
            // Quoted fields hold no commas except the error's, whose quotes are doubled.
            let unquoted: String = line.split('"').step_by(2).collect();
            assert_eq!(unquoted.split(',').count(), columns, "{line}");
        }
        assert!(csv.contains("failed") && csv.contains("no \"\"float64\"\", here"));
        let md = r.to_markdown();
        assert_eq!(md.matches("\n| ").count(), r.rows.len() + 1, "{md}");
        assert!(md.contains("failed: no \"float64\", here"));
        let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        assert_eq!(json["version"], JSON_VERSION);
        assert_eq!(json["rows"].as_array().unwrap().len(), r.rows.len());
        assert_eq!(json["rows"][1]["status"], "failed");
        assert_eq!(json["rows"][0]["status"], "ok");
        assert_eq!(json["rows"][0]["setting"]["knobs"]["precision"], "f32");
        assert_eq!(
            json["rows"][0]["setting"]["knobs"]["numerics"]["intersect"],
            "robust"
        );
        assert!(r.answers.float64.is_none(), "the f64 row failed");
        // The cheapest row within FLIP 0.01: flip 0.02 / (1 + i) <= 0.01 from i = 1 on,
        // and time grows with i; row 1 failed, so row 2.
        assert_eq!(
            r.answers
                .cheapest_within_flip_001
                .as_ref()
                .map(|c| c.label.as_str()),
            Some(r.rows[2].setting.label.as_str())
        );
        assert!(r.summary_row().starts_with("| s |"));
        assert_eq!(
            r.summary_row().matches('|').count(),
            SUMMARY_HEADER.lines().next().unwrap().matches('|').count()
        );
    }

    /// Row `i` of the quick grid measured with timed frames `frames` and FLIP `flip`.
    fn measured_rows(rows: &[(f64, &[f64])]) -> Vec<Row> {
        grid(3, 5, true)
            .into_iter()
            .zip(rows)
            .map(|(setting, (flip, frames))| {
                let mut sorted = frames.to_vec();
                sorted.sort_by(f64::total_cmp);
                Row {
                    setting,
                    outcome: Outcome::Ok(Measured {
                        schedule: "wavefront",
                        frame_ms: sorted[sorted.len() / 2],
                        frames_ms: frames.to_vec(),
                        flip_mean: *flip,
                        flip_p99: 0.1,
                        rmse: 0.01,
                        max_difference: 0.5,
                        share_over_1_255: 0.1,
                        rays: 100,
                        against_cpu: None,
                    }),
                    pareto: false,
                }
            })
            .collect()
    }

    #[test]
    fn settings_within_the_measured_noise_give_the_same_recommendation() {
        // Row 0 is the default. Rows 0, 2 and 3 are good (FLIP <= 0.01); 3 is the fastest
        // by its median, and its frames overlap 0's: a tie, which the default wins, with 3
        // named. Row 2 is slower than every frame of 3.
        let run = |three: &[f64]| {
            let rows = measured_rows(&[
                (0.005, &[10.0, 10.4, 10.8]),
                (0.05, &[1.0, 1.0, 1.0]),
                (0.008, &[14.0, 14.1, 14.2]),
                (0.009, three),
            ]);
            cheapest(&rows).unwrap()
        };
        let first = run(&[9.7, 9.9, 10.1]);
        let again = run(&[10.5, 10.6, 10.7]);
        assert_eq!(first.label, grid(3, 5, true)[0].label);
        assert_eq!(
            first,
            Cheapest {
                frame_ms: first.frame_ms,
                ..again.clone()
            }
        );
        assert_eq!(first.within_noise, [grid(3, 5, true)[3].label.clone()]);
        // Clearly faster than every frame of the default: it is the answer, alone.
        let faster = run(&[5.0, 5.1, 5.2]);
        assert_eq!(faster.label, grid(3, 5, true)[3].label);
        assert!(faster.within_noise.is_empty());
    }
}
