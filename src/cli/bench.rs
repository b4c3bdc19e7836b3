//! `paprsek bench`: the thesis's measurements, the mesh benchmark and their plots.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use paprsek::gpu::GpuRenderer;
use paprsek::scene::{self, RenderSettings};
use paprsek::{Error, Result};

use super::options::*;
use super::output::*;
use super::say::{note, warn};

#[derive(Subcommand)]
pub(crate) enum BenchCommand {
    /// Tables 6.2 and 6.3, Figures 6.1 and 6.3 to 6.5 and the appendix renders, with the
    /// thesis's numbers beside ours: markdown, CSV and plots (SVG and PNG).
    Thesis(BenchArgs),
    /// The BVH against brute force: a procedural terrain from 10^2 to 10^6 triangles
    /// (rays per second, build time and memory), then time.txt and the knot with and
    /// without the tree: markdown, CSV and a log-log plot.
    Meshes(MeshBenchArgs),
    /// Redraw the figures of a `bench thesis` run from its measurements.csv (for a run made
    /// on a machine that could not draw them, or to restyle old runs).
    Plot(PlotArgs),
}

#[derive(Args)]
pub(crate) struct MeshBenchArgs {
    /// Folder for meshes.md, meshes.csv and meshes.svg/png (--out, as before, too).
    #[arg(short, long = "output", alias = "out", default_value = "bench-meshes")]
    pub(crate) out: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    #[command(flatten)]
    pub(crate) schedule: ScheduleArg,
    /// The width of the terrain's frames.
    #[arg(long, default_value_t = 1024, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) width: u32,
    /// The height of the terrain's frames.
    #[arg(long, default_value_t = 768, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) height: u32,
    /// The largest terrain (half-decades from 100 up to it).
    #[arg(long, default_value_t = 1_000_000, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(u32::MAX)))]
    pub(crate) max_triangles: u32,
    /// Brute force is timed up to this many triangles.
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(u32::MAX)))]
    pub(crate) brute_max: u32,
    /// Timed frames per point after one warm-up; the median counts.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<u32>(1, 1000))]
    pub(crate) repeat: u32,
    /// Time only the terrain, leaving out the scene files that are timed by default (the
    /// built-in time.txt, and scenes/meshes/knot.txt where it is found).
    #[arg(long)]
    pub(crate) no_scenes: bool,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
}

#[derive(Args)]
pub(crate) struct PlotArgs {
    /// The measurements.csv a `bench thesis` run wrote.
    pub(crate) csv: PathBuf,
    /// Folder for the figures (--out, as before, too); default: the folder of the CSV.
    #[arg(short, long = "output", alias = "out")]
    pub(crate) out: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// A reduced series (a quarter of the resolution, fewer points) for a quick look.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Frames per point after one warm-up; the median counts. Default 3 (1 with --quick).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, 1000))]
    pub(crate) repeat: Option<u32>,
    /// Folder for results.md, measurements.csv and the figures (--out, as before, too).
    #[arg(short, long = "output", alias = "out", default_value = "bench-thesis")]
    pub(crate) out: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    #[command(flatten)]
    pub(crate) schedule: ScheduleArg,
    #[command(flatten)]
    pub(crate) numerics: NumericsArgs,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
    /// Folder holding the appendix scenes (house0..3, test, time); default: the copies
    /// built into paprsek, so the bench runs from any folder.
    #[arg(long)]
    pub(crate) scenes: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
}

pub(crate) fn bench_thesis(args: &BenchArgs) -> Result<()> {
    use paprsek::bench::{self, BenchConfig};
    args.schedule.check()?;
    check_output_folder(&args.out)?;
    let config = BenchConfig {
        quick: args.quick,
        repeat: args
            .repeat
            .map_or(if args.quick { 1 } else { 3 }, |r| r as usize),
        numerics: args.numerics.get(),
        accel: args.accel.get(),
    };
    // Timing runs: the kernels are specialized without the ray counters.
    let mut gpu = GpuRenderer::new(&paprsek::gpu::context_options(args.device.clone()))?
        .with_schedule(args.schedule.name())?
        .with_numerics(args.numerics.get())
        .with_accel(args.accel.get())
        .with_ray_counting(false);
    let device = gpu.device().clone();
    let bar = progress_bar(bench::point_count(&config) as u64, "points");
    let measurements = bench::run(&mut gpu, &config, args.scenes.as_deref(), |m| {
        bar.set_message(format!(
            "{} {}: {:.1} ms",
            m.series.name(),
            m.backend.name(),
            m.ms
        ));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let driver = format!("{} {}", device.driver_name, device.driver_info);
    let date = bench::today();
    let context = bench::Context {
        device: &device.name,
        driver: driver.trim(),
        date: &date,
        command: &command,
        quick: args.quick,
    };
    let (written, warnings) = bench::write_report(&args.out, &measurements, &context)?;
    for w in &warnings {
        warn(w);
    }
    note(format_args!(
        "{} points measured on {}",
        measurements.len(),
        device.name
    ));
    for path in written {
        note(format_args!("wrote {}", path.display()));
    }
    Ok(())
}

pub(crate) fn bench_meshes(args: &MeshBenchArgs) -> Result<()> {
    use paprsek::bench::meshes::{self, MeshBenchConfig};
    args.schedule.check()?;
    check_output_folder(&args.out)?;
    let settings = RenderSettings {
        width: args.width,
        height: args.height,
        depth: 0,
    };
    settings.check()?;
    let mut scenes = Vec::new();
    if !args.no_scenes {
        let text = paprsek::scene::builtin::thesis_scene("time")
            .ok_or_else(|| Error::Invalid("time.txt is not built in".into()))?;
        let time = scene::parse_str(text, "scenes/thesis/time.txt (built in)")?.scene;
        scenes.push(("time.txt".to_owned(), time));
        let knot = Path::new("scenes/meshes/knot.txt");
        if knot.exists() {
            scenes.push(("knot.txt".to_owned(), load(knot)?));
        }
    }
    let config = MeshBenchConfig {
        sizes: MeshBenchConfig::sizes_up_to(args.max_triangles),
        brute_max: args.brute_max,
        settings,
        repeat: args.repeat as usize,
        scenes,
    };
    let mut gpu = GpuRenderer::new(&paprsek::gpu::context_options(args.device.clone()))?
        .with_schedule(args.schedule.name())?;
    let device = gpu.device().clone();
    let bar = progress_bar(0, "steps");
    let bench = meshes::run(&mut gpu, &config, |step| {
        bar.set_message(step.to_owned());
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let driver = format!("{} {}", device.driver_name, device.driver_info);
    let date = paprsek::bench::today();
    let context = paprsek::bench::Context {
        device: &device.name,
        driver: driver.trim(),
        date: &date,
        command: &command,
        quick: false,
    };
    for path in meshes::write_report(&args.out, &bench, &context, settings)? {
        note(format_args!("wrote {}", path.display()));
    }
    Ok(())
}

pub(crate) fn bench_plot(args: &PlotArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.csv).map_err(|source| Error::Read {
        path: args.csv.clone(),
        source,
    })?;
    let measurements = paprsek::bench::csv::read(&text, &args.csv)?;
    // A bare file name has the empty path as its parent; "." says the same in messages.
    let dir = args.out.clone().unwrap_or_else(|| {
        args.csv
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    });
    check_output_folder(&dir)?;
    let (written, warnings) = paprsek::bench::write_figures(&dir, &measurements)?;
    for path in &written {
        note(format_args!("wrote {}", path.display()));
    }
    if !warnings.is_empty() {
        // Drawing the figures is this command's whole job: a figure missing is a failure
        // of the run (a missing font, a full disk), not of the input.
        return Err(Error::Write {
            path: dir,
            reason: warnings.join("; "),
        });
    }
    Ok(())
}
