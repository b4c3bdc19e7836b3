//! The bench's outputs: markdown tables with the thesis's numbers beside ours, a CSV of
//! every point, and the figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::plot::{write_chart, Chart, Line};
use super::thesis_numbers::{table_6_2, table_6_3, APPENDIX};
use super::{Backend, Measurement, Series};
use crate::image::write_atomically;
use crate::{Error, Result};

/// Who measured: heads every table.
pub struct Context<'a> {
    pub device: &'a str,
    pub driver: &'a str,
    pub date: &'a str,
    pub command: &'a str,
    pub quick: bool,
}

fn secs(ms: f64) -> String {
    let s = ms / 1e3;
    if s >= 0.1 {
        format!("{s:.3}")
    } else {
        format!("{s:.5}")
    }
}

fn ratio(thesis_s: f64, ours_ms: f64) -> String {
    if ours_ms > 0.0 {
        format!("{:.1}x", thesis_s * 1e3 / ours_ms)
    } else {
        "-".into()
    }
}

fn find(
    all: &[Measurement],
    series: Series,
    objects: u32,
    lights: u32,
    depth: u32,
    backend: Backend,
) -> Option<f64> {
    all.iter()
        .find(|m| {
            m.series == series
                && m.objects == objects
                && m.lights == lights
                && m.settings.depth == depth
                && m.backend == backend
        })
        .map(|m| m.ms)
}

fn values<T: PartialEq + Copy + PartialOrd>(
    all: &[Measurement],
    series: Series,
    f: impl Fn(&Measurement) -> T,
) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for m in all.iter().filter(|m| m.series == series) {
        let x = f(m);
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v.sort_by(|a, b| a.partial_cmp(b).expect("plain numbers"));
    v
}

/// The markdown report.
pub fn markdown(all: &[Measurement], ctx: &Context<'_>) -> String {
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(w, "# The thesis's measurements, redone\n");
    let _ = writeln!(
        w,
        "- device: {}\n- driver: {}\n- date: {}\n- command: `{}`",
        ctx.device, ctx.driver, ctx.date, ctx.command
    );
    let _ = writeln!(
        w,
        "- thesis: GeForce 8600M GT (GPU) and Core 2 Duo T7300 (CPU), 2010; seconds"
    );
    let _ = writeln!(
        w,
        "- ours: GPU frame time from timestamps, CPU reference wall time; medians; seconds"
    );
    let _ = writeln!(w, "- speed-up: thesis time over ours, for the same kind of scene (ours are generated with the thesis's counts, not its files)");
    if ctx.quick {
        let _ = writeln!(w, "- **quick series**: a quarter of the resolution and fewer points; the speed-ups are not comparable with the thesis");
    }
    // In a quick run every speed-up column says so, not only the line above.
    let note = if ctx.quick {
        " (not comparable: ours at 1/16 of the pixels)"
    } else {
        ""
    };
    table_6_2_section(w, all, note);
    figure_6_3_section(w, all);
    table_6_3_section(w, all, note);
    figure_6_4_section(w, all);
    appendix_section(w, all, note);
    md
}

/// GPU time against objects, beside the thesis's.
fn table_6_2_section(w: &mut String, all: &[Measurement], note: &str) {
    let _ = writeln!(
        w,
        "\n## Table 6.2 and Figure 6.1: GPU time against objects (1 light)\n"
    );
    let _ = writeln!(
        w,
        "| depth | objects | thesis GPU (s) | ours GPU (s) | speed-up{note} |\n|---|---|---|---|---|"
    );
    for d in values(all, Series::Objects, |m| m.settings.depth) {
        for o in values(all, Series::Objects, |m| m.objects) {
            if let Some(ms) = find(all, Series::Objects, o, 1, d, Backend::Gpu) {
                let thesis = table_6_2(o, d);
                let _ = writeln!(
                    w,
                    "| {d} | {o} | {} | {} | {} |",
                    thesis.map_or("-".into(), |t| format!("{t:.3}")),
                    secs(ms),
                    thesis.map_or("-".into(), |t| ratio(t, ms))
                );
            }
        }
    }
}

/// GPU time against lights.
fn figure_6_3_section(w: &mut String, all: &[Measurement]) {
    let _ = writeln!(
        w,
        "\n## Figure 6.3: GPU time against lights (111 objects)\n"
    );
    let _ = writeln!(w, "The thesis gives this series only as a plot.\n");
    let _ = writeln!(w, "| depth | lights | ours GPU (s) |\n|---|---|---|");
    for d in values(all, Series::Lights, |m| m.settings.depth) {
        for l in values(all, Series::Lights, |m| m.lights) {
            if let Some(ms) = find(all, Series::Lights, 111, l, d, Backend::Gpu) {
                let _ = writeln!(w, "| {d} | {l} | {} |", secs(ms));
            }
        }
    }
}

/// CPU against GPU by spheres and depth, beside the thesis's.
fn table_6_3_section(w: &mut String, all: &[Measurement], note: &str) {
    let _ = writeln!(
        w,
        "\n## Table 6.3 and Figure 6.5: CPU against GPU, spheres only (3 lights)\n"
    );
    let _ = writeln!(
        w,
        "The thesis's CPU tracer was a simpler C++ program; ours is the f64 reference.\n"
    );
    let _ = writeln!(w, "| depth | spheres | thesis CPU (s) | thesis GPU (s) | thesis CPU/GPU | ours CPU (s) | ours GPU (s) | ours CPU/GPU | GPU speed-up over thesis{note} |\n|---|---|---|---|---|---|---|---|---|");
    for d in values(all, Series::CpuGpuObjects, |m| m.settings.depth) {
        for o in values(all, Series::CpuGpuObjects, |m| m.objects) {
            let cpu = find(all, Series::CpuGpuObjects, o, 3, d, Backend::Cpu);
            let gpu = find(all, Series::CpuGpuObjects, o, 3, d, Backend::Gpu);
            if let (Some(cpu), Some(gpu)) = (cpu, gpu) {
                let thesis = table_6_3(o, d);
                let _ = writeln!(
                    w,
                    "| {d} | {o} | {} | {} | {} | {} | {} | {:.2} | {} |",
                    thesis.map_or("-".into(), |t| format!("{:.2}", t.0)),
                    thesis.map_or("-".into(), |t| format!("{:.2}", t.1)),
                    thesis.map_or("-".into(), |t| format!("{:.1}", t.0 / t.1)),
                    secs(cpu),
                    secs(gpu),
                    cpu / gpu,
                    thesis.map_or("-".into(), |t| ratio(t.1, gpu))
                );
            }
        }
    }
}

/// CPU against GPU by lights.
fn figure_6_4_section(w: &mut String, all: &[Measurement]) {
    let _ = writeln!(w, "\n## Figure 6.4: CPU against GPU, 50 spheres, depth 3\n");
    let _ = writeln!(
        w,
        "The thesis gives this series only as a plot and does not say its depth.\n"
    );
    let _ = writeln!(
        w,
        "| lights | ours CPU (s) | ours GPU (s) | ours CPU/GPU |\n|---|---|---|---|"
    );
    for l in values(all, Series::CpuGpuLights, |m| m.lights) {
        let cpu = find(all, Series::CpuGpuLights, 50, l, 3, Backend::Cpu);
        let gpu = find(all, Series::CpuGpuLights, 50, l, 3, Backend::Gpu);
        if let (Some(cpu), Some(gpu)) = (cpu, gpu) {
            let _ = writeln!(
                w,
                "| {l} | {} | {} | {:.2} |",
                secs(cpu),
                secs(gpu),
                cpu / gpu
            );
        }
    }
}

/// The thesis's appendix renders, and the figures.
fn appendix_section(w: &mut String, all: &[Measurement], note: &str) {
    let _ = writeln!(w, "\n## Appendix A renders (GPU)\n");
    let _ = writeln!(w, "| scene | resolution | depth | objects | lights | thesis (s) | ours (s) | speed-up{note} |\n|---|---|---|---|---|---|---|---|");
    for m in all.iter().filter(|m| m.series == Series::Appendix) {
        let thesis = APPENDIX
            .iter()
            .find(|(n, _)| *n == m.scene)
            .map(|(_, t)| *t);
        let _ = writeln!(
            w,
            "| {} | {}x{} | {} | {} | {} | {} | {} | {} |",
            m.scene,
            m.settings.width,
            m.settings.height,
            m.settings.depth,
            m.objects,
            m.lights,
            thesis.map_or("-".into(), |t| format!("{t:.3}")),
            secs(m.ms),
            thesis.map_or("-".into(), |t| ratio(t, m.ms))
        );
    }
    let _ = writeln!(w, "\n![Figure 6.1](fig6_1.png)\n![Figure 6.3](fig6_3.png)\n![Figure 6.4](fig6_4.png)\n![Figure 6.5](fig6_5.png)");
}

fn charts(all: &[Measurement]) -> Vec<(&'static str, Chart)> {
    let (fig65, biggest) = figure_6_5(all);
    let (fig61, fig63, fig64) = (figure_6_1(all), figure_6_3(all), figure_6_4(all));
    let chart = |title: &str, x: &str, lines| Chart {
        title: title.to_owned(),
        x_label: x.to_owned(),
        y_label: "time (s, log scale)".to_owned(),
        lines,
    };
    vec![
        (
            "fig6_1",
            chart(
                "Figure 6.1: time against objects, 1 light",
                "objects",
                fig61,
            ),
        ),
        (
            "fig6_3",
            chart(
                "Figure 6.3: time against lights, 111 objects",
                "lights",
                fig63,
            ),
        ),
        (
            "fig6_4",
            chart(
                "Figure 6.4: CPU and GPU, 50 spheres, depth 3",
                "lights",
                fig64,
            ),
        ),
        (
            "fig6_5",
            chart(
                &format!(
                    "Figure 6.5: CPU and GPU, {} spheres, 3 lights",
                    biggest.unwrap_or(0)
                ),
                "depth",
                fig65,
            ),
        ),
    ]
}

/// Figure 6.1's lines: ours and the thesis's GPU time against objects, by depth.
fn figure_6_1(all: &[Measurement]) -> Vec<Line> {
    let seconds = |ms: f64| ms / 1e3;
    let mut fig61 = Vec::new();
    for d in values(all, Series::Objects, |m| m.settings.depth) {
        let ours = values(all, Series::Objects, |m| m.objects)
            .into_iter()
            .filter_map(|o| {
                find(all, Series::Objects, o, 1, d, Backend::Gpu)
                    .map(|ms| (f64::from(o), seconds(ms)))
            })
            .collect();
        fig61.push(Line {
            name: format!("depth {d}, ours"),
            points: ours,
            dashed: false,
            color: d as usize,
        });
        let thesis: Vec<_> = super::thesis_numbers::TABLE_6_2_OBJECTS
            .iter()
            .filter_map(|&o| table_6_2(o, d).map(|t| (f64::from(o), t)))
            .collect();
        fig61.push(Line {
            name: format!("depth {d}, thesis"),
            points: thesis,
            dashed: true,
            color: d as usize,
        });
    }
    fig61
}

/// Figure 6.3's lines: GPU time against lights, by depth.
fn figure_6_3(all: &[Measurement]) -> Vec<Line> {
    let seconds = |ms: f64| ms / 1e3;
    let mut fig63 = Vec::new();
    for d in values(all, Series::Lights, |m| m.settings.depth) {
        let points = values(all, Series::Lights, |m| m.lights)
            .into_iter()
            .filter_map(|l| {
                find(all, Series::Lights, 111, l, d, Backend::Gpu)
                    .map(|ms| (f64::from(l), seconds(ms)))
            })
            .collect();
        fig63.push(Line {
            name: format!("depth {d}"),
            points,
            dashed: false,
            color: d as usize,
        });
    }
    fig63
}

/// Figure 6.4's lines: CPU and GPU time against lights.
fn figure_6_4(all: &[Measurement]) -> Vec<Line> {
    let seconds = |ms: f64| ms / 1e3;
    let mut fig64 = Vec::new();
    for backend in [Backend::Cpu, Backend::Gpu] {
        let points = values(all, Series::CpuGpuLights, |m| m.lights)
            .into_iter()
            .filter_map(|l| {
                find(all, Series::CpuGpuLights, 50, l, 3, backend)
                    .map(|ms| (f64::from(l), seconds(ms)))
            })
            .collect();
        fig64.push(Line {
            name: format!("ours, {}", backend.name().to_uppercase()),
            points,
            dashed: false,
            color: backend as usize,
        });
    }
    fig64
}

/// Figure 6.5's lines, ours and the thesis's CPU and GPU time against depth, for the
/// most spheres measured (with that count).
fn figure_6_5(all: &[Measurement]) -> (Vec<Line>, Option<u32>) {
    let seconds = |ms: f64| ms / 1e3;
    let mut fig65 = Vec::new();
    let biggest = values(all, Series::CpuGpuObjects, |m| m.objects)
        .last()
        .copied();
    if let Some(o) = biggest {
        for backend in [Backend::Cpu, Backend::Gpu] {
            let points = values(all, Series::CpuGpuObjects, |m| m.settings.depth)
                .into_iter()
                .filter_map(|d| {
                    find(all, Series::CpuGpuObjects, o, 3, d, backend)
                        .map(|ms| (f64::from(d), seconds(ms)))
                })
                .collect();
            fig65.push(Line {
                name: format!("ours, {}", backend.name().to_uppercase()),
                points,
                dashed: false,
                color: backend as usize,
            });
            let thesis: Vec<_> = (0..=4)
                .filter_map(|d| {
                    table_6_3(o, d).map(|t| {
                        (
                            f64::from(d),
                            if backend == Backend::Cpu { t.0 } else { t.1 },
                        )
                    })
                })
                .collect();
            fig65.push(Line {
                name: format!("thesis, {}", backend.name().to_uppercase()),
                points: thesis,
                dashed: true,
                color: backend as usize,
            });
        }
    }
    (fig65, biggest)
}

/// Writes results.md, measurements.csv and the figures into `dir`; returns the files
/// written and the warnings (a figure that could not be drawn does not stop the rest).
pub fn write_report(
    dir: &Path,
    all: &[Measurement],
    ctx: &Context<'_>,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    create_dir(dir)?;
    let mut written = Vec::new();
    for (name, text) in [
        ("results.md", markdown(all, ctx)),
        ("measurements.csv", super::csv::write(all)),
    ] {
        let path = dir.join(name);
        write_atomically(&path, |out| {
            out.write_all(text.as_bytes()).map_err(|e| e.to_string())
        })?;
        written.push(path);
    }
    let (figures, warnings) = write_figures(dir, all)?;
    written.extend(figures);
    Ok((written, warnings))
}

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_owned(),
        reason: e.to_string(),
    })
}

/// Draws Figures 6.1 and 6.3 to 6.5 (SVG and PNG) into `dir`, creating it; returns the
/// files written and a warning per figure that could not be drawn.
pub fn write_figures(dir: &Path, all: &[Measurement]) -> Result<(Vec<PathBuf>, Vec<String>)> {
    create_dir(dir)?;
    let mut written = Vec::new();
    let mut warnings = Vec::new();
    for (stem, chart) in charts(all) {
        match write_chart(dir, stem, &chart) {
            Ok(paths) => written.extend(paths),
            Err(e) => warnings.push(format!("{stem}: {e}")),
        }
    }
    Ok((written, warnings))
}
