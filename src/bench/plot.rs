//! Line charts in the style of the thesis's figures (time against a parameter, one line per
//! depth or backend), written as SVG and PNG with plotters.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::image::write_atomically;
use crate::{Error, Result};

/// One line of a chart.
pub struct Line {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Dashed lines are the thesis's numbers.
    pub dashed: bool,
    /// Palette index: ours and the thesis's line of one depth share a colour.
    pub color: usize,
}

pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub lines: Vec<Line>,
}

const SIZE: (u32, u32) = (900, 600);
/// The column right of the plot that holds the legend.
const LEGEND_WIDTH: u32 = 190;

/// Where Debian and Ubuntu put DejaVu Sans (package fonts-dejavu-core).
const FONTS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// plotters draws text with a font it is given; registers DejaVu Sans once.
pub(crate) fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            // PAPRSEK_FONT names another TrueType font, for machines without DejaVu.
            let bytes = std::env::var_os("PAPRSEK_FONT")
                .and_then(|p| std::fs::read(p).ok())
                .or_else(|| FONTS.iter().find_map(|p| std::fs::read(p).ok()))
                .ok_or_else(|| {
                    "plots need the DejaVu Sans font: `sudo apt-get install fonts-dejavu-core`, or \
                     PAPRSEK_FONT=/path/to/a/font.ttf"
                        .to_owned()
                })?;
            // The font lives as long as the program: plotters keeps a reference.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| "DejaVu Sans could not be read as a font".to_owned())
        })
        .clone()
        .map_err(Error::Invalid)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    chart: &Chart,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let xs = chart
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0));
    let ys = chart
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (y0, y1) = ys
        .filter(|&y| y > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    if !(x0.is_finite() && y0.is_finite()) {
        return Err("nothing to plot".into());
    }
    let pad = ((x1 - x0) * 0.03).max(0.5);
    // The legend gets its own column right of the plot: inside, it covered lines.
    let body = root.titled(&chart.title, ("sans-serif", 24)).map_err(e)?;
    let (plot, legend) = body.split_horizontally(SIZE.0 - LEGEND_WIDTH);
    let mut c = ChartBuilder::on(&plot)
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), ((y0 / 1.5)..(y1 * 1.5)).log_scale())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        // Whole numbers only: the x axes count objects, lights and depths.
        .x_label_formatter(&|x| {
            if (x - x.round()).abs() < 1e-6 {
                format!("{x:.0}")
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (i, line) in chart.lines.iter().enumerate() {
        let style = ShapeStyle {
            color: Palette99::pick(line.color).to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let points: Vec<(f64, f64)> = line.points.iter().copied().filter(|p| p.1 > 0.0).collect();
        if line.dashed {
            c.draw_series(DashedLineSeries::new(points.clone(), 8, 5, style))
                .map_err(e)?;
        } else {
            c.draw_series(LineSeries::new(points.clone(), style))
                .map_err(e)?;
        }
        c.draw_series(points.iter().map(|&p| Circle::new(p, 3, style.filled())))
            .map_err(e)?;
        legend_entry(&legend, line, i, style)?;
    }
    root.present().map_err(e)
}

/// Line `line`'s entry, the `index`th, in the legend column: a sample of its stroke and
/// its name. The sample is dashed where the line is, so ours and the thesis's differ.
fn legend_entry<DB: DrawingBackend>(
    legend: &DrawingArea<DB, Shift>,
    line: &Line,
    index: usize,
    style: ShapeStyle,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let y = 24 + 22 * index as i32;
    let segments: &[(i32, i32)] = if line.dashed {
        &[(0, 8), (13, 21), (26, 28)]
    } else {
        &[(0, 28)]
    };
    for &(a, b) in segments {
        legend
            .draw(&PathElement::new(vec![(8 + a, y), (8 + b, y)], style))
            .map_err(e)?;
    }
    legend
        .draw(&Text::new(
            line.name.as_str(),
            (44, y - 8),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(e)?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` in `dir`; returns their paths.
pub fn write_chart(dir: &Path, stem: &str, chart: &Chart) -> Result<Vec<PathBuf>> {
    register_font()?;
    write_svg_and_png(
        dir,
        stem,
        SIZE,
        |area| draw(area, chart),
        |area| draw(area, chart),
    )
}

/// Draws a picture of `size` twice, with `svg` and `png` (the same drawing on either
/// backend), and writes `stem.svg` and `stem.png` in `dir`, each atomically; returns their
/// paths.
pub(crate) fn write_svg_and_png(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    svg: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> std::result::Result<(), String>,
    png: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> std::result::Result<(), String>,
) -> Result<Vec<PathBuf>> {
    let fail = |path: &Path, reason: String| Error::Write {
        path: path.to_owned(),
        reason,
    };
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut text = String::new();
    svg(SVGBackend::with_string(&mut text, size).into_drawing_area())
        .map_err(|r| fail(&svg_path, r))?;
    write_atomically(&svg_path, |out| {
        out.write_all(text.as_bytes()).map_err(|e| e.to_string())
    })?;

    let png_path = dir.join(format!("{stem}.png"));
    let mut pixels = vec![0u8; (size.0 * size.1 * 3) as usize];
    png(BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area())
        .map_err(|r| fail(&png_path, r))?;
    write_atomically(&png_path, |out| {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(out)
            .write_image(&pixels, size.0, size.1, image::ExtendedColorType::Rgb8)
            .map_err(|e| e.to_string())
    })?;
    Ok(vec![svg_path, png_path])
}
