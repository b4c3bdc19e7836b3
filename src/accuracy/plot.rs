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
        .x_label_formatter(&|x| {
            if *x >= 0.01 {
                format!("{x:.2}")
            } else {
                format!("{x:.0e}")
            }
        })
        .y_label_formatter(&|y| format!("{y:.3}"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;

    draw_points(&mut c, &points)?;
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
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
    for p in points {
        c.draw_series(std::iter::once(Text::new(
            p.0.setting.label.clone(),
            (p.1, p.2),
            ("sans-serif", 12).into_font().color(&RGBColor(60, 60, 60)),
        )))
        .map_err(e)?;
    }
    Ok(())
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
