//! `paprsek accuracy`: what each accuracy knob costs in time and buys in error.

use std::path::{Path, PathBuf};

use clap::Args;

use paprsek::gpu::GpuRenderer;
use paprsek::scene::RenderSettings;
use paprsek::Result;

use super::options::*;
use super::output::*;
use super::say::{data_line, note};

#[derive(Args)]
pub(crate) struct AccuracyArgs {
    /// The scene files; each gets a folder of results under --output.
    #[arg(required = true)]
    pub(crate) scenes: Vec<PathBuf>,
    /// The folder for the results: SCENE/accuracy.{md,csv,json,svg,png} and summary.md.
    #[arg(short, long, default_value = "accuracy")]
    pub(crate) output: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// A reduced grid at most 96 pixels wide (unless --width or --height says otherwise),
    /// references up to 64 samples: seconds, for a first look.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Image width (default: the scene's own, at most 96 with --quick); given alone, the
    /// height follows in the scene's aspect.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) width: Option<u32>,
    /// Image height; given alone, the width follows in the scene's aspect.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) height: Option<u32>,
    /// Timed frames per setting (default 3); the median is reported, and their spread is
    /// the noise within which two settings' times cannot be told apart.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, 1000))]
    pub(crate) repeat: Option<u32>,
    /// Where converged references are cached (default ~/.cache/paprsek/references).
    #[arg(long)]
    pub(crate) cache: Option<PathBuf>,
    /// Build every reference afresh and cache nothing.
    #[arg(long, conflicts_with = "cache")]
    pub(crate) no_cache: bool,
    /// Only build (or find) the converged references and cache them, with no device:
    /// e.g. on a many-core machine before the grid runs elsewhere with --cache.
    #[arg(long, conflicts_with = "no_cache")]
    pub(crate) references_only: bool,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
}

/// A scene to measure: its label in messages, the stem of its output folder, the scene
/// and the size to render it at.
struct Job {
    label: String,
    stem: String,
    scene: paprsek::Scene,
    width: u32,
    height: u32,
}

pub(crate) fn accuracy(args: &AccuracyArgs) -> Result<()> {
    check_output_folder(&args.output)?;
    // Every scene is read and sized before any work, so a bad one costs nothing.
    let jobs = args
        .scenes
        .iter()
        .map(|path| job(args, path))
        .collect::<Result<Vec<_>>>()?;
    let cache = if args.no_cache {
        None
    } else {
        Some(
            args.cache
                .clone()
                .unwrap_or_else(paprsek::accuracy::default_cache_dir),
        )
    };
    if args.references_only {
        return build_references(args, &jobs, cache.as_deref());
    }
    let mut gpu = GpuRenderer::new(&paprsek::gpu::context_options(args.device.clone()))?;
    let mut summary = format!(
        "# What accuracy costs

Device: {} ({} {}); {}.

{}
",
        gpu.device().name,
        gpu.device().driver_name,
        gpu.device().driver_info,
        std::env::args().collect::<Vec<_>>().join(" "),
        paprsek::accuracy::report::SUMMARY_HEADER
    );
    for job in &jobs {
        summary.push_str(&measure(args, job, &mut gpu, cache.clone())?);
        summary.push('\n');
    }
    let path = args.output.join("summary.md");
    write_text(&path, &summary)?;
    Ok(())
}

/// The scene at `path`, read and sized by the arguments (by default its own size, or at
/// most 96 pixels wide in a quick run, its aspect kept).
fn job(args: &AccuracyArgs, path: &Path) -> Result<Job> {
    let scene = load(path)?;
    let screen = scene.screen();
    // A quick run is at most 96 pixels wide unless a side is given.
    let width = match (args.width, args.height) {
        (None, None) if args.quick => Some(96.min(screen.width)),
        (w, _) => w,
    };
    let (width, height) = screen.size_for(width, args.height);
    RenderSettings {
        width,
        height,
        depth: screen.depth,
    }
    .check()?;
    let stem = path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    Ok(Job {
        label: scene_label(path),
        stem,
        scene,
        width,
        height,
    })
}

/// `--references-only`: each scene's converged reference, built (or found) and explained.
fn build_references(args: &AccuracyArgs, jobs: &[Job], cache: Option<&Path>) -> Result<()> {
    let convergence = paprsek::accuracy::Convergence::of_run(args.quick);
    for job in jobs {
        let bar = progress_bar(0, "steps");
        let reference = paprsek::accuracy::converged_reference(
            &job.scene,
            job.width,
            job.height,
            convergence,
            cache,
            &mut |what| bar.set_message(format!("{}: {what}", job.stem)),
        )?;
        bar.finish_and_clear();
        note(format_args!("{}: {}", job.stem, reference.info.explain()));
    }
    Ok(())
}

/// One scene's grid measured and written out, with what it answers said; its row of the
/// summary.
fn measure(
    args: &AccuracyArgs,
    job: &Job,
    gpu: &mut GpuRenderer,
    cache: Option<PathBuf>,
) -> Result<String> {
    use paprsek::accuracy::{self, Progress, SceneRun};
    let stem = &job.stem;
    let run = SceneRun {
        width: job.width,
        height: job.height,
        quick: args.quick,
        repeat: args.repeat.unwrap_or(3),
        cache,
    };
    let bar = progress_bar(0, "settings");
    bar.set_message(format!("{stem}: reference"));
    let result = accuracy::measure_scene(gpu, &job.scene, &job.label, &run, &mut |p| match p {
        Progress::Reference(what) => bar.set_message(format!("{stem}: {what}")),
        Progress::ReferenceReady(info) => {
            bar.suspend(|| note(format_args!("{stem}: {}", info.explain())));
        }
        Progress::Setting { done, all, label } => {
            bar.set_length(all as u64);
            bar.set_position(done as u64);
            bar.set_message(format!("{stem}: {label}"));
        }
    })?;
    bar.finish_and_clear();
    let written = accuracy::write_outputs(&args.output.join(stem), &result)?;
    for line in result.answer_lines() {
        data_line(format_args!("{stem}: {line}"));
    }
    let failed = result
        .rows
        .iter()
        .filter(|r| r.measured().is_none())
        .count();
    if failed > 0 {
        data_line(format_args!(
            "{stem}: {failed} setting(s) failed; the table says why"
        ));
    }
    for path in written {
        note(format_args!("wrote {}", path.display()));
    }
    Ok(result.summary_row())
}
