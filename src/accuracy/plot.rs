//! Time against error on log axes, one labelled point per setting, the Pareto front drawn
//! and the default marked: `accuracy.svg` and `accuracy.png`.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::Row;
use crate::bench::plot::{register_font, write_svg_and_png};
use crate::Result;

const SIZE: (u32, u32) = (1100, 760);

/// FLIP means below this are drawn at it: a log axis has no 0, and a picture that close is
/// as good as the reference.
pub const FLIP_FLOOR: f64 = 1e-5;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    rows: &[Row],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let points: Vec<(&Row, f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            r.measured()
                .map(|m| (r, m.flip_mean.max(FLIP_FLOOR), m.frame_ms.max(1e-6)))
        })
        .collect();
    if points.is_empty() {
        return Err("no setting was measured: nothing to plot".into());
    }
    let (x0, x1) = points
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (y0, y1) = points
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), p| (a.min(p.2), b.max(p.2)));
    let body = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let mut c = ChartBuilder::on(&body)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(
            ((x0 / 2.0)..(x1 * 2.0)).log_scale(),
            ((y0 / 1.5)..(y1 * 1.5)).log_scale(),
        )
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(format!(
            "FLIP mean against the converged reference (log; below {FLIP_FLOOR:.0e} drawn at it)"
        ))
        .y_desc("median GPU frame time, ms (log)")
        // Few enough ticks that their labels never run into each other.
        .x_labels(10)
        .y_labels(6)
        .x_label_formatter(&flip_tick)
        .y_label_formatter(&time_tick)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;

    draw_points(&mut c, &points)?;
    draw_labels(&root, &c, &points)?;
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// A FLIP tick's label: only 1, 2 and 5 times a power of ten, since a log axis's other
/// ticks crowd a decade's end and their labels would run into each other.
fn flip_tick(x: &f64) -> String {
    let mantissa = x / 10f64.powf(x.log10().floor());
    if ![1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m)
    {
        String::new()
    } else if *x >= 0.01 {
        format!("{x:.2}")
    } else {
        format!("{x:.0e}")
    }
}

/// A time tick's label, with as many decimals as the ticks' size needs.
fn time_tick(y: &f64) -> String {
    if *y >= 10.0 {
        format!("{y:.0}")
    } else if *y >= 1.0 {
        format!("{y:.1}")
    } else if *y >= 0.01 {
        format!("{y:.2}")
    } else {
        format!("{y:.0e}")
    }
}

/// The settings as points (the default marked), their labels, and the Pareto front.
fn draw_points<DB: DrawingBackend>(
    c: &mut ChartContext<'_, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>,
    points: &[(&Row, f64, f64)],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0.pareto)
        .map(|p| (p.1, p.2))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let front_style = ShapeStyle {
        color: RGBColor(200, 30, 30).to_rgba(),
        filled: false,
        stroke_width: 2,
    };
    c.draw_series(LineSeries::new(front, front_style))
        .map_err(e)?
        .label("Pareto front")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], front_style));

    let point_style = ShapeStyle {
        color: RGBColor(40, 70, 160).to_rgba(),
        filled: true,
        stroke_width: 1,
    };
    c.draw_series(
        points
            .iter()
            .map(|p| Circle::new((p.1, p.2), 4, point_style)),
    )
    .map_err(e)?
    .label("setting")
    .legend(move |(x, y)| Circle::new((x + 10, y), 4, point_style));
    let default_style = ShapeStyle {
        color: RGBColor(230, 140, 0).to_rgba(),
        filled: true,
        stroke_width: 1,
    };
    c.draw_series(
        points
            .iter()
            .filter(|p| p.0.setting.is_default)
            .map(|p| TriangleMarker::new((p.1, p.2), 11, default_style)),
    )
    .map_err(e)?
    .label("default")
    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 8, default_style));
    Ok(())
}

/// The label font's size, and the width of one of its characters as placement assumes
/// (a little over the mean for sans-serif, so that boxes err on the wide side).
const LABEL_PX: i32 = 12;
const LABEL_CHAR_PX: i32 = 7;
/// How far a label's box starts from its marker's centre.
const LABEL_GAP: i32 = 7;

/// Each point's label, beside its marker where no other label or marker is.
fn draw_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &ChartContext<'_, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>,
    points: &[(&Row, f64, f64)],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let markers: Vec<(i32, i32)> = points
        .iter()
        .map(|p| c.backend_coord(&(p.1, p.2)))
        .collect();
    let sizes: Vec<(i32, i32)> = points
        .iter()
        .map(|p| {
            (
                LABEL_CHAR_PX * p.0.setting.label.chars().count() as i32,
                LABEL_PX,
            )
        })
        .collect();
    let (x_range, y_range) = c.plotting_area().get_pixel_range();
    let bounds = (x_range.start, y_range.start, x_range.end, y_range.end);
    let font = ("sans-serif", LABEL_PX)
        .into_font()
        .color(&RGBColor(60, 60, 60));
    for (p, (at, marker)) in points.iter().zip(
        place_labels(&markers, &sizes, bounds)
            .into_iter()
            .zip(&markers),
    ) {
        if (at.0 - marker.0).abs() > 3 * LABEL_GAP || (at.1 - marker.1).abs() > 3 * LABEL_GAP {
            // Placed away from its marker: a thin line says whose it is.
            let end = (at.0, at.1 + LABEL_PX / 2);
            root.draw(&PathElement::new(
                vec![*marker, end],
                RGBColor(150, 150, 150),
            ))
            .map_err(e)?;
        }
        root.draw(&Text::new(p.0.setting.label.clone(), at, font.clone()))
            .map_err(e)?;
    }
    Ok(())
}

/// Where each label's box goes (its top-left corner, in pixels), for markers at
/// `markers` with labels of `sizes` (width, height) inside `bounds` (left, top, right,
/// bottom): the first of a ring of places around the marker, then rings further out,
/// whose box overlaps no label placed before it and no marker, and stays inside; else
/// the nearest place inside. Greedy, in the points' order.
fn place_labels(
    markers: &[(i32, i32)],
    sizes: &[(i32, i32)],
    bounds: (i32, i32, i32, i32),
) -> Vec<(i32, i32)> {
    type Box = (i32, i32, i32, i32);
    let overlaps = |a: Box, b: Box| a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3;
    let marker_boxes: Vec<Box> = markers
        .iter()
        .map(|&(x, y)| (x - 5, y - 5, x + 5, y + 5))
        .collect();
    let mut placed: Vec<Box> = Vec::new();
    let mut out = Vec::new();
    for (&(mx, my), &(w, h)) in markers.iter().zip(sizes) {
        let inside =
            |b: Box| b.0 >= bounds.0 && b.1 >= bounds.1 && b.2 <= bounds.2 && b.3 <= bounds.3;
        let mut chosen = None;
        'rings: for ring in 0..12 {
            let d = LABEL_GAP + ring * LABEL_PX;
            // Right, left, above, below, and the four corners.
            for (x, y) in [
                (mx + d, my - h / 2),
                (mx - d - w, my - h / 2),
                (mx - w / 2, my - d - h),
                (mx - w / 2, my + d),
                (mx + d, my - d - h),
                (mx + d, my + d),
                (mx - d - w, my - d - h),
                (mx - d - w, my + d),
            ] {
                let b = (x, y, x + w, y + h);
                if inside(b)
                    && !placed.iter().any(|&p| overlaps(p, b))
                    && !marker_boxes.iter().any(|&m| overlaps(m, b))
                {
                    chosen = Some(b);
                    break 'rings;
                }
            }
        }
        let b = chosen.unwrap_or_else(|| {
            let x = (mx + LABEL_GAP).min(bounds.2 - w).max(bounds.0);
            let y = (my - h / 2).min(bounds.3 - h).max(bounds.1);
            (x, y, x + w, y + h)
        });
        placed.push(b);
        out.push((b.0, b.1));
    }
    out
}

/// Writes `stem.svg` and `stem.png` in `dir`; returns their paths.
pub fn write_plot(dir: &Path, stem: &str, title: &str, rows: &[Row]) -> Result<Vec<PathBuf>> {
    register_font()?;
    write_svg_and_png(
        dir,
        stem,
        SIZE,
        |area| draw(area, title, rows),
        |area| draw(area, title, rows),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_start_beside_their_markers_and_never_overlap() {
        // A cluster of 12 points 4 pixels apart, and one alone.
        let mut markers: Vec<(i32, i32)> = (0..12).map(|i| (300 + 4 * i, 300 + 3 * i)).collect();
        markers.push((800, 100));
        let sizes: Vec<(i32, i32)> = (0..13).map(|i| (70 + 5 * i, LABEL_PX)).collect();
        let at = place_labels(&markers, &sizes, (60, 40, 1060, 700));
        let boxes: Vec<(i32, i32, i32, i32)> = at
            .iter()
            .zip(&sizes)
            .map(|(&(x, y), &(w, h))| (x, y, x + w, y + h))
            .collect();
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                let apart = a.2 <= b.0 || b.2 <= a.0 || a.3 <= b.1 || b.3 <= a.1;
                assert!(apart, "{a:?} and {b:?} overlap");
            }
            for &(mx, my) in &markers {
                let clear = a.2 <= mx - 5 || mx + 5 <= a.0 || a.3 <= my - 5 || my + 5 <= a.1;
                assert!(clear, "{a:?} covers the marker at {mx}, {my}");
            }
        }
        // The lone point's label starts right of it, vertically centred on it.
        assert_eq!(at[12], (800 + LABEL_GAP, 100 - LABEL_PX / 2));
        // Even in the cluster every label stays near its marker: within the rings tried.
        for (&(x, y), &(mx, my)) in at.iter().zip(&markers) {
            let reach = LABEL_GAP + 12 * LABEL_PX + 140;
            assert!(
                (x - mx).abs() <= reach && (y - my).abs() <= reach,
                "{x}, {y}"
            );
        }
    }
}
