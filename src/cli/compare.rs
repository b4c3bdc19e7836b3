//! `paprsek compare`: two images held against each other, the exit code says whether they match.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use paprsek::compare::{difference_image, flip_image, Check, Comparison, Metric};
use paprsek::image::{Image, ImageFormat};
use paprsek::{Error, Result};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// The reference image.
    pub(crate) reference: PathBuf,
    /// The image to test against it.
    pub(crate) test: PathBuf,
    /// A metric and the threshold it must meet, as NAME (its default threshold) or
    /// NAME=THRESHOLD; give it again to hold the pair to several, which must all pass.
    /// Metrics: over-tolerance (share of pixels over the tolerance), flip-mean, flip-p99,
    /// rmse, psnr (passes when at least the threshold), max-diff. Default thresholds:
    /// over-tolerance 0.001, flip-mean 0.002, flip-p99 0.05, rmse 0.005, psnr 45,
    /// max-diff 0. Without any, over-tolerance.
    #[arg(long = "metric", value_name = "NAME[=THRESHOLD]")]
    pub(crate) metrics: Vec<String>,
    /// The threshold of a single `--metric NAME` (the same as `--metric NAME=THRESHOLD`).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) threshold: Option<f64>,
    /// Per-channel tolerance in 8-bit steps for counting differing pixels (0 to 255).
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = super::options::whole::<u8>(0, 255))]
    pub(crate) tolerance: u8,
    /// Write a difference image for a person to look at.
    #[arg(long)]
    pub(crate) diff: Option<PathBuf>,
    /// What the difference image shows: the FLIP error map in magma, or the absolute
    /// difference amplified 8 times.
    #[arg(long, value_enum, default_value_t = DiffKind::Flip)]
    pub(crate) diff_kind: DiffKind,
    /// Write every metric and each check's result as JSON to FILE; `-` writes it to
    /// standard output, and the report to standard error.
    #[arg(long, value_name = "FILE")]
    pub(crate) json: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum DiffKind {
    Flip,
    Abs,
}

/// `paprsek compare`: 0 within the threshold, 1 over it (the images differ), 2 when they
/// could not be compared or the difference image could not be written, so that CI tells
/// a regression from a broken artifact path.
pub(crate) fn compare(args: &CompareArgs) -> ExitCode {
    match compare_images(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::from(2)
        }
    }
}

/// The checks the arguments ask for: each `--metric`, or over-tolerance; `--threshold`
/// sets the one metric given without a threshold of its own.
fn checks(args: &CompareArgs) -> Result<Vec<Check>> {
    let mut given = args.metrics.clone();
    if given.is_empty() {
        given.push(Metric::OverTolerance.name().to_owned());
    }
    if let Some(threshold) = args.threshold {
        match &mut given[..] {
            [one] if !one.contains('=') => *one = format!("{one}={threshold}"),
            _ => {
                return Err(Error::Invalid(
                    "--threshold sets the threshold of a single --metric NAME; with several \
                     metrics, or one that has its own, give each as --metric NAME=THRESHOLD"
                        .into(),
                ))
            }
        }
    }
    given.iter().map(|g| Check::parse(g)).collect()
}

/// The image at `path` as JSON: where it is, its size and its kind.
fn described(path: &Path, image: &Image, kind: &str) -> serde_json::Value {
    serde_json::json!({
        "path": path.display().to_string(),
        "width": image.width,
        "height": image.height,
        "kind": kind,
    })
}

pub(crate) fn compare_images(args: &CompareArgs) -> Result<bool> {
    let checks = checks(args)?;
    if let Some(diff) = &args.diff {
        ImageFormat::from_path(diff)?;
        paprsek::image::check_output_path(diff)?;
    }
    if let Some(json) = &args.json {
        super::output::check_output(json)?;
    }
    // With the JSON on standard output, the report goes to standard error.
    let to_stdout = args.json.as_deref().is_some_and(super::output::is_stdout);
    let say = |text: String| {
        if to_stdout {
            super::say::note(text);
        } else {
            super::say::data_line(text);
        }
    };
    let (reference, reference_kind) = Image::load_described(&args.reference)?;
    let (test, test_kind) = Image::load_described(&args.test)?;
    let c = paprsek::compare::compare(&reference, &test, args.tolerance)?;
    print_metrics(
        &c,
        args,
        (&reference, &reference_kind),
        (&test, &test_kind),
        &say,
    );
    if let Some(path) = &args.diff {
        let image = match args.diff_kind {
            DiffKind::Flip => flip_image(&c, reference.width, reference.height),
            DiffKind::Abs => difference_image(&reference, &test, 8.0),
        };
        image.save(path)?;
        say(format!("wrote {}", path.display()));
    }
    for check in &checks {
        let pass = c.passes(check.metric, check.threshold);
        say(format!(
            "{}: {} {:.6} (threshold {} {})",
            if pass { "pass" } else { "FAIL" },
            check.metric.name(),
            c.value(check.metric),
            check.relation(),
            check.threshold
        ));
    }
    if let Some(path) = &args.json {
        let mut json = c.to_json(&checks);
        json["version"] = 1.into();
        json["reference"] = described(&args.reference, &reference, &reference_kind);
        json["test"] = described(&args.test, &test, &test_kind);
        let text = serde_json::to_string_pretty(&json).expect("plain data serializes") + "\n";
        if to_stdout {
            super::say::data(text);
        } else {
            paprsek::image::write_atomically(path, |out| {
                out.write_all(text.as_bytes()).map_err(|e| e.to_string())
            })?;
            say(format!("wrote {}", path.display()));
        }
    }
    Ok(checks.iter().all(|k| c.passes(k.metric, k.threshold)))
}

/// The two images and every metric, in words.
fn print_metrics(
    c: &Comparison,
    args: &CompareArgs,
    (reference, reference_kind): (&Image, &str),
    (test, test_kind): (&Image, &str),
    say: &dyn Fn(String),
) {
    let describe = |path: &Path, image: &Image, kind: &str| {
        format!(
            "{} ({}x{}, {kind})",
            path.display(),
            image.width,
            image.height
        )
    };
    say(format!(
        "reference: {}",
        describe(&args.reference, reference, reference_kind)
    ));
    say(format!(
        "test:      {}",
        describe(&args.test, test, test_kind)
    ));
    say(format!(
        "FLIP mean {:.5}; percentiles 50th {:.5}, 90th {:.5}, 99th {:.5}",
        c.flip_mean, c.flip_p50, c.flip_p90, c.flip_p99
    ));
    say(format!(
        "RMSE {:.6}; PSNR {:.2} dB; largest difference {:.5} ({}/255)",
        c.rmse, c.psnr, c.max_difference, c.max_difference_8bit
    ));
    say(format!(
        "pixels over {}/255 in some channel: {} of {} ({:.4}%)",
        c.tolerance,
        c.over_tolerance(),
        c.pixels,
        100.0 * c.over_tolerance() as f64 / c.pixels.max(1) as f64
    ));
    if c.non_finite != (0, 0) {
        say(format!(
            "NaN or Inf values: {} in the reference, {} in the test image (always a failure)",
            c.non_finite.0, c.non_finite.1
        ));
    }
}
