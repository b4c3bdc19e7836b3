//! Where in a pixel its samples lie, for every renderer alike (`glsl/common/camera.glsl`
//! is the GPU's copy, held to this one by tests/samples.rs).
//!
//! One sample is the pixel's centre, as the thesis traces it. `N > 1` samples are
//! stratified: the pixel is cut into `rows = floor(sqrt(N))` rows, row `r` into
//! `N / rows` cells (one more for the first `N % rows` rows), and each sample lies in its
//! own cell at a jitter drawn from a hash of (x, y, sample): the same bits on every run and
//! device. The box filter weights each sample by its cell's area, so the estimate of the
//! pixel's mean stays unbiased when the cells are not all the same size.

use crate::{Error, Result};

/// Most samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 4096;

/// Refuses 0 and more than [`MAX_SAMPLES`] samples per pixel.
pub fn check_samples(samples: u32) -> Result<()> {
    if samples == 0 || samples > MAX_SAMPLES {
        return Err(Error::Invalid(format!(
            "{samples} samples per pixel: from 1 to {MAX_SAMPLES} are accepted"
        )));
    }
    Ok(())
}

/// A sample of a pixel: its position in the pixel, each coordinate in [0, 1) from the
/// pixel's top-left corner (x right, y down), and its weight in the box filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelSample {
    pub x: f64,
    pub y: f64,
    pub weight: f64,
}

/// Integer hash with good avalanche (Wellons' "lowbias32" constants): the jitter's only
/// source of randomness, the same on every machine.
pub fn mix32(mut v: u32) -> u32 {
    v ^= v >> 16;
    v = v.wrapping_mul(0x7feb_352d);
    v ^= v >> 15;
    v = v.wrapping_mul(0x846c_a68b);
    v ^= v >> 16;
    v
}

/// A value in [0, 1) from the top 24 bits of `h`: exact in float32, so both precisions
/// jitter by the same amount.
fn unit(h: u32) -> f64 {
    f64::from(h >> 8) * (1.0 / 16_777_216.0)
}

/// Sample `index` of `samples` in pixel (`px`, `py`).
pub fn pixel_sample(samples: u32, index: u32, px: u32, py: u32) -> PixelSample {
    if samples <= 1 {
        return PixelSample {
            x: 0.5,
            y: 0.5,
            weight: 1.0,
        };
    }
    let rows = (f64::from(samples).sqrt() as u32).max(1);
    // Integer square root, safe against the float's rounding.
    let rows = if (rows + 1) * (rows + 1) <= samples {
        rows + 1
    } else if rows * rows > samples {
        rows - 1
    } else {
        rows
    };
    let base = samples / rows;
    let extra = samples % rows;
    // Row r holds base + 1 cells while r < extra, then base.
    let (row, column, cells) = {
        let wide = extra * (base + 1);
        if index < wide {
            (index / (base + 1), index % (base + 1), base + 1)
        } else {
            let rest = index - wide;
            (extra + rest / base, rest % base, base)
        }
    };
    let h = mix32(px ^ mix32(py ^ mix32(index)));
    let (jx, jy) = (unit(h), unit(mix32(h)));
    PixelSample {
        x: (f64::from(column) + jx) / f64::from(cells),
        y: (f64::from(row) + jy) / f64::from(rows),
        weight: 1.0 / (f64::from(rows) * f64::from(cells)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre() {
        assert_eq!(
            pixel_sample(1, 0, 7, 9),
            PixelSample {
                x: 0.5,
                y: 0.5,
                weight: 1.0
            }
        );
    }

    #[test]
    fn every_cell_holds_one_sample_and_the_weights_are_the_areas() {
        for samples in [2, 3, 4, 5, 7, 8, 16, 17, 64, 99, 256] {
            let all: Vec<PixelSample> = (0..samples)
                .map(|s| pixel_sample(samples, s, 3, 4))
                .collect();
            let total: f64 = all.iter().map(|s| s.weight).sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "{samples}: weights sum to {total}"
            );
            for s in &all {
                assert!(
                    (0.0..1.0).contains(&s.x) && (0.0..1.0).contains(&s.y),
                    "{s:?}"
                );
            }
            // Stratified: no two samples share a cell (cells are row by column, row
            // height 1 / rows, cell width = weight * rows).
            let rows = (1..=samples).filter(|r| r * r <= samples).max().unwrap();
            let mut cells: Vec<(u64, u64)> = all
                .iter()
                .map(|s| {
                    let row = (s.y * f64::from(rows)) as u64;
                    let width = s.weight * f64::from(rows);
                    (row, (s.x / width) as u64)
                })
                .collect();
            cells.sort();
            cells.dedup();
            assert_eq!(
                cells.len(),
                samples as usize,
                "{samples}: a cell holds two samples"
            );
        }
    }

    #[test]
    fn the_jitter_is_fixed_and_differs_between_pixels() {
        assert_eq!(pixel_sample(16, 5, 10, 20), pixel_sample(16, 5, 10, 20));
        assert_ne!(pixel_sample(16, 5, 10, 20), pixel_sample(16, 5, 11, 20));
        assert_ne!(pixel_sample(16, 5, 10, 20), pixel_sample(16, 5, 10, 21));
        // A known value, so that a change to the hash is a decision, not an accident.
        assert_eq!(mix32(0), 0);
        assert_eq!((mix32(1), mix32(12345)), (0x6889_90c0, 0x912e_fcf7));
    }

    #[test]
    fn sample_counts_are_checked() {
        assert!(check_samples(0).is_err());
        assert!(check_samples(MAX_SAMPLES + 1).is_err());
        assert!(check_samples(1).is_ok() && check_samples(MAX_SAMPLES).is_ok());
    }
}
