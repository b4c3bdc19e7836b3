//! Image metrics: FLIP (NVIDIA's perceptual difference, through `nv-flip`) and per-channel
//! tolerances on the 8-bit images a user sees.

use crate::image::{quantize, Image};
use crate::{Error, Result};

/// How two images differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Mean of the FLIP error map (0 identical, 1 as different as can be).
    pub flip_mean: f32,
    /// Pixels whose every 8-bit channel is within the tolerance.
    pub within_tolerance: usize,
    pub pixels: usize,
    /// Largest difference of any 8-bit channel.
    pub max_difference: u8,
    /// NaN or Inf channel values in the test image.
    pub non_finite: usize,
    /// The FLIP error map, one value per pixel.
    pub flip_map: Vec<f32>,
}

impl Comparison {
    pub fn fraction_within(&self) -> f64 {
        self.within_tolerance as f64 / self.pixels.max(1) as f64
    }
}

fn flip_input(image: &Image) -> nv_flip::FlipImageRgb8 {
    nv_flip::FlipImageRgb8::with_data(image.width, image.height, &image.to_rgb8())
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
    let mut max_difference = 0;
    for (a, b) in reference.pixels.iter().zip(&test.pixels) {
        let worst = a
            .iter()
            .zip(b)
            .map(|(&x, &y)| quantize(x).abs_diff(quantize(y)))
            .max()
            .unwrap_or(0);
        max_difference = max_difference.max(worst);
        within += usize::from(worst <= tolerance);
    }
    let map = nv_flip::flip(
        flip_input(reference),
        flip_input(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let flip_mean = nv_flip::FlipPool::from_image(&map).mean();
    Ok(Comparison {
        flip_mean,
        within_tolerance: within,
        pixels: reference.pixels.len(),
        max_difference,
        non_finite: test.non_finite_count(),
        flip_map: map.to_vec(),
    })
}

/// The absolute 8-bit difference of two same-sized images, amplified `gain` times, for a
/// person to look at.
pub fn difference_image(a: &Image, b: &Image, gain: f32) -> Image {
    Image {
        width: a.width,
        height: a.height,
        pixels: a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(p, q)| {
                let d = |i: usize| (p[i].clamp(0.0, 1.0) - q[i].clamp(0.0, 1.0)).abs() * gain;
                [d(0), d(1), d(2)]
            })
            .collect(),
    }
}
