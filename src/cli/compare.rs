//! `paprsek compare`: two images held against each other, the exit code says whether they match.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use paprsek::{Error, Result};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// The reference image.
    pub(crate) reference: PathBuf,
    /// The image to test against it.
    pub(crate) test: PathBuf,
    /// The metric the threshold applies to: over-tolerance (share of pixels over the
    /// tolerance), flip-mean, flip-p99, rmse, psnr (passes when at least the threshold),
    /// max-diff.
    #[arg(long, default_value = "over-tolerance")]
    pub(crate) metric: String,
    /// The largest value of the metric that passes (the smallest, for psnr). Default per
    /// metric: over-tolerance 0.001, flip-mean 0.002, flip-p99 0.05, rmse 0.005, psnr 45,
    /// max-diff 0.
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) threshold: Option<f64>,
    /// Per-channel tolerance in 8-bit steps for counting differing pixels.
    #[arg(long, default_value_t = 2)]
    pub(crate) tolerance: u8,
    /// Write a difference image for a person to look at.
    #[arg(long)]
    pub(crate) diff: Option<PathBuf>,
    /// What the difference image shows: the FLIP error map in magma, or the absolute
    /// difference amplified 8 times.
    #[arg(long, value_enum, default_value_t = DiffKind::Flip)]
    pub(crate) diff_kind: DiffKind,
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

pub(crate) fn compare_images(args: &CompareArgs) -> Result<bool> {
    use paprsek::compare::{compare, difference_image, flip_image, Metric};
    use paprsek::image::{Image, ImageFormat};
    let metric = Metric::from_name(&args.metric).ok_or_else(|| {
        let names: Vec<_> = Metric::ALL.iter().map(|m| m.name()).collect();
        Error::Invalid(format!(
            "unknown metric `{}`; the metrics are {}",
            args.metric,
            names.join(", ")
        ))
    })?;
    let threshold = args.threshold.unwrap_or(metric.default_threshold());
    metric.check_threshold(threshold)?;
    if let Some(diff) = &args.diff {
        ImageFormat::from_path(diff)?;
        paprsek::image::check_output_path(diff)?;
    }
    let (reference, reference_kind) = Image::load_described(&args.reference)?;
    let (test, test_kind) = Image::load_described(&args.test)?;
    let c = compare(&reference, &test, args.tolerance)?;
    let describe = |path: &Path, image: &Image, kind: &str| {
        format!(
            "{} ({}x{}, {kind})",
            path.display(),
            image.width,
            image.height
        )
    };
    println!(
        "reference: {}",
        describe(&args.reference, &reference, &reference_kind)
    );
    println!("test:      {}", describe(&args.test, &test, &test_kind));
    println!(
        "FLIP mean {:.5}; percentiles 50th {:.5}, 90th {:.5}, 99th {:.5}",
        c.flip_mean, c.flip_p50, c.flip_p90, c.flip_p99
    );
    println!(
        "RMSE {:.6}; PSNR {:.2} dB; largest difference {:.5} ({}/255)",
        c.rmse, c.psnr, c.max_difference, c.max_difference_8bit
    );
    println!(
        "pixels over {}/255 in some channel: {} of {} ({:.4}%)",
        c.tolerance,
        c.over_tolerance(),
        c.pixels,
        100.0 * c.over_tolerance() as f64 / c.pixels.max(1) as f64
    );
    if c.non_finite != (0, 0) {
        println!(
            "NaN or Inf values: {} in the reference, {} in the test image (always a failure)",
            c.non_finite.0, c.non_finite.1
        );
    }
    if let Some(path) = &args.diff {
        let image = match args.diff_kind {
            DiffKind::Flip => flip_image(&c, reference.width, reference.height),
            DiffKind::Abs => difference_image(&reference, &test, 8.0),
        };
        image.save(path)?;
        println!("wrote {}", path.display());
    }
    let pass = c.passes(metric, threshold);
    let relation = if metric.higher_is_better() {
        ">="
    } else {
        "<="
    };
    println!(
        "{}: {} {:.6} (threshold {relation} {})",
        if pass { "pass" } else { "FAIL" },
        metric.name(),
        c.value(metric),
        threshold
    );
    Ok(pass)
}
