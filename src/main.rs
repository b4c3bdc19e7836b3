//! The `paprsek` command line: parses arguments, calls the library, prints, and maps
//! errors to exit codes (0 success, 2 bad input, 1 runtime failure).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

use paprsek::gpu::{FrameProfile, GpuRenderer};
use paprsek::image::check_output_path;
use paprsek::scene::generate::{generate, GenerateOptions};
use paprsek::scene::{self, thesis_stack_bytes, Features, Overrides, RenderSettings, Screen};
use paprsek::{Error, Result};

#[derive(Parser)]
#[command(
    name = "paprsek",
    version,
    about = "A Whitted ray tracer: f64 CPU reference, Vulkan compute backend"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress display on stderr (it is shown only on a terminal anyway).
    #[arg(long, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to an image.
    Render(RenderArgs),
    /// Time every GPU kernel of a scene's frame, over repeated frames.
    Profile(ProfileArgs),
    /// Compare two images (PNG, EXR or PFM); the exit code says whether they are within
    /// the threshold (0) or not (1).
    Compare(CompareArgs),
    /// Measure what each accuracy knob costs in GPU time and buys in error against a
    /// converged reference (docs/ACCURACY.md).
    Accuracy(AccuracyArgs),
    /// Redo the thesis's measurements on a device.
    Bench {
        #[command(subcommand)]
        suite: BenchCommand,
    },
    /// List the Vulkan devices with what paprsek needs to know of them.
    Devices,
    /// Validate a scene file and report what rendering it involves.
    Check {
        /// The scene file (- reads it from standard input).
        scene: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// The contribution cutoff the estimate assumes (see `render --cutoff`).
        #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
        cutoff: f32,
    },
    /// Make scene files.
    Scene {
        #[command(subcommand)]
        action: SceneCommand,
    },
    /// Show a scene in a window, rendered again whenever the file is saved, the window
    /// resized, a key pressed or the camera dragged (docs/view.md; press H for the keys).
    View(ViewArgs),
}

#[derive(Args)]
struct ViewArgs {
    /// The scene file; it is watched, and read again whenever it is saved.
    scene: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    #[command(flatten)]
    schedule: ScheduleArg,
    #[command(flatten)]
    accel: AccelArgs,
    #[command(flatten)]
    sampling: SamplingArgs,
    /// The window's first inner width in pixels (default: the Screen block's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(paprsek::scene::MAX_SIDE)))]
    width: Option<u32>,
    /// The window's first inner height in pixels (default: the Screen block's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(paprsek::scene::MAX_SIDE)))]
    height: Option<u32>,
    /// Ray-tracing depth (default: the Screen block's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=i64::from(paprsek::scene::MAX_DEPTH)))]
    depth: Option<u32>,
    /// Render frame after frame, and end after this many are presented (for tests and
    /// timing; without it a frame is rendered only when something changes).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    frames: Option<u64>,
    /// When the view ends, write the last frame presented, as read back from the window's
    /// swapchain image (.png, .exr or .pfm).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// A line on stderr for every frame presented, with its size, settings and GPU time.
    #[arg(long)]
    verbose: bool,
}

#[derive(Args)]
struct CompareArgs {
    /// The reference image.
    reference: PathBuf,
    /// The image to test against it.
    test: PathBuf,
    /// The metric the threshold applies to: over-tolerance (share of pixels over the
    /// tolerance), flip-mean, flip-p99, rmse, psnr (passes when at least the threshold),
    /// max-diff.
    #[arg(long, default_value = "over-tolerance")]
    metric: String,
    /// The largest value of the metric that passes (the smallest, for psnr). Default per
    /// metric: over-tolerance 0.001, flip-mean 0.002, flip-p99 0.05, rmse 0.005, psnr 45,
    /// max-diff 0.
    #[arg(long, allow_negative_numbers = true)]
    threshold: Option<f64>,
    /// Per-channel tolerance in 8-bit steps for counting differing pixels.
    #[arg(long, default_value_t = 2)]
    tolerance: u8,
    /// Write a difference image for a person to look at.
    #[arg(long)]
    diff: Option<PathBuf>,
    /// What the difference image shows: the FLIP error map in magma, or the absolute
    /// difference amplified 8 times.
    #[arg(long, value_enum, default_value_t = DiffKind::Flip)]
    diff_kind: DiffKind,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DiffKind {
    Flip,
    Abs,
}

#[derive(Subcommand)]
enum BenchCommand {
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
struct MeshBenchArgs {
    /// Folder for meshes.md, meshes.csv and meshes.svg/png.
    #[arg(long, default_value = "bench-meshes")]
    out: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    #[command(flatten)]
    schedule: ScheduleArg,
    /// The terrain's frames.
    #[arg(long, default_value_t = 1024)]
    width: u32,
    #[arg(long, default_value_t = 768)]
    height: u32,
    /// The largest terrain (half-decades from 100 up to it).
    #[arg(long, default_value_t = 1_000_000)]
    max_triangles: u32,
    /// Brute force is timed up to this many triangles.
    #[arg(long, default_value_t = 10_000)]
    brute_max: u32,
    /// Timed frames per point after one warm-up; the median counts.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Time the scene files too (the built-in time.txt and scenes/meshes/knot.txt when it
    /// is found); off, only the terrain.
    #[arg(long)]
    no_scenes: bool,
    #[command(flatten)]
    limit: TimeoutArg,
}

#[derive(Args)]
struct PlotArgs {
    /// The measurements.csv a `bench thesis` run wrote.
    csv: PathBuf,
    /// Folder for the figures; default: the folder of the CSV.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    /// A reduced series (a quarter of the resolution, fewer points) for a quick look.
    #[arg(long)]
    quick: bool,
    /// Frames per point after one warm-up; the median counts. Default 3 (1 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: Option<u32>,
    /// Folder for results.md, measurements.csv and the figures.
    #[arg(long, default_value = "bench-thesis")]
    out: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    #[command(flatten)]
    schedule: ScheduleArg,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    accel: AccelArgs,
    /// Folder holding the appendix scenes (house0..3, test, time); default: the copies
    /// built into paprsek, so the bench runs from any folder.
    #[arg(long)]
    scenes: Option<PathBuf>,
    #[command(flatten)]
    limit: TimeoutArg,
}

#[derive(Subcommand)]
enum SceneCommand {
    /// Generate a deterministic scene for the thesis's measurement series.
    Generate(GenerateArgs),
    /// Write a scene in another renderer's format.
    Export(ExportArgs),
}

#[derive(Args)]
struct ExportArgs {
    /// The scene file (- reads it from standard input).
    scene: PathBuf,
    /// Write POV-Ray 3.7 SDL (the only format for now; docs/scene-format.md lists how its
    /// shading differs).
    #[arg(long, required = true)]
    pov: bool,
    /// Output file; default: standard output.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The contribution cutoff, written as POV-Ray's adc_bailout.
    #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
    cutoff: f32,
    #[command(flatten)]
    overrides: OverrideArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The f64 CPU reference tracer.
    Cpu,
    /// The GPU renderer on Vulkan compute.
    Vulkan,
}

#[derive(Args)]
struct RenderArgs {
    /// The scene file (- reads it from standard input).
    scene: PathBuf,
    /// Output image (.png, .exr or .pfm; - writes a PNG to standard output). Default: the
    /// scene's name with .png, in the current folder.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Which renderer to use.
    #[arg(long, value_enum, default_value_t = Backend::Vulkan)]
    backend: Backend,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    #[command(flatten)]
    schedule: ScheduleArg,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    accel: AccelArgs,
    #[command(flatten)]
    sampling: SamplingArgs,
    #[command(flatten)]
    overrides: OverrideArgs,
    #[command(flatten)]
    limit: TimeoutArg,
    #[command(flatten)]
    tiles: TileBudgetArg,
}

#[derive(Args)]
struct AccuracyArgs {
    /// The scene files; each gets a folder of results under --output.
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// The folder for the results: SCENE/accuracy.{md,csv,json,svg,png} and summary.md.
    #[arg(short, long, default_value = "accuracy")]
    output: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// A reduced grid at 96 pixels wide (unless --width says otherwise), one timed
    /// frame per setting, references up to 64 samples: seconds, for a first look and CI.
    #[arg(long)]
    quick: bool,
    /// Image width (default: the scene's own, 96 with --quick); the height follows the
    /// scene's aspect unless --height is given.
    #[arg(long)]
    width: Option<u32>,
    #[arg(long)]
    height: Option<u32>,
    /// Timed frames per setting (default 3, 1 with --quick); the median is reported.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: Option<u32>,
    /// Where converged references are cached (default ~/.cache/paprsek/references).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Build every reference afresh and cache nothing.
    #[arg(long, conflicts_with = "cache")]
    no_cache: bool,
    /// Only build (or find) the converged references and cache them, with no device:
    /// e.g. on a many-core machine before the grid runs elsewhere with --cache.
    #[arg(long, conflicts_with = "no_cache")]
    references_only: bool,
    #[command(flatten)]
    limit: TimeoutArg,
}

/// Samples per pixel and the GPU's arithmetic precision (docs/ACCURACY.md).
#[derive(Args)]
struct SamplingArgs {
    /// Samples per pixel: 1 traces each pixel's centre; more are stratified with a fixed
    /// jitter (the same bits on every run) and box-filtered, in every renderer.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=i64::from(paprsek::scene::MAX_SAMPLES)))]
    spp: u32,
    /// The GPU kernels' arithmetic: f32 (the default) or f64, on devices with
    /// shaderFloat64. The CPU reference is always f64.
    #[arg(long, value_enum)]
    precision: Option<PrecisionArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PrecisionArg {
    F32,
    F64,
}

impl SamplingArgs {
    fn precision(&self) -> paprsek::gpu::Precision {
        match self.precision {
            Some(PrecisionArg::F64) => paprsek::gpu::Precision::F64,
            _ => paprsek::gpu::Precision::F32,
        }
    }
}

/// How rays find what they meet, in every renderer (docs/bvh.md).
#[derive(Args)]
struct AccelArgs {
    /// bvh: the bounding volume hierarchy, built on the host and shared by the CPU
    /// reference and every GPU schedule; none: every object for every ray, as the thesis
    /// does (kept for comparison).
    #[arg(long, value_enum, default_value_t = AccelArg::Bvh)]
    accel: AccelArg,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum AccelArg {
    Bvh,
    None,
}

impl AccelArgs {
    fn get(&self) -> paprsek::bvh::Accel {
        match self.accel {
            AccelArg::Bvh => paprsek::bvh::Accel::Bvh,
            AccelArg::None => paprsek::bvh::Accel::None,
        }
    }
}

/// The numerical methods, in every renderer (docs/shading.md).
#[derive(Args)]
struct NumericsArgs {
    /// Ray-object tests: robust (stable sphere quadratic, watertight triangles, corrected
    /// hit points) or the thesis's own.
    #[arg(long, value_enum, default_value_t = Method::Robust)]
    intersect: Method,
    /// Ray offsets: robust (a few units in the last place of the hit point) or the
    /// thesis's 1e-4 max(1, |P|).
    #[arg(long, value_enum, default_value_t = Method::Robust)]
    offset: Method,
    /// Contribution cutoff: a reflected or refracted ray whose weight along its path is
    /// below it is not traced; 0 traces every ray (docs/shading.md).
    #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
    cutoff: f32,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    Thesis,
    Robust,
}

impl NumericsArgs {
    /// The cutoff, checked (0 to 1).
    fn cutoff(&self) -> Result<f32> {
        paprsek::scene::check_cutoff(self.cutoff)?;
        Ok(self.cutoff)
    }

    fn get(&self) -> paprsek::scene::Numerics {
        use paprsek::scene::{IntersectMethod, Numerics, OffsetMethod};
        Numerics {
            intersect: match self.intersect {
                Method::Thesis => IntersectMethod::Thesis,
                Method::Robust => IntersectMethod::Robust,
            },
            offset: match self.offset {
                Method::Thesis => OffsetMethod::Thesis,
                Method::Robust => OffsetMethod::Robust,
            },
        }
    }
}

/// The GPU schedule: how a frame's rays are organised into kernel launches.
#[derive(Args)]
struct ScheduleArg {
    /// GPU schedule (the Vulkan backend): auto (the default: picks per frame, see
    /// docs/gpu.md), megakernel, wavefront or thesis.
    #[arg(long = "schedule")]
    given: Option<String>,
}

impl ScheduleArg {
    fn name(&self) -> &str {
        self.given.as_deref().unwrap_or("auto")
    }

    /// Refuses an unknown name before any device is opened or work is done.
    fn check(&self) -> Result<()> {
        match self.name() {
            "auto" => Ok(()),
            name => paprsek::gpu::schedule(name).map(|_| ()),
        }
    }
}

#[derive(Args)]
struct ProfileArgs {
    /// The scene file (- reads it from standard input).
    scene: PathBuf,
    /// Measured frames; the table shows medians over them.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    repeat: u32,
    /// Frames rendered first and not measured (pipeline and cache warm-up).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(0..=10_000))]
    warmup: u32,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// Also write the numbers as JSON (docs/profile.md).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Also write the last frame as a Chrome trace (Perfetto, chrome://tracing).
    #[arg(long)]
    trace: Option<PathBuf>,
    #[command(flatten)]
    schedule: ScheduleArg,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    accel: AccelArgs,
    #[command(flatten)]
    sampling: SamplingArgs,
    /// Run the kernels specialized without the ray counters (pure timing).
    #[arg(long)]
    no_ray_counts: bool,
    #[command(flatten)]
    overrides: OverrideArgs,
    #[command(flatten)]
    limit: TimeoutArg,
    #[command(flatten)]
    tiles: TileBudgetArg,
}

/// A time limit on the whole command.
#[derive(Args)]
struct TimeoutArg {
    /// Stop after this many seconds with exit code 1 and nothing unfinished written: every
    /// wait for the GPU gives up at the limit, no GPU work starts after it, and the CPU's
    /// work stops at its next row or frame.
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    timeout: Option<std::time::Duration>,
}

/// A positive, finite number of seconds.
fn parse_seconds(text: &str) -> std::result::Result<std::time::Duration, String> {
    let seconds: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if !(seconds > 0.0) {
        return Err(format!("{text}: the limit must be more than 0 seconds"));
    }
    std::time::Duration::try_from_secs_f64(seconds).map_err(|_| format!("{text}: too large"))
}

/// The per-tile memory the GPU may plan for.
#[derive(Args)]
struct TileBudgetArg {
    /// Cap the memory of one tile's stacks and queues at MIB mebibytes: smaller tiles,
    /// more of them. Default: half of what the device may use (its VK_EXT_memory_budget
    /// budget where the driver reports one, else its largest device-local heap).
    #[arg(long, value_name = "MIB", value_parser = parse_mebibytes)]
    tile_budget: Option<u64>,
}

impl TileBudgetArg {
    fn apply(&self, renderer: GpuRenderer) -> GpuRenderer {
        match self.tile_budget {
            Some(bytes) => renderer.with_stack_budget(bytes),
            None => renderer,
        }
    }
}

/// A positive number of mebibytes (fractions too: 0.5 is 512 KiB), as bytes.
fn parse_mebibytes(text: &str) -> std::result::Result<u64, String> {
    let mib: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number of mebibytes"))?;
    let bytes = mib * (1u64 << 20) as f64;
    if !(bytes >= 1.0 && bytes <= (1u64 << 50) as f64) {
        return Err(format!("{text}: from 1 byte to 2^30 MiB"));
    }
    Ok(bytes as u64)
}

/// Values that replace the Screen block's.
#[derive(Args)]
struct OverrideArgs {
    /// Image width in pixels (keeps the file's horizontal field of view).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    height: Option<u32>,
    /// Ray-tracing depth (0 = ray casting).
    #[arg(long)]
    depth: Option<u32>,
}

impl OverrideArgs {
    fn get(&self) -> Overrides {
        Overrides {
            width: self.width,
            height: self.height,
            depth: self.depth,
        }
    }
}

#[derive(Args)]
struct GenerateArgs {
    /// Objects (spheres + triangles), the floor included.
    #[arg(long, default_value_t = 111)]
    objects: u32,
    /// Point lights.
    #[arg(long, default_value_t = 1)]
    lights: u32,
    /// Only spheres (the thesis's CPU comparison scenes).
    #[arg(long)]
    spheres_only: bool,
    #[arg(long, default_value_t = 700)]
    width: u32,
    #[arg(long, default_value_t = 700)]
    height: u32,
    #[arg(long, default_value_t = 4)]
    depth: u32,
    /// Seed of the deterministic generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Make a procedural mesh instead: a scene with one <Mesh> item, and its OBJ file
    /// beside the scene (same name, .obj). Needs --output.
    #[arg(long, value_enum, requires = "output")]
    mesh: Option<MeshShapeArg>,
    /// Triangles of the --mesh (the nearest the shape allows).
    #[arg(long, default_value_t = 10_000, requires = "mesh")]
    triangles: u32,
    /// Where to write the scene; standard output when left out.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MeshShapeArg {
    /// A displaced grid seen from above: fills the view at any size.
    Terrain,
    /// A latitude-longitude sphere.
    Sphere,
}

/// Rust ignores SIGPIPE, so a closed pipe (`paprsek devices | head -1`) makes the next
/// print panic. Unix tools end quietly instead: restore the default action.
fn end_quietly_on_closed_pipes() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; setting a signal's
    // disposition to SIG_DFL has no other effect on the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    end_quietly_on_closed_pipes();
    let cli = Cli::parse();
    let timeout = match &cli.command {
        Command::Render(a) => a.limit.timeout,
        Command::Profile(a) => a.limit.timeout,
        Command::Accuracy(a) => a.limit.timeout,
        Command::Bench {
            suite: BenchCommand::Thesis(a),
        } => a.limit.timeout,
        Command::Bench {
            suite: BenchCommand::Meshes(a),
        } => a.limit.timeout,
        _ => None,
    };
    if let Some(limit) = timeout {
        start_the_clock(limit);
    }
    let result = match cli.command {
        Command::Render(args) => render(&args, cli.quiet),
        Command::Devices => devices(),
        Command::Compare(args) => return compare(&args),
        Command::Bench {
            suite: BenchCommand::Thesis(args),
        } => bench_thesis(&args, cli.quiet),
        Command::Bench {
            suite: BenchCommand::Meshes(args),
        } => bench_meshes(&args, cli.quiet),
        Command::Bench {
            suite: BenchCommand::Plot(args),
        } => bench_plot(&args),
        Command::Profile(args) => profile(&args, cli.quiet),
        Command::Accuracy(args) => accuracy(&args, cli.quiet),
        Command::Check {
            scene,
            overrides,
            cutoff,
        } => check(&scene, &overrides.get(), cutoff),
        Command::Scene {
            action: SceneCommand::Generate(args),
        } => generate_scene(&args),
        Command::Scene {
            action: SceneCommand::Export(args),
        } => export_scene(&args),
        Command::View(args) => view(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => failure(&error),
    }
}

/// How long past its `--timeout` a command may take to stop on its own (the GPU's waits
/// and the CPU's loops notice the deadline) before the watchdog ends the process.
const TIMEOUT_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// Sets the process's deadline `limit` from now, which every GPU context made from then on
/// and the CPU's loops obey; and a watchdog for work that does not look at it (a BVH
/// build, say), which ends the process with exit 1 once the grace period is over too.
fn start_the_clock(limit: std::time::Duration) {
    let deadline = paprsek::deadline::Deadline::after(limit);
    paprsek::deadline::set_for_process(deadline);
    let _ = std::thread::Builder::new()
        .name("timeout watchdog".into())
        .spawn(move || {
            let end = deadline.at() + TIMEOUT_GRACE;
            while std::time::Instant::now() < end {
                std::thread::sleep(end.saturating_duration_since(std::time::Instant::now()));
            }
            paprsek::image::forbid_writes();
            eprintln!(
                "error: {} (the work in progress did not stop by itself within {} s of the \
                 limit, so the process was ended)",
                paprsek::Error::past(&deadline, "working"),
                TIMEOUT_GRACE.as_secs()
            );
            std::process::exit(1);
        });
}

/// `n` with the noun in the number it needs: "1 launch", "31 launches".
fn count(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `paprsek view`: the window, until it is closed.
fn view(args: ViewArgs) -> Result<()> {
    args.schedule.check()?;
    paprsek::view::run(paprsek::view::ViewOptions {
        scene: args.scene,
        context: paprsek::gpu::context_options(args.device),
        schedule: args.schedule.name().to_owned(),
        precision: args.sampling.precision(),
        accel: args.accel.get(),
        samples: args.sampling.spp,
        depth: args.depth,
        width: args.width,
        height: args.height,
        frames: args.frames,
        screenshot: args.screenshot,
        verbose: args.verbose,
    })
}

/// Prints the error; exit code 2 for bad input, 1 for a failure while running.
fn failure(error: &Error) -> ExitCode {
    eprintln!("error: {error}");
    ExitCode::from(if error.is_bad_input() { 2 } else { 1 })
}

/// Reads a scene and prints its warnings.
/// How messages name a scene argument: `<stdin>` for `-`.
fn scene_label(path: &Path) -> String {
    if path == Path::new("-") {
        "<stdin>".to_owned()
    } else {
        path.display().to_string()
    }
}

/// Reads a scene (`-`: standard input, named `<stdin>` in messages) and prints its
/// warnings.
fn load(path: &Path) -> Result<paprsek::Scene> {
    let parsed = if path == Path::new("-") {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text).map_err(|source| {
            Error::Read {
                path: PathBuf::from("<stdin>"),
                source,
            }
        })?;
        // A mesh's OBJ is then found relative to the current folder.
        let mut parsed = scene::parse_str(&text, "<stdin>")?;
        scene::resolve_meshes(&mut parsed, Path::new(""))?;
        parsed
    } else {
        scene::parse_file(path)?
    };
    for warning in &parsed.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(parsed.scene)
}

/// A progress bar on stderr with the time left, counting `unit`s; drawn only on a terminal
/// and never with `--quiet`.
fn progress_bar(len: u64, unit: &str, quiet: bool) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} gone, {{eta}} left {{msg}}"
        ))
        .expect("a valid template"),
    );
    bar
}

fn render(args: &RenderArgs, quiet: bool) -> Result<()> {
    let output = match &args.output {
        Some(path) => path.clone(),
        None => default_output(&args.scene),
    };
    // `-o -`: a PNG on standard output, and the messages on stderr so that they stay out
    // of the image.
    let to_stdout = output == Path::new("-");
    let say = |text: String| {
        if to_stdout {
            eprintln!("{text}");
        } else {
            println!("{text}");
        }
    };
    // Refuse an unknown output format or schedule, or an output that cannot be written,
    // before spending time on the render.
    if !to_stdout {
        paprsek::image::ImageFormat::from_path(&output)?;
        check_output_path(&output)?;
    }
    args.schedule.check()?;
    if args.backend == Backend::Cpu
        && (args.device.is_some()
            || args.schedule.given.is_some()
            || args.sampling.precision.is_some())
    {
        return Err(Error::Invalid(
            "--device, --schedule and --precision choose how the GPU renders; they do not \
             apply to --backend cpu (always f64)"
                .into(),
        ));
    }
    let scene = load(&args.scene)?;
    let settings = scene.settings_with(&args.overrides.get())?;
    let numerics = args.numerics.get();
    let cutoff = args.numerics.cutoff()?;
    say(Features::of(&scene, &settings, cutoff).summary());
    let lights = scene.lights.len() as u64;
    // What renders goes out before the work, so that a long render is not silent.
    let image = match args.backend {
        Backend::Cpu => {
            say(format!(
                "backend: cpu (f64 reference, {} threads)",
                rayon::current_num_threads()
            ));
            let start = Instant::now();
            let bar = progress_bar(u64::from(settings.height), "rows", quiet);
            let reference = paprsek::trace::CpuReference {
                numerics,
                cutoff,
                samples: args.sampling.spp,
                accel: args.accel.get(),
            };
            let (image, rays, bvh) =
                paprsek::trace::render_reporting(&scene, &settings, reference, &|| bar.inc(1));
            bar.finish_and_clear();
            paprsek::error::check_deadline("rendering on the CPU")?;
            say(paprsek::bvh::describe(bvh.as_ref()));
            say(format!(
                "render time {:.3} s",
                start.elapsed().as_secs_f64()
            ));
            print_rays(&rays, &settings, lights, &say);
            image
        }
        Backend::Vulkan => {
            let options = paprsek::gpu::context_options(args.device.clone());
            let renderer = GpuRenderer::new(&options)?
                .with_schedule(args.schedule.name())?
                .with_numerics(numerics)
                .with_cutoff(cutoff)
                .with_precision(args.sampling.precision())
                .with_samples(args.sampling.spp)
                .with_accel(args.accel.get());
            let mut renderer = args.tiles.apply(renderer);
            let prepared = renderer.prepare(&scene)?;
            let chosen = renderer.schedule_for(&prepared, &settings)?.name();
            let d = renderer.device();
            say(format!(
                "backend: vulkan, {} schedule{}, {}; device {} ({}), driver {} {}",
                chosen,
                if args.schedule.name() == "auto" {
                    " (auto)"
                } else {
                    ""
                },
                args.sampling.precision(),
                d.name,
                d.kind,
                d.driver_name,
                d.driver_info
            ));
            let bar = progress_bar(0, "launches", quiet);
            let (image, profile) = renderer.render_prepared_with_progress(
                &prepared,
                &settings,
                &mut |done, all| {
                    bar.set_length(all);
                    bar.set_position(done);
                },
            )?;
            bar.finish_and_clear();
            say(paprsek::bvh::describe(prepared.bvh.as_ref()));
            print_gpu_frame(&profile, &say);
            if profile.ray_counting {
                print_rays(&profile.rays, &settings, lights, &say);
            }
            image
        }
    };
    if to_stdout {
        image.write_png_to_stdout()?;
    } else {
        image.save(&output)?;
    }
    say(format!(
        "{}: {}x{}, depth {}, {}",
        scene_label(&args.scene),
        settings.width,
        settings.height,
        settings.depth,
        count(
            u64::from(args.sampling.spp),
            "sample per pixel",
            "samples per pixel"
        )
    ));
    say(format!(
        "wrote {}",
        if to_stdout {
            "a PNG to standard output".to_owned()
        } else {
            output.display().to_string()
        }
    ));
    Ok(())
}

/// The rays traced, by kind and by level, and what they saved against the full tree.
fn print_rays(
    rays: &paprsek::render::RayStats,
    settings: &RenderSettings,
    lights: u64,
    say: &dyn Fn(String),
) {
    let t = rays.total();
    let full =
        paprsek::render::full_tree_rays(settings.pixel_count() as u64, settings.depth, lights);
    say(format!(
        "rays: {} ({} primary, {} shadow, {} reflected, {} refracted); {:.2}% of the full \
         tree's {} saved",
        human(t.total() as f64),
        human(t.primary as f64),
        human(t.shadow as f64),
        human(t.reflected as f64),
        human(t.refracted as f64),
        100.0 * (1.0 - t.total() as f64 / full),
        human(full)
    ));
    for line in paprsek::profile::level_lines(&paprsek::profile::rays_by_level(rays)) {
        say(format!("  {line}"));
    }
}

fn print_gpu_frame(profile: &FrameProfile, say: &dyn Fn(String)) {
    if let Some(asked) = profile.instead_of {
        say(format!(
            "the driver cut the {asked} schedule's loops short (its cap on loop turns); \
             rendered again with the {}",
            profile.schedule
        ));
    }
    if profile.regrown > 0 {
        say(format!(
            "the {} queues overflowed; rendered again {} with {} rays per pixel per queue",
            profile.schedule,
            count(u64::from(profile.regrown), "time", "times"),
            profile.plan.queue_rays_per_pixel
        ));
    }
    if profile.plan.tiles > 1 {
        say(format!(
            "{} of {} pixels ({:.1} MiB of buffers each)",
            count(profile.plan.tiles, "tile", "tiles"),
            profile.plan.tile_pixels,
            profile.plan.tile_bytes() as f64 / (1024.0 * 1024.0)
        ));
    }
    match profile.frame_ms {
        Some(frame) => {
            say(format!("frame time {frame:.3} ms (first kernel to frame buffer on the host, GPU timestamps)"));
            let shares: Vec<String> = profile
                .kernel_totals()
                .into_iter()
                .map(|(name, total, launches)| {
                    format!(
                        "{name} {:.1}% ({})",
                        100.0 * total / frame,
                        count(launches as u64, "launch", "launches")
                    )
                })
                .collect();
            say(format!("kernels: {}", shares.join(", ")));
        }
        None => say("frame time unavailable: this device's queue has no timestamps".into()),
    }
}

fn profile(args: &ProfileArgs, quiet: bool) -> Result<()> {
    args.schedule.check()?;
    for path in args.json.iter().chain(&args.trace) {
        check_output_path(path)?;
    }
    let scene = load(&args.scene)?;
    let settings = scene.settings_with(&args.overrides.get())?;
    let renderer = GpuRenderer::new(&paprsek::gpu::context_options(args.device.clone()))?
        .with_schedule(args.schedule.name())?
        .with_numerics(args.numerics.get())
        .with_cutoff(args.numerics.cutoff()?)
        .with_precision(args.sampling.precision())
        .with_samples(args.sampling.spp)
        .with_accel(args.accel.get())
        .with_ray_counting(!args.no_ray_counts);
    let mut renderer = args.tiles.apply(renderer);
    // One upload; every frame, warm-up included, renders the same prepared scene.
    let prepared = renderer.prepare(&scene)?;
    let bar = progress_bar(u64::from(args.warmup + args.repeat), "frames", quiet);
    for _ in 0..args.warmup {
        renderer.render_prepared(&prepared, &settings)?;
        bar.inc(1);
    }
    let mut frames = Vec::new();
    for _ in 0..args.repeat {
        frames.push(renderer.render_prepared(&prepared, &settings)?.1);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let label = scene_label(&args.scene);
    let report = paprsek::profile::aggregate(
        &label,
        &settings,
        &frames,
        args.warmup as usize,
        prepared.upload_ms,
    );
    print!("{}", report.table());
    if let Some(path) = &args.json {
        write_text(path, &report.to_json())?;
    }
    if let Some(path) = &args.trace {
        let last = frames.last().expect("--repeat is at least 1");
        write_text(path, &paprsek::profile::chrome_trace(last))?;
    }
    Ok(())
}

fn accuracy(args: &AccuracyArgs, quiet: bool) -> Result<()> {
    use paprsek::accuracy::{self, report, Progress, SceneRun};
    check_output_folder(&args.output)?;
    // Every scene is read and sized before any work, so a bad one costs nothing.
    let mut jobs = Vec::new();
    for path in &args.scenes {
        let scene = load(path)?;
        let file = scene.settings();
        let width = args.width.unwrap_or(if args.quick {
            96.min(file.width)
        } else {
            file.width
        });
        let height = args.height.unwrap_or_else(|| {
            ((u64::from(width) * u64::from(file.height) + u64::from(file.width) / 2)
                / u64::from(file.width))
            .max(1) as u32
        });
        RenderSettings {
            width,
            height,
            depth: file.depth,
        }
        .check()?;
        let stem = path
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        jobs.push((scene_label(path), stem, scene, width, height));
    }
    let cache = if args.no_cache {
        None
    } else {
        Some(
            args.cache
                .clone()
                .unwrap_or_else(accuracy::default_cache_dir),
        )
    };
    if args.references_only {
        let convergence = accuracy::Convergence::of_run(args.quick);
        for (_, stem, scene, width, height) in &jobs {
            let bar = progress_bar(0, "steps", quiet);
            let reference = accuracy::converged_reference(
                scene,
                *width,
                *height,
                convergence,
                cache.as_deref(),
                &mut |what| bar.set_message(format!("{stem}: {what}")),
            )?;
            bar.finish_and_clear();
            println!("{stem}: {}", reference.info.explain());
        }
        return Ok(());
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
        report::SUMMARY_HEADER
    );
    for (label, stem, scene, width, height) in &jobs {
        let run = SceneRun {
            width: *width,
            height: *height,
            quick: args.quick,
            repeat: args.repeat.unwrap_or(if args.quick { 1 } else { 3 }),
            cache: cache.clone(),
        };
        let bar = progress_bar(0, "settings", quiet);
        bar.set_message(format!("{stem}: reference"));
        let result = accuracy::measure_scene(&mut gpu, scene, label, &run, &mut |p| match p {
            Progress::Reference(what) => bar.set_message(format!("{stem}: {what}")),
            Progress::ReferenceReady(info) => {
                bar.suspend(|| println!("{stem}: {}", info.explain()));
            }
            Progress::Setting { done, all, label } => {
                bar.set_length(all as u64);
                bar.set_position(done as u64);
                bar.set_message(format!("{stem}: {label}"));
            }
        })?;
        bar.finish_and_clear();
        let dir = args.output.join(stem);
        let written = accuracy::write_outputs(&dir, &result)?;
        for line in result.answer_lines() {
            println!("{stem}: {line}");
        }
        let failed = result
            .rows
            .iter()
            .filter(|r| r.measured().is_none())
            .count();
        if failed > 0 {
            println!("{stem}: {failed} setting(s) failed; the table says why");
        }
        for path in written {
            println!("wrote {}", path.display());
        }
        summary.push_str(&result.summary_row());
        summary.push('\n');
    }
    let path = args.output.join("summary.md");
    write_text(&path, &summary)?;
    Ok(())
}

/// Checks, before the work, that the files of a run can be written into `dir`: an existing
/// folder that takes new files, or a folder that can be made.
fn check_output_folder(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        check_output_path(&dir.join("results.md"))
    } else {
        check_output_path(dir)
    }
}

/// Writes `text` to `path` whole or not at all, and says so.
fn write_text(path: &Path, text: &str) -> Result<()> {
    paprsek::image::write_atomically(path, |out| {
        out.write_all(text.as_bytes()).map_err(|e| e.to_string())
    })?;
    println!("wrote {}", path.display());
    Ok(())
}

/// `paprsek compare`: 0 within the threshold, 1 over it (the images differ), 2 when they
/// could not be compared or the difference image could not be written, so that CI tells
/// a regression from a broken artifact path.
fn compare(args: &CompareArgs) -> ExitCode {
    match compare_images(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::from(2)
        }
    }
}

fn compare_images(args: &CompareArgs) -> Result<bool> {
    use paprsek::compare::{compare, difference_image, flip_image, Metric};
    use paprsek::image::{Image, ImageFormat};
    let metric = Metric::from_name(&args.metric).ok_or_else(|| {
        let names: Vec<_> = Metric::ALL.iter().map(|m| m.name()).collect();
        Error::Invalid(format!(
            "unknown metric `{}`; the metrics are {}",
            args.metric,
            names.join(", ")
        ))
    })?;
    let threshold = args.threshold.unwrap_or(metric.default_threshold());
    metric.check_threshold(threshold)?;
    if let Some(diff) = &args.diff {
        ImageFormat::from_path(diff)?;
        paprsek::image::check_output_path(diff)?;
    }
    let (reference, reference_kind) = Image::load_described(&args.reference)?;
    let (test, test_kind) = Image::load_described(&args.test)?;
    let c = compare(&reference, &test, args.tolerance)?;
    let describe = |path: &Path, image: &Image, kind: &str| {
        format!(
            "{} ({}x{}, {kind})",
            path.display(),
            image.width,
            image.height
        )
    };
    println!(
        "reference: {}",
        describe(&args.reference, &reference, &reference_kind)
    );
    println!("test:      {}", describe(&args.test, &test, &test_kind));
    println!(
        "FLIP mean {:.5}; percentiles 50th {:.5}, 90th {:.5}, 99th {:.5}",
        c.flip_mean, c.flip_p50, c.flip_p90, c.flip_p99
    );
    println!(
        "RMSE {:.6}; PSNR {:.2} dB; largest difference {:.5} ({}/255)",
        c.rmse, c.psnr, c.max_difference, c.max_difference_8bit
    );
    println!(
        "pixels over {}/255 in some channel: {} of {} ({:.4}%)",
        c.tolerance,
        c.over_tolerance(),
        c.pixels,
        100.0 * c.over_tolerance() as f64 / c.pixels.max(1) as f64
    );
    if c.non_finite != (0, 0) {
        println!(
            "NaN or Inf values: {} in the reference, {} in the test image (always a failure)",
            c.non_finite.0, c.non_finite.1
        );
    }
    if let Some(path) = &args.diff {
        let image = match args.diff_kind {
            DiffKind::Flip => flip_image(&c, reference.width, reference.height),
            DiffKind::Abs => difference_image(&reference, &test, 8.0),
        };
        image.save(path)?;
        println!("wrote {}", path.display());
    }
    let pass = c.passes(metric, threshold);
    let relation = if metric.higher_is_better() {
        ">="
    } else {
        "<="
    };
    println!(
        "{}: {} {:.6} (threshold {relation} {})",
        if pass { "pass" } else { "FAIL" },
        metric.name(),
        c.value(metric),
        threshold
    );
    Ok(pass)
}

fn bench_thesis(args: &BenchArgs, quiet: bool) -> Result<()> {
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
    let bar = progress_bar(bench::point_count(&config) as u64, "points", quiet);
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
        eprintln!("warning: {w}");
    }
    println!("{} points measured on {}", measurements.len(), device.name);
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn bench_meshes(args: &MeshBenchArgs, quiet: bool) -> Result<()> {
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
    let bar = progress_bar(0, "steps", quiet);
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
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn bench_plot(args: &PlotArgs) -> Result<()> {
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
    let (written, warnings) = paprsek::bench::write_figures(&dir, &measurements)?;
    for path in &written {
        println!("wrote {}", path.display());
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

fn devices() -> Result<()> {
    for d in paprsek::vk::list_devices()? {
        println!("{}: {} ({})", d.index, d.name, d.kind);
        println!(
            "   driver {} {} (version {:#x}), Vulkan {}",
            d.driver_name,
            d.driver_info,
            d.driver_version,
            d.api_string()
        );
        if d.has_timestamps() {
            println!(
                "   timestamps: {} valid bits, period {} ns",
                d.timestamp_valid_bits, d.timestamp_period
            );
        } else {
            println!("   timestamps: not supported on the compute queue");
        }
        println!(
            "   float64: {}; maxStorageBufferRange {} bytes",
            if d.features.float64 { "yes" } else { "no" },
            d.max_storage_buffer_range
        );
        println!(
            "   subgroups: {} invocations; arithmetic and ballot in compute: {}",
            d.subgroup_size,
            if d.subgroup_arithmetic { "yes" } else { "no" }
        );
        for (i, (size, local)) in d.heaps.iter().enumerate() {
            println!(
                "   heap {i}: {:.1} MiB{}",
                *size as f64 / (1024.0 * 1024.0),
                if *local { ", device-local" } else { "" }
            );
        }
        println!(
            "   memory budget: {}",
            match d.memory_budget {
                Some(bytes) => format!(
                    "{:.1} MiB free in the largest device-local heap (VK_EXT_memory_budget)",
                    bytes as f64 / (1024.0 * 1024.0)
                ),
                None => "not reported; tiles are planned from the heap size".into(),
            }
        );
    }
    Ok(())
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = match scene.file_stem() {
        Some(stem) if scene != Path::new("-") => stem,
        _ => "render".as_ref(),
    };
    let mut name = PathBuf::from(stem);
    name.set_extension("png");
    name
}

fn check(path: &Path, overrides: &Overrides, cutoff: f32) -> Result<()> {
    paprsek::scene::check_cutoff(cutoff)?;
    let scene = load(path)?;
    let settings = scene.settings_with(overrides)?;
    println!("{}: a valid scene file, version 1.0", scene_label(path));
    println!(
        "objects: {} ({} spheres, {} triangles); lights: {}; materials: {}",
        scene.object_count(),
        scene.spheres.len(),
        scene.triangles.len(),
        scene.lights.len(),
        scene.materials.len()
    );
    if !scene.meshes.is_empty() {
        println!(
            "meshes: {}, {} triangles from their OBJ files ({} of the file's own)",
            scene.meshes.len(),
            scene.mesh_triangle_count(),
            scene.file_triangles().len()
        );
    }
    let source = if scene.screen.is_some() {
        "the Screen block"
    } else {
        "no Screen block: defaults"
    };
    let Screen {
        width,
        height,
        depth,
    } = scene.screen();
    println!("file asks for {width}x{height}, depth {depth} ({source})");
    print_render_plan(&scene, &settings, cutoff);
    Ok(())
}

fn print_render_plan(scene: &paprsek::Scene, settings: &RenderSettings, cutoff: f32) {
    println!(
        "rendering at {}x{}, depth {}",
        settings.width, settings.height, settings.depth
    );
    match scene.bounds() {
        Some((lo, hi)) => println!(
            "bounds: ({}, {}, {}) to ({}, {}, {})",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        ),
        None => println!("bounds: none (no objects)"),
    }
    let features = Features::of(scene, settings, cutoff);
    println!("{}", features.summary());
    let preferred = paprsek::vk::list_devices().ok().and_then(|devices| {
        devices
            .into_iter()
            .reduce(|a, b| if b.preferred_over(&a) { b } else { a })
    });
    if let Some(d) = &preferred {
        let frame = paprsek::gpu::FrameSpec {
            settings: *settings,
            features,
            lights: scene.lights.len() as u32,
            objects: scene.object_count() as u32,
            precision: paprsek::gpu::Precision::F32,
            samples: 1,
            accel: paprsek::bvh::Accel::Bvh,
            bvh_nodes: 0,
        };
        // The device's cap on loop turns is measured only when it is opened: a CPU
        // driver's is named, not assumed.
        println!(
            "schedule: auto picks the {} on {}{} (docs/gpu.md gives the rule)",
            paprsek::gpu::pick(&frame, d.subgroup_arithmetic, None),
            d.name,
            if d.kind == "CPU" {
                ", or the wavefront where the driver's cap on loop turns is below the \
                 megakernel's bound"
            } else {
                ""
            }
        );
    }
    let depth = u64::from(settings.depth);
    let bytes = thesis_stack_bytes(settings);
    println!(
        "thesis GPU stacks: {} hit nodes x 56 B + {} colour entries x 16 B per pixel = {} B; {:.1} MiB in all",
        depth + 1,
        2 * depth + 1,
        (depth + 1) * 56 + (2 * depth + 1) * 16,
        bytes as f64 / (1024.0 * 1024.0)
    );
    println!(
        "thesis ray tree: {} segments per pixel (full binary tree of depth {})",
        (2u128 << settings.depth) - 1,
        settings.depth
    );
    if features.effective_depth > paprsek::gpu::thesis::MAX_THESIS_DEPTH {
        println!(
            "note: the thesis schedule traces depths up to {}; the megakernel and wavefront \
             schedules (and auto) go to 64",
            paprsek::gpu::thesis::MAX_THESIS_DEPTH
        );
    }
    print_frame_cost(scene, settings, cutoff, preferred.as_ref());
}

/// Millions, thousands or units, for counts a person reads.
fn human(n: f64) -> String {
    if n >= 1e12 {
        format!("{n:.3e}")
    } else if n >= 1e9 {
        format!("{:.2} G", n / 1e9)
    } else if n >= 1e6 {
        format!("{:.2} M", n / 1e6)
    } else if n >= 1e3 {
        format!("{:.1} k", n / 1e3)
    } else {
        format!("{n:.0}")
    }
}

/// What a frame will cost: the CPU reference's time from a sample rendered now, the rays,
/// and the thesis schedule's launches, memory and tiles on this machine's preferred device.
fn print_frame_cost(
    scene: &paprsek::Scene,
    settings: &RenderSettings,
    cutoff: f32,
    preferred: Option<&paprsek::vk::DeviceInfo>,
) {
    use paprsek::gpu::layout::Binding;
    use paprsek::gpu::thesis::{bytes_per_pixel, launches_per_tile, plan_tiles, MAX_THESIS_DEPTH};
    let reference = paprsek::trace::CpuReference {
        cutoff,
        ..Default::default()
    };
    let e = paprsek::trace::estimate(scene, settings, reference);
    let r = e.rays;
    println!(
        "cost, CPU reference: about {:.2} s on {} threads here (a {}x{} sample of this frame \
         took {:.1} ms); {} rays ({} primary, {} shadow, {} reflected, {} refracted)",
        e.seconds,
        rayon::current_num_threads(),
        e.sample.width,
        e.sample.height,
        e.sample_seconds * 1e3,
        human(r.total() as f64),
        human(r.primary as f64),
        human(r.shadow as f64),
        human(r.reflected as f64),
        human(r.refracted as f64)
    );
    if settings.depth > MAX_THESIS_DEPTH {
        return;
    }
    let pixels = settings.pixel_count() as u64;
    let per_pixel: u64 = bytes_per_pixel(settings.depth, paprsek::gpu::Precision::F32)
        .iter()
        .map(|(_, b)| b)
        .sum();
    let segments = ((2u128 << settings.depth) - 1) as f64 * pixels as f64;
    println!(
        "cost, thesis schedule: {} kernel launches per tile; {per_pixel} B of stacks and frame \
         buffer per pixel, {:.1} MiB in all; it traces every segment of the full tree, {} \
         segments and up to {} shadow rays ({}x the CPU reference's {} rays)",
        launches_per_tile(settings.depth),
        (pixels * per_pixel) as f64 / (1024.0 * 1024.0),
        human(segments),
        human(segments * scene.lights.len() as f64),
        format_args!(
            "{:.1}",
            (segments * (1 + scene.lights.len()) as f64) / (r.total().max(1) as f64)
        ),
        human(r.total() as f64)
    );
    match preferred.map(|d| {
        (
            plan_tiles(
                d,
                pixels,
                settings.depth,
                paprsek::gpu::Precision::F32,
                None,
            ),
            d,
        )
    }) {
        Some((Ok(plan), d)) => println!(
            "on {} ({}): {} of {} pixels, {} launches; hit stack {:.1} MiB per tile",
            d.name,
            d.kind,
            count(plan.tiles, "tile", "tiles"),
            plan.tile_pixels,
            plan.launches,
            plan.bytes(Binding::HitStack) as f64 / (1024.0 * 1024.0)
        ),
        Some((Err(e), d)) => println!("on {}: {e}", d.name),
        None => println!("no Vulkan device here to plan the tiles on"),
    }
}

fn export_scene(args: &ExportArgs) -> Result<()> {
    debug_assert!(args.pov, "clap requires --pov");
    paprsek::scene::check_cutoff(args.cutoff)?;
    if let Some(path) = &args.output {
        check_output_path(path)?;
    }
    let scene = load(&args.scene)?;
    let settings = scene.settings_with(&args.overrides.get())?;
    let text = scene::write_pov(&scene, settings.depth, args.cutoff);
    match &args.output {
        Some(path) => write_text(path, &text)?,
        None => print!("{text}"),
    }
    Ok(())
}

fn generate_scene(args: &GenerateArgs) -> Result<()> {
    if let Some(path) = &args.output {
        check_output_path(path)?;
    }
    let options = GenerateOptions {
        objects: args.objects,
        lights: args.lights,
        spheres_only: args.spheres_only,
        settings: RenderSettings {
            width: args.width,
            height: args.height,
            depth: args.depth,
        },
        seed: args.seed,
    };
    if let (Some(shape), Some(path)) = (args.mesh, &args.output) {
        use paprsek::scene::procedural::{generate_mesh, mesh_scene, MeshShape};
        let shape = match shape {
            MeshShapeArg::Terrain => MeshShape::Terrain,
            MeshShapeArg::Sphere => MeshShape::Sphere,
        };
        let mesh = generate_mesh(shape, args.triangles)?;
        let obj_path = path.with_extension("obj");
        let obj_name = obj_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let scene = mesh_scene(shape, &mesh, &obj_name, &options.settings)?;
        let comment = format!(
            "paprsek scene generate --mesh {} --triangles {}: {} triangles",
            shape.name(),
            args.triangles,
            mesh.faces.len()
        );
        // The OBJ first: a scene is never written without the file it names.
        write_text(&obj_path, &mesh.to_obj(&comment))?;
        return write_text(path, &scene::write_scene(&scene));
    }
    let text = scene::write_scene(&generate(&options)?);
    match &args.output {
        Some(path) => write_text(path, &text)?,
        None => print!("{text}"),
    }
    Ok(())
}
