//! `paprsek test`: a suite of the user's scenes held to their goldens (docs/regression-testing.md).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use paprsek::regress::{self, Backend, Outcome, RunOptions, Shard, Suite};
use paprsek::{Error, Result};

use super::options::*;
use super::output::*;
use super::say::{data_line, note};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum BackendArg {
    Vulkan,
    Cpu,
}

#[derive(Args)]
pub(crate) struct TestArgs {
    /// The suite: a folder of scene files, with its goldens under golden/ and its settings
    /// in paprsek-test.toml.
    #[arg(required_unless_present = "merge")]
    pub(crate) suite: Option<PathBuf>,
    /// Join the JSON of a suite's shards (each run's --json) into one run's: its --json,
    /// --junit, summary and exit code.
    #[arg(
        long,
        num_args = 1..,
        value_name = "JSON",
        conflicts_with_all = ["suite", "bless", "report", "shard", "filter", "backend", "device"]
    )]
    pub(crate) merge: Vec<PathBuf>,
    /// Record every selected case's render as its golden (for this device and driver)
    /// instead of checking it.
    #[arg(long)]
    pub(crate) bless: bool,
    /// Write a static HTML report (index.html and its images) into DIR.
    #[arg(long, value_name = "DIR")]
    pub(crate) report: Option<PathBuf>,
    /// Write JUnit XML, one testcase per case (- writes it to standard output).
    #[arg(long, value_name = "FILE")]
    pub(crate) junit: Option<PathBuf>,
    /// Write every case's numbers as JSON (- writes it to standard output).
    #[arg(long, value_name = "FILE")]
    pub(crate) json: Option<PathBuf>,
    /// Run only the Kth of N disjoint parts of the suite (1/2 and 2/2 make the whole).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<Shard>,
    /// Run only the cases whose name contains PATTERN.
    #[arg(long, value_name = "PATTERN")]
    pub(crate) filter: Option<String>,
    /// The renderer of every case, over the suite's settings.
    #[arg(long, value_enum)]
    pub(crate) backend: Option<BackendArg>,
    /// The Vulkan device: an index or part of a name from `paprsek devices`.
    #[arg(long)]
    pub(crate) device: Option<String>,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
}

/// `paprsek test`: the exit code of the run (0 when every case passed or was blessed, 1 when
/// one changed, 2 when the suite itself is broken); the summary goes to stderr either way.
pub(crate) fn test(args: &TestArgs) -> Result<u8> {
    // A case's line is the data, unless the JSON or the JUnit takes standard output.
    let data_to_stderr = check_text_outputs(&[("--json", &args.json), ("--junit", &args.junit)])?;
    if let Some(dir) = &args.report {
        check_output_folder(dir)?;
    }
    let Some(suite_dir) = &args.suite else {
        return merge(args);
    };
    let mut suite = Suite::open(suite_dir)?;
    suite.select(args.filter.as_deref(), args.shard);
    let options = RunOptions {
        bless: args.bless,
        backend: args.backend.map(|b| match b {
            BackendArg::Vulkan => Backend::Vulkan,
            BackendArg::Cpu => Backend::Cpu,
        }),
        context: paprsek::gpu::context_options(args.device.clone()),
    };
    let bar = progress_bar(suite.cases.len() as u64, "cases");
    let results = regress::run(&suite, &options, &mut |done, _, case| {
        bar.set_position(done as u64);
        bar.set_message(case.to_owned());
    })?;
    bar.finish_and_clear();
    for r in &results {
        let line = match &r.outcome {
            Outcome::Passed => format!("ok      {}", r.name),
            Outcome::Failed { why } => format!("CHANGED {}: {why}", r.name),
            Outcome::Skipped { reason } => format!("skipped {}: {reason}", r.name),
            Outcome::Blessed { path } => format!("blessed {}: {}", r.name, path.display()),
            Outcome::Broken { error } => format!("BROKEN  {}: {error}", r.name),
        };
        if data_to_stderr {
            note(line);
        } else {
            data_line(line);
        }
    }
    if let Some(path) = &args.json {
        write_json(path, &regress::json(&suite, args.shard, &results))?;
    }
    if let Some(path) = &args.junit {
        write_text(path, &regress::junit(&suite, &results))?;
    }
    if let Some(dir) = &args.report {
        let index = regress::write_report(dir, &suite, &results)?;
        note(format_args!("wrote {}", index.display()));
    }
    let summary = regress::summary(&results);
    let shard = args
        .shard
        .map_or(String::new(), |s| format!(" (shard {s})"));
    eprintln!("paprsek test: {}{shard}: {summary}", suite.dir.display());
    Ok(summary.exit_code())
}

fn write_json(path: &Path, json: &serde_json::Value) -> Result<()> {
    write_text(
        path,
        &(serde_json::to_string_pretty(json).expect("plain data") + "\n"),
    )
}

/// `--merge`: the shards' JSON as one run.
fn merge(args: &TestArgs) -> Result<u8> {
    let mut runs = Vec::new();
    for path in &args.merge {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.clone(),
            source,
        })?;
        let json = serde_json::from_str(&text)
            .map_err(|e| Error::Invalid(format!("{}: not JSON ({e})", path.display())))?;
        runs.push((path.display().to_string(), json));
    }
    let merged = regress::merge(&runs)?;
    if let Some(path) = &args.json {
        write_json(path, &merged)?;
    }
    if let Some(path) = &args.junit {
        write_text(path, &regress::junit_of(&merged))?;
    }
    let summary = regress::summary_of(&merged);
    eprintln!(
        "paprsek test: {} ({} runs merged): {summary}",
        merged["suite"].as_str().unwrap_or_default(),
        runs.len()
    );
    Ok(summary.exit_code())
}
