//! Image metrics: FLIP (NVIDIA's perceptual difference, through `nv-flip`), RMSE, PSNR,
//! the largest difference and per-channel tolerances, and difference images for people.
//!
//! FLIP is computed on the 8-bit images a person sees (clamped, no gamma: as written to
//! PNG); RMSE, PSNR and the largest difference on the values clamped to [0, 1].

use crate::image::{is_non_finite_bits, quantize, Image};
use crate::{Error, Result};

/// How two images differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Mean of the FLIP error map (0 identical, 1 as different as can be).
    pub flip_mean: f32,
    /// FLIP error of the pixel at the 50th, 90th and 99th percentile.
    pub flip_p50: f32,
    pub flip_p90: f32,
    pub flip_p99: f32,
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB against a peak of 1; infinite for equal images.
    pub psnr: f64,
    /// Largest absolute difference of any channel.
    pub max_difference: f32,
    /// Largest difference in 8-bit steps.
    pub max_difference_8bit: u8,
    /// Pixels whose every 8-bit channel is within the tolerance.
    pub within_tolerance: usize,
    pub tolerance: u8,
    pub pixels: usize,
    /// NaN or Inf channel values in the reference and in the test image.
    pub non_finite: (usize, usize),
    /// The FLIP error map, one value per pixel.
    pub flip_map: Vec<f32>,
}

impl Comparison {
    pub fn fraction_within(&self) -> f64 {
        self.within_tolerance as f64 / self.pixels.max(1) as f64
    }

    pub fn over_tolerance(&self) -> usize {
        self.pixels - self.within_tolerance
    }

    /// The value of `metric` for this comparison.
    pub fn value(&self, metric: Metric) -> f64 {
        match metric {
            Metric::FlipMean => f64::from(self.flip_mean),
            Metric::FlipP99 => f64::from(self.flip_p99),
            Metric::Rmse => self.rmse,
            Metric::Psnr => self.psnr,
            Metric::MaxDifference => f64::from(self.max_difference),
            Metric::OverTolerance => self.over_tolerance() as f64 / self.pixels.max(1) as f64,
        }
    }

    /// Whether `metric` is within `threshold` and no value is NaN or Inf.
    pub fn passes(&self, metric: Metric, threshold: f64) -> bool {
        let v = self.value(metric);
        let within = if metric.higher_is_better() {
            v >= threshold
        } else {
            v <= threshold
        };
        within && self.non_finite == (0, 0)
    }
}

/// A metric held to a threshold: `name<=threshold` (or `>=` for PSNR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    pub metric: Metric,
    pub threshold: f64,
}

impl Check {
    /// A check from `NAME` (its default threshold) or `NAME=THRESHOLD`; an error names the
    /// metrics, or says why the threshold means nothing for its metric.
    pub fn parse(text: &str) -> Result<Check> {
        let (name, threshold) = match text.split_once('=') {
            Some((name, value)) => {
                let threshold = value.trim().parse::<f64>().map_err(|_| {
                    Error::Invalid(format!(
                        "`{text}`: expected METRIC=THRESHOLD with a number after `=`"
                    ))
                })?;
                (name.trim(), Some(threshold))
            }
            None => (text.trim(), None),
        };
        let metric = Metric::from_name(name).ok_or_else(|| {
            let names: Vec<_> = Metric::ALL.iter().map(|m| m.name()).collect();
            Error::Invalid(format!(
                "unknown metric `{name}`; the metrics are {}",
                names.join(", ")
            ))
        })?;
        let threshold = threshold.unwrap_or(metric.default_threshold());
        metric.check_threshold(threshold)?;
        Ok(Check { metric, threshold })
    }

    /// `<=`, or `>=` for a metric where higher is better.
    pub fn relation(&self) -> &'static str {
        if self.metric.higher_is_better() {
            ">="
        } else {
            "<="
        }
    }
}

/// A number for JSON: null where it is not finite (PSNR of equal images is infinite).
fn finite(v: f64) -> serde_json::Value {
    if v.is_finite() {
        v.into()
    } else {
        serde_json::Value::Null
    }
}

impl Comparison {
    /// Every metric of the comparison, and how each of `checks` came out, as JSON
    /// (docs/regression-testing.md lists the fields).
    pub fn to_json(&self, checks: &[Check]) -> serde_json::Value {
        let results: Vec<serde_json::Value> = checks
            .iter()
            .map(|c| {
                serde_json::json!({
                    "metric": c.metric.name(),
                    "value": finite(self.value(c.metric)),
                    "relation": c.relation(),
                    "threshold": c.threshold,
                    "pass": self.passes(c.metric, c.threshold),
                })
            })
            .collect();
        serde_json::json!({
            "pixels": self.pixels,
            "flip_mean": f64::from(self.flip_mean),
            "flip_p50": f64::from(self.flip_p50),
            "flip_p90": f64::from(self.flip_p90),
            "flip_p99": f64::from(self.flip_p99),
            "rmse": self.rmse,
            "psnr": finite(self.psnr),
            "max_difference": f64::from(self.max_difference),
            "max_difference_8bit": self.max_difference_8bit,
            "tolerance": self.tolerance,
            "over_tolerance": self.over_tolerance(),
            "over_tolerance_share": self.value(Metric::OverTolerance),
            "non_finite_reference": self.non_finite.0,
            "non_finite_test": self.non_finite.1,
            "checks": results,
            "pass": checks.iter().all(|c| self.passes(c.metric, c.threshold)),
        })
    }
}

/// What `--threshold` is applied to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    FlipMean,
    FlipP99,
    Rmse,
    /// Passes when at least the threshold (dB).
    Psnr,
    MaxDifference,
    /// Share of pixels over the tolerance, 0..1.
    OverTolerance,
}

impl Metric {
    pub const ALL: [Metric; 6] = [
        Metric::FlipMean,
        Metric::FlipP99,
        Metric::Rmse,
        Metric::Psnr,
        Metric::MaxDifference,
        Metric::OverTolerance,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Metric::FlipMean => "flip-mean",
            Metric::FlipP99 => "flip-p99",
            Metric::Rmse => "rmse",
            Metric::Psnr => "psnr",
            Metric::MaxDifference => "max-diff",
            Metric::OverTolerance => "over-tolerance",
        }
    }

    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    pub fn higher_is_better(self) -> bool {
        self == Metric::Psnr
    }

    /// The threshold a regression test uses when none is given: loose enough for the
    /// float32 rounding of another driver, tight enough to catch a sphere moved by one unit
    /// or a refractive index changed from 1.5 to 1.45 (test.txt; docs/testing.md has the
    /// measurements). `max-diff` is for renders from one device: identical or not.
    pub fn default_threshold(self) -> f64 {
        match self {
            Metric::FlipMean => 0.002,
            Metric::FlipP99 => 0.05,
            Metric::Rmse => 0.005,
            Metric::Psnr => 45.0,
            Metric::MaxDifference => 0.0,
            Metric::OverTolerance => 0.001,
        }
    }

    /// An error unless `threshold` means something for this metric: finite and not
    /// negative, and at most 1 for a share of pixels.
    pub fn check_threshold(self, threshold: f64) -> Result<()> {
        let upper = match self {
            Metric::OverTolerance => 1.0,
            Metric::FlipMean | Metric::FlipP99 => 1.0,
            _ => f64::MAX,
        };
        if threshold.is_finite() && (0.0..=upper).contains(&threshold) {
            Ok(())
        } else {
            Err(Error::Invalid(format!(
                "threshold {threshold} for {}: expected a number from 0 to {}",
                self.name(),
                if upper == f64::MAX {
                    "any finite value".to_owned()
                } else {
                    upper.to_string()
                }
            )))
        }
    }
}

fn flip_input(image: &Image) -> nv_flip::FlipImageRgb8 {
    nv_flip::FlipImageRgb8::with_data(image.width, image.height, &image.to_rgb8())
}

fn clamp(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// A per-channel tolerance on linear float values, unclamped: a channel agrees when
/// `|test - reference| <= max(floor, relative * |reference|)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatTolerance {
    pub relative: f32,
    pub floor: f32,
}

/// How a linear float image differs from a reference against a [`FloatTolerance`].
#[derive(Debug, Clone, PartialEq)]
pub struct FloatComparison {
    pub pixels: usize,
    /// Pixels with a channel outside the tolerance (NaN and Inf always are).
    pub outliers: usize,
    /// The pixel with the largest error relative to its tolerance: (x, y, reference, test).
    pub worst: Option<(u32, u32, [f32; 3], [f32; 3])>,
    /// Largest absolute difference of any channel, and of any channel within tolerance.
    pub max_difference: f32,
    pub max_difference_within: f32,
    /// NaN or Inf channel values (by bit pattern) in the reference and in the test image.
    pub non_finite: (usize, usize),
}

impl FloatComparison {
    pub fn outlier_fraction(&self) -> f64 {
        self.outliers as f64 / self.pixels.max(1) as f64
    }
}

/// Compares the linear float values of `test` against `reference`, unclamped.
pub fn compare_floats(
    reference: &Image,
    test: &Image,
    tolerance: FloatTolerance,
) -> Result<FloatComparison> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(Error::Invalid(format!(
            "the images differ in size: {}x{} and {}x{}",
            reference.width, reference.height, test.width, test.height
        )));
    }
    let mut outliers = 0;
    let mut worst: Option<(f32, usize)> = None;
    let mut max_difference = 0f32;
    let mut max_difference_within = 0f32;
    for (i, (a, b)) in reference.pixels.iter().zip(&test.pixels).enumerate() {
        let mut ratio = 0f32;
        let mut outside = false;
        for (&x, &y) in a.iter().zip(b) {
            let d = (x - y).abs();
            let allowed = tolerance.floor.max(tolerance.relative * x.abs());
            // Written so that NaN anywhere lands outside.
            if !(d <= allowed) || is_non_finite_bits(x) || is_non_finite_bits(y) {
                outside = true;
                ratio = f32::INFINITY;
            } else {
                max_difference_within = max_difference_within.max(d);
                ratio = ratio.max(d / allowed);
            }
            max_difference = max_difference.max(if d.is_nan() { f32::INFINITY } else { d });
        }
        outliers += usize::from(outside);
        if worst.is_none_or(|(r, _)| ratio > r) {
            worst = Some((ratio, i));
        }
    }
    let width = reference.width.max(1) as usize;
    Ok(FloatComparison {
        pixels: reference.pixels.len(),
        outliers,
        worst: worst.map(|(_, i)| {
            (
                (i % width) as u32,
                (i / width) as u32,
                reference.pixels[i],
                test.pixels[i],
            )
        }),
        max_difference,
        max_difference_within,
        non_finite: (reference.non_finite_count(), test.non_finite_count()),
    })
}

/// Compares `test` against `reference`; `tolerance` is in 8-bit steps per channel.
pub fn compare(reference: &Image, test: &Image, tolerance: u8) -> Result<Comparison> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(Error::Invalid(format!(
            "the images differ in size: {}x{} and {}x{}",
            reference.width, reference.height, test.width, test.height
        )));
    }
    let mut within = 0;
    let mut max_8bit = 0;
    let mut max_difference = 0f32;
    let mut squares = 0f64;
    for (a, b) in reference.pixels.iter().zip(&test.pixels) {
        let mut worst = 0;
        for (&x, &y) in a.iter().zip(b) {
            worst = worst.max(quantize(x).abs_diff(quantize(y)));
            let d = (clamp(x) - clamp(y)).abs();
            max_difference = max_difference.max(d);
            squares += f64::from(d) * f64::from(d);
        }
        max_8bit = max_8bit.max(worst);
        within += usize::from(worst <= tolerance);
    }
    let channels = (reference.pixels.len() * 3).max(1) as f64;
    let rmse = (squares / channels).sqrt();
    let map = nv_flip::flip(
        flip_input(reference),
        flip_input(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&map);
    Ok(Comparison {
        flip_mean: pool.mean(),
        flip_p50: pool.get_percentile(0.50, false),
        flip_p90: pool.get_percentile(0.90, false),
        flip_p99: pool.get_percentile(0.99, false),
        rmse,
        psnr: if rmse > 0.0 {
            -20.0 * rmse.log10()
        } else {
            f64::INFINITY
        },
        max_difference,
        max_difference_8bit: max_8bit,
        within_tolerance: within,
        tolerance,
        pixels: reference.pixels.len(),
        non_finite: (reference.non_finite_count(), test.non_finite_count()),
        flip_map: map.to_vec(),
    })
}

/// The FLIP error map in the magma colour map (black: no error; yellow-white: the most).
/// The scale of [`flip_image`]'s colours: FLIP error 0 at the left to 1 at the right, in
/// `width` x `height` pixels.
pub fn flip_scale_image(width: u32, height: u32) -> Image {
    let row: Vec<f32> = (0..width)
        .map(|x| x as f32 / (width.max(2) - 1) as f32)
        .collect();
    let values: Vec<f32> = (0..height).flat_map(|_| row.iter().copied()).collect();
    magma(width, height, &values)
}

pub fn flip_image(comparison: &Comparison, width: u32, height: u32) -> Image {
    magma(width, height, &comparison.flip_map)
}

/// FLIP errors (`width` x `height`, 0 to 1) in the magma colour map.
fn magma(width: u32, height: u32, values: &[f32]) -> Image {
    let map = nv_flip::FlipImageFloat::with_data(width, height, values);
    let colored = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    Image {
        width,
        height,
        pixels: colored
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]].map(|v| f32::from(v) / 255.0))
            .collect(),
    }
}

/// The absolute difference of two same-sized images (clamped to [0, 1]) amplified `gain`
/// times, for a person to look at.
pub fn difference_image(a: &Image, b: &Image, gain: f32) -> Image {
    Image {
        width: a.width,
        height: a.height,
        pixels: a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(p, q)| [0, 1, 2].map(|i| (clamp(p[i]) - clamp(q[i])).abs() * gain))
            .collect(),
    }
}
