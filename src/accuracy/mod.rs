//! What accuracy costs in time: `paprsek accuracy`. A grid of settings of every accuracy
//! knob (precision, samples per pixel, depth, cutoff, numerical methods, schedule) is
//! rendered on one device, each timed by its GPU frame and measured against a converged
//! reference (`reference`), and the answers are written as a table, CSV, JSON and a plot
//! of time against error (`report`, `plot`).

pub mod plot;
pub mod reference;
pub mod report;

use serde::Serialize;

use crate::compare::compare;
use crate::gpu::{GpuRenderer, Precision, PreparedScene};
use crate::image::{is_non_finite_bits, Image};
use crate::scene::{
    IntersectMethod, Numerics, OffsetMethod, RenderSettings, Scene, DEFAULT_CUTOFF,
};
use crate::Result;

pub use reference::{
    converged_reference, default_cache_dir, Convergence, Reference, ReferenceInfo,
};

/// The knobs of one render.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Knobs {
    pub precision: Precision,
    pub samples: u32,
    pub depth: u32,
    pub cutoff: f32,
    #[serde(serialize_with = "numerics_names")]
    pub numerics: Numerics,
    pub schedule: &'static str,
}

fn numerics_names<S: serde::Serializer>(
    n: &Numerics,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = s.serialize_map(Some(2))?;
    map.serialize_entry("intersect", n.intersect.name())?;
    map.serialize_entry("offset", n.offset.name())?;
    map.end()
}

/// One point of the grid: its knobs, a label that names what differs from the default,
/// and the knob it varies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Setting {
    pub label: String,
    /// "default", "precision", "samples", "depth", "cutoff", "numerics", "schedule" or
    /// "combined".
    pub group: &'static str,
    pub knobs: Knobs,
    pub is_default: bool,
}

/// The settings a run renders. The default setting is what `paprsek render` does: f32,
/// 1 sample, the scene's depth, the default cutoff, robust methods, `auto`. Each knob is
/// varied alone around it; samples are also crossed with depth, where the cheapest good
/// setting usually lies. `deepest` is the deepest depth worth trying.
pub fn grid(scene_depth: u32, deepest: u32, quick: bool) -> Vec<Setting> {
    let mut grid = Grid::around(Knobs {
        precision: Precision::F32,
        samples: 1,
        depth: scene_depth,
        cutoff: DEFAULT_CUTOFF,
        numerics: Numerics::default(),
        schedule: "auto",
    });
    grid.vary("precision", "f64".into(), |k| k.precision = Precision::F64);
    let samples: &[u32] = if quick { &[4] } else { &[2, 4, 8, 16] };
    for &n in samples {
        grid.vary("samples", format!("spp {n}"), |k| k.samples = n);
    }
    if !quick {
        grid.vary("combined", "f64, spp 16".into(), |k| {
            k.precision = Precision::F64;
            k.samples = 16;
        });
    }
    let deepest = deepest.max(scene_depth);
    for d in depths(scene_depth, deepest, quick) {
        grid.vary("depth", format!("depth {d}"), |k| k.depth = d);
    }
    let cutoffs: &[f32] = if quick {
        &[0.0]
    } else {
        &[0.0, 1.0 / 64.0, 1.0 / 16.0]
    };
    for &c in cutoffs {
        grid.vary("cutoff", format!("cutoff {c}"), |k| k.cutoff = c);
    }
    let thesis = |intersect, offset| Numerics { intersect, offset };
    let numerics = [
        (
            "thesis intersect",
            thesis(IntersectMethod::Thesis, OffsetMethod::Robust),
        ),
        (
            "thesis offset",
            thesis(IntersectMethod::Robust, OffsetMethod::Thesis),
        ),
        (
            "thesis numerics",
            thesis(IntersectMethod::Thesis, OffsetMethod::Thesis),
        ),
    ];
    for (label, numerics) in numerics.into_iter().skip(if quick { 2 } else { 0 }) {
        grid.vary("numerics", label.into(), |k| k.numerics = numerics);
    }
    let schedules: &[&'static str] = if quick {
        &["megakernel"]
    } else {
        &["megakernel", "wavefront", "thesis"]
    };
    for &s in schedules {
        grid.vary("schedule", s.into(), |k| k.schedule = s);
    }
    if !quick {
        grid.cross_samples(scene_depth, deepest);
    }
    grid.settings
}

/// The depths a run tries, in order.
fn depths(scene_depth: u32, deepest: u32, quick: bool) -> Vec<u32> {
    let mut depths: Vec<u32> = if quick {
        vec![0, scene_depth.saturating_sub(1), deepest]
    } else {
        let mut d: Vec<u32> = (0..=deepest.min(8)).collect();
        d.extend(
            [12, 16, 24, 32, 48, 64]
                .into_iter()
                .filter(|&x| x <= deepest),
        );
        d.push(deepest);
        d
    };
    depths.sort_unstable();
    depths.dedup();
    depths
}

/// The settings of a run as they are made: the default first, then each variation of it
/// that is not already there.
struct Grid {
    default: Knobs,
    settings: Vec<Setting>,
}

impl Grid {
    fn around(default: Knobs) -> Grid {
        Grid {
            default,
            settings: vec![Setting {
                label: "default".into(),
                group: "default",
                knobs: default,
                is_default: true,
            }],
        }
    }

    /// The default with `change` made, in `group`, named `label`.
    fn vary(&mut self, group: &'static str, label: String, change: impl FnOnce(&mut Knobs)) {
        let mut knobs = self.default;
        change(&mut knobs);
        if !self.settings.iter().any(|s| s.knobs == knobs) {
            self.settings.push(Setting {
                label,
                group,
                knobs,
                is_default: false,
            });
        }
    }

    /// Samples crossed with the scene's depth and the deepest, and with a cutoff.
    fn cross_samples(&mut self, scene_depth: u32, deepest: u32) {
        let mut cross_depths = vec![scene_depth, deepest];
        cross_depths.dedup();
        for &d in &cross_depths {
            for n in [2, 4, 8, 16] {
                self.vary("combined", format!("depth {d}, spp {n}"), |k| {
                    k.depth = d;
                    k.samples = n;
                });
            }
        }
        for n in [4, 16] {
            let label = format!("depth {scene_depth}, spp {n}, cutoff 1/64");
            self.vary("combined", label, |k| {
                k.samples = n;
                k.cutoff = 1.0 / 64.0;
            });
        }
    }
}

/// What a setting measured: its time and its error against the reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// The schedule that ran (what `auto` picked).
    pub schedule: &'static str,
    /// Median GPU frame time over the timed frames, and each frame's.
    pub frame_ms: f64,
    pub frames_ms: Vec<f64>,
    /// FLIP between the reference and this picture as a display shows them (LDR-FLIP on
    /// the clamped 8-bit images): mean and 99th percentile.
    pub flip_mean: f64,
    pub flip_p99: f64,
    /// Root mean square and largest channel difference on the linear float images,
    /// unclamped.
    pub rmse: f64,
    pub max_difference: f64,
    /// Share of pixels with a channel off by more than 1/255 (linear, unclamped).
    pub share_over_1_255: f64,
    /// Rays traced in the counted frame.
    pub rays: u64,
    /// For the default and the precision rows: the difference from the f64 CPU reference
    /// rendered at the very same settings, which shows what the arithmetic alone costs.
    pub against_cpu: Option<SameSettings>,
}

/// The GPU picture against the CPU reference's at the same settings (linear, unclamped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SameSettings {
    pub max_difference: f64,
    pub rmse: f64,
}

/// One row of the result: the setting and what it measured, or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub setting: Setting,
    #[serde(flatten)]
    pub outcome: Outcome,
    /// On the Pareto front: no other setting is both faster and closer (by FLIP mean).
    pub pareto: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum Outcome {
    Ok(Measured),
    Failed { error: String },
}

impl Row {
    pub fn measured(&self) -> Option<&Measured> {
        match &self.outcome {
            Outcome::Ok(m) => Some(m),
            Outcome::Failed { .. } => None,
        }
    }
}

/// The errors of `image` against `reference`.
pub struct Errors {
    pub flip_mean: f64,
    pub flip_p99: f64,
    pub rmse: f64,
    pub max_difference: f64,
    pub share_over_1_255: f64,
    pub non_finite: usize,
}

pub fn errors(reference: &Image, image: &Image) -> Result<Errors> {
    let flip = compare(reference, image, 1)?;
    let mut over = 0usize;
    let mut non_finite = 0usize;
    for (a, b) in reference.pixels.iter().zip(&image.pixels) {
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| f64::from(x - y).abs())
            .fold(0.0, f64::max);
        over += usize::from(worst > 1.0 / 255.0);
        non_finite += b.iter().filter(|v| is_non_finite_bits(**v)).count();
    }
    Ok(Errors {
        flip_mean: f64::from(flip.flip_mean),
        flip_p99: f64::from(flip.flip_p99),
        rmse: reference::rms_change(reference, image),
        max_difference: reference::max_change(reference, image),
        share_over_1_255: over as f64 / reference.pixels.len().max(1) as f64,
        non_finite,
    })
}

/// How a run measures.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Rounds of timed frames, one frame of every setting each (after the untimed frames
    /// that count rays and make pipelines, and a warm-up).
    pub repeat: u32,
}

/// Renders every setting on `gpu` and measures it against `reference`. `progress` hears
/// (steps done, steps in all, the setting at hand). A setting that fails (no float64 on
/// the device, a depth beyond a schedule) becomes a failed row.
///
/// Timed frames are taken in rounds, one frame of every setting per round, after a
/// warm-up: a GPU's clock follows its load, so settings timed one after another would each
/// meet another clock (an idle H100 starts at a sixth of its boost clock). In rounds every
/// setting meets the same drift, and the medians compare.
pub fn run_grid(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    size: (u32, u32),
    reference: &Image,
    settings: &[Setting],
    options: RunOptions,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Vec<Row>> {
    // Nothing of another scene's grid is of use here, and on lavapipe its pipelines take
    // GiBs.
    gpu.release_cached();
    let mut prepared: Vec<(Precision, PreparedScene)> = Vec::new();
    let repeat = options.repeat.max(1) as usize;
    let steps = settings.len() * (1 + repeat);
    let mut done = 0;
    // First the untimed frames: each setting's pipelines made, its rays counted, and the
    // CPU reference at the same settings where the row reports it.
    let mut states: Vec<std::result::Result<Pending, String>> = Vec::new();
    for setting in settings {
        progress(done, steps, &setting.label);
        let against_cpu = matches!(setting.group, "default" | "precision");
        states.push(
            match prepare_setting(gpu, scene, size, &setting.knobs, &mut prepared, against_cpu) {
                Err(e) if e.ends_the_run() => return Err(e),
                other => other.map_err(|e| e.to_string()),
            },
        );
        done += 1;
    }
    // The warm-up: the default setting for a fifth of a second of frames, or 100 frames.
    let start = std::time::Instant::now();
    for _ in 0..100 {
        if start.elapsed().as_secs_f64() > 0.2 {
            break;
        }
        match render_setting(gpu, size, &settings[0].knobs, &prepared) {
            Err(e) if e.ends_the_run() => return Err(e),
            Err(_) => break,
            Ok(_) => {}
        }
    }
    for _ in 0..repeat {
        for (setting, state) in settings.iter().zip(states.iter_mut()) {
            progress(done, steps, &setting.label);
            done += 1;
            let Ok(pending) = state else { continue };
            // An untimed frame first: its pipelines may have been made again since the
            // last round (the engine keeps a bounded number), and lavapipe compiles a
            // pipeline's code in its first frame.
            let timed = render_setting(gpu, size, &setting.knobs, &prepared)
                .and_then(|_| render_setting(gpu, size, &setting.knobs, &prepared));
            match timed {
                Ok((image, ms)) => {
                    pending.frames.push(ms);
                    pending.image = Some(image);
                }
                Err(e) if e.ends_the_run() => return Err(e),
                Err(e) => *state = Err(e.to_string()),
            }
        }
    }
    progress(steps, steps, "done");
    let mut rows: Vec<Row> = settings
        .iter()
        .zip(states)
        .map(|(setting, state)| {
            let outcome = match state.and_then(|p| p.finish(reference).map_err(|e| e.to_string())) {
                Ok(m) => Outcome::Ok(m),
                Err(error) => Outcome::Failed { error },
            };
            Row {
                setting: setting.clone(),
                outcome,
                pareto: false,
            }
        })
        .collect();
    mark_pareto(&mut rows);
    Ok(rows)
}

/// A setting between its untimed and its timed frames.
struct Pending {
    schedule: &'static str,
    rays: u64,
    against_cpu: Option<SameSettings>,
    frames: Vec<f64>,
    image: Option<Image>,
}

impl Pending {
    fn finish(self, reference: &Image) -> Result<Measured> {
        let image = self
            .image
            .expect("every round renders every pending setting");
        let e = errors(reference, &image)?;
        if e.non_finite > 0 {
            return Err(crate::Error::NonFinite {
                count: e.non_finite,
            });
        }
        let mut sorted = self.frames.clone();
        sorted.sort_by(f64::total_cmp);
        Ok(Measured {
            schedule: self.schedule,
            frame_ms: sorted[sorted.len() / 2],
            frames_ms: self.frames,
            flip_mean: e.flip_mean,
            flip_p99: e.flip_p99,
            rmse: e.rmse,
            max_difference: e.max_difference,
            share_over_1_255: e.share_over_1_255,
            rays: self.rays,
            against_cpu: self.against_cpu,
        })
    }
}

/// Sets `gpu` to `knobs` (without the ray counters); the scene at their precision is in
/// `prepared`.
fn apply(gpu: &mut GpuRenderer, knobs: &Knobs, count_rays: bool) -> Result<()> {
    gpu.set_schedule(knobs.schedule)?;
    let o = gpu.options_mut();
    o.precision = knobs.precision;
    o.samples = knobs.samples;
    o.cutoff = knobs.cutoff;
    o.numerics = knobs.numerics;
    o.count_rays = count_rays;
    Ok(())
}

fn settings_of((width, height): (u32, u32), knobs: &Knobs) -> RenderSettings {
    RenderSettings {
        width,
        height,
        depth: knobs.depth,
    }
}

fn prepared_at(
    prepared: &[(Precision, PreparedScene)],
    precision: Precision,
) -> Result<&PreparedScene> {
    prepared
        .iter()
        .find(|(p, _)| *p == precision)
        .map(|(_, s)| s)
        .ok_or_else(|| crate::Error::Gpu(format!("the scene was not prepared at {precision}")))
}

/// The untimed frames of a setting: one counting its rays, one more without the counters
/// (their pipelines are new, and lavapipe compiles shader code on first use).
fn prepare_setting(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    size: (u32, u32),
    knobs: &Knobs,
    prepared: &mut Vec<(Precision, PreparedScene)>,
    against_cpu: bool,
) -> Result<Pending> {
    apply(gpu, knobs, true)?;
    if !prepared.iter().any(|(p, _)| *p == knobs.precision) {
        let scene_on_gpu = gpu.prepare(scene)?;
        prepared.push((knobs.precision, scene_on_gpu));
    }
    let settings = settings_of(size, knobs);
    let (image, counted) =
        gpu.render_prepared(prepared_at(prepared, knobs.precision)?, &settings)?;
    render_setting(gpu, size, knobs, prepared)?;
    let against_cpu = against_cpu.then(|| {
        let cpu = crate::trace::CpuReference {
            numerics: knobs.numerics,
            cutoff: knobs.cutoff,
            samples: knobs.samples,
            ..Default::default()
        };
        let (same, _) = crate::trace::render_with(scene, &settings, cpu, &|| {});
        SameSettings {
            max_difference: reference::max_change(&same, &image),
            rmse: reference::rms_change(&same, &image),
        }
    });
    crate::error::check_deadline("rendering the CPU reference of a setting")?;
    Ok(Pending {
        schedule: counted.schedule,
        rays: counted.rays.total().total(),
        against_cpu,
        frames: Vec::new(),
        image: None,
    })
}

/// One timed frame of a setting: the image and its GPU frame time (the host's time where
/// the device has no timestamps).
fn render_setting(
    gpu: &mut GpuRenderer,
    size: (u32, u32),
    knobs: &Knobs,
    prepared: &[(Precision, PreparedScene)],
) -> Result<(Image, f64)> {
    apply(gpu, knobs, false)?;
    let (image, profile) = gpu.render_prepared(
        prepared_at(prepared, knobs.precision)?,
        &settings_of(size, knobs),
    )?;
    Ok((image, profile.frame_ms.unwrap_or(profile.host_ms)))
}

/// Marks the rows no other row beats on both time and FLIP mean.
pub fn mark_pareto(rows: &mut [Row]) {
    let points: Vec<Option<(f64, f64)>> = rows
        .iter()
        .map(|r| r.measured().map(|m| (m.frame_ms, m.flip_mean)))
        .collect();
    for (i, row) in rows.iter_mut().enumerate() {
        row.pareto = match points[i] {
            Some((t, f)) => !points.iter().enumerate().any(|(j, p)| {
                j != i && p.is_some_and(|(t2, f2)| t2 <= t && f2 <= f && (t2 < t || f2 < f))
            }),
            None => false,
        };
    }
}

/// How one scene's accuracy run is done.
#[derive(Debug, Clone)]
pub struct SceneRun {
    /// The image size of the grid and the reference.
    pub width: u32,
    pub height: u32,
    pub quick: bool,
    pub repeat: u32,
    /// Where converged references are cached (`None`: built every time).
    pub cache: Option<std::path::PathBuf>,
}

/// What an accuracy run tells its watcher.
pub enum Progress<'a> {
    /// The reference is being built: what is rendering.
    Reference(&'a str),
    /// The reference is ready (built or read from the cache).
    ReferenceReady(&'a ReferenceInfo),
    /// Setting `done` of `all` starts (`label`), or all are done (`done == all`).
    Setting {
        done: usize,
        all: usize,
        label: &'a str,
    },
}

/// The whole run for one scene: its converged reference, the grid on `gpu`, the answers.
pub fn measure_scene(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    name: &str,
    run: &SceneRun,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<report::AccuracyReport> {
    let convergence = Convergence::of_run(run.quick);
    let reference = converged_reference(
        scene,
        run.width,
        run.height,
        convergence,
        run.cache.as_deref(),
        &mut |what| progress(Progress::Reference(what)),
    )?;
    progress(Progress::ReferenceReady(&reference.info));
    let scene_depth = scene.settings().depth;
    // The deepest depth worth a row: past the default cutoff's effective depth, every
    // depth renders the same rays.
    let deepest = crate::scene::Features::of(
        scene,
        &RenderSettings {
            width: run.width,
            height: run.height,
            depth: reference.info.depth,
        },
        DEFAULT_CUTOFF,
    )
    .effective_depth;
    let settings = grid(scene_depth, deepest, run.quick);
    let rows = run_grid(
        gpu,
        scene,
        (run.width, run.height),
        &reference.image,
        &settings,
        RunOptions { repeat: run.repeat },
        &mut |done, all, label| progress(Progress::Setting { done, all, label }),
    )?;
    let answers = report::answers(&rows, &reference.info);
    let d = gpu.device();
    Ok(report::AccuracyReport {
        version: report::JSON_VERSION,
        scene: name.to_owned(),
        device: d.name.clone(),
        driver: format!("{} {}", d.driver_name, d.driver_info)
            .trim()
            .to_owned(),
        width: run.width,
        height: run.height,
        repeat: run.repeat,
        quick: run.quick,
        reference: reference.info,
        rows,
        answers,
    })
}

/// Writes accuracy.md, .csv, .json, .svg and .png into `dir` (made if missing); returns
/// their paths. Each file is written whole or not at all.
pub fn write_outputs(
    dir: &std::path::Path,
    report: &report::AccuracyReport,
) -> Result<Vec<std::path::PathBuf>> {
    let mut written = crate::bench::write_texts(
        dir,
        &[
            ("accuracy.md", report.to_markdown()),
            ("accuracy.csv", report.to_csv()),
            ("accuracy.json", report.to_json()),
        ],
    )?;
    let title = format!(
        "{}: time against error on {} ({}x{})",
        report.scene, report.device, report.width, report.height
    );
    written.extend(plot::write_plot(dir, "accuracy", &title, &report.rows)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_starts_at_the_default_and_varies_one_knob_at_a_time() {
        for quick in [false, true] {
            let g = grid(4, 9, quick);
            assert!(g[0].is_default && g[0].label == "default");
            assert_eq!(g.iter().filter(|s| s.is_default).count(), 1);
            let d = g[0].knobs;
            assert_eq!(
                (d.precision, d.samples, d.depth, d.cutoff, d.schedule),
                (Precision::F32, 1, 4, DEFAULT_CUTOFF, "auto")
            );
            for (i, s) in g.iter().enumerate() {
                assert!(
                    g[..i].iter().all(|t| t.knobs != s.knobs),
                    "{} repeats a setting",
                    s.label
                );
                let k = s.knobs;
                let differs = [
                    k.precision != d.precision,
                    k.samples != d.samples,
                    k.depth != d.depth,
                    k.cutoff != d.cutoff,
                    k.numerics != d.numerics,
                    k.schedule != d.schedule,
                ]
                .iter()
                .filter(|&&x| x)
                .count();
                match s.group {
                    "default" => assert_eq!(differs, 0),
                    "combined" => assert!(differs >= 2, "{}", s.label),
                    _ => assert_eq!(differs, 1, "{}", s.label),
                }
            }
            for group in [
                "precision",
                "samples",
                "depth",
                "cutoff",
                "numerics",
                "schedule",
            ] {
                assert!(g.iter().any(|s| s.group == group), "{group} missing");
            }
            assert!(
                g.iter().any(|s| s.knobs.depth == 9),
                "the deepest depth is tried"
            );
        }
        assert!(grid(4, 9, true).len() * 3 < grid(4, 9, false).len());
    }

    fn row(label: &str, ms: f64, flip: f64) -> Row {
        let mut setting = grid(2, 2, true).remove(0);
        setting.label = label.into();
        setting.is_default = label == "default";
        Row {
            setting,
            outcome: Outcome::Ok(Measured {
                schedule: "megakernel",
                frame_ms: ms,
                frames_ms: vec![ms],
                flip_mean: flip,
                flip_p99: flip,
                rmse: flip,
                max_difference: flip,
                share_over_1_255: 0.0,
                rays: 1,
                against_cpu: None,
            }),
            pareto: false,
        }
    }

    #[test]
    fn the_pareto_front_keeps_what_nothing_beats_on_both() {
        let mut rows = vec![
            row("default", 10.0, 0.05),
            row("slow and bad", 20.0, 0.06),
            row("fast", 5.0, 0.08),
            row("good", 40.0, 0.01),
            row("tied with default", 10.0, 0.05),
        ];
        rows.push(Row {
            outcome: Outcome::Failed {
                error: "no float64".into(),
            },
            ..row("failed", 1.0, 0.0)
        });
        mark_pareto(&mut rows);
        let front: Vec<&str> = rows
            .iter()
            .filter(|r| r.pareto)
            .map(|r| r.setting.label.as_str())
            .collect();
        assert_eq!(front, ["default", "fast", "good", "tied with default"]);
    }
}
