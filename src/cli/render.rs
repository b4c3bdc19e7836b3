//! `paprsek render`: a scene to an image, on the GPU or the CPU reference.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};

use paprsek::gpu::{FrameProfile, GpuRenderer};
use paprsek::image::check_output_path;
use paprsek::scene::{Features, RenderSettings};
use paprsek::{Error, Result};

use super::options::*;
use super::output::*;
use super::say::{detail, note};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Backend {
    /// The f64 CPU reference tracer.
    Cpu,
    /// The GPU renderer on Vulkan compute.
    Vulkan,
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// The scene file (- reads it from standard input).
    pub(crate) scene: PathBuf,
    /// Output image (.png, .exr or .pfm; - writes a PNG to standard output). Default: the
    /// scene's name with .png, in the current folder.
    #[arg(short, long)]
    pub(crate) output: Option<PathBuf>,
    /// Which renderer to use.
    #[arg(long, value_enum, default_value_t = Backend::Vulkan)]
    pub(crate) backend: Backend,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    #[command(flatten)]
    pub(crate) schedule: ScheduleArg,
    #[command(flatten)]
    pub(crate) numerics: NumericsArgs,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
    #[command(flatten)]
    pub(crate) sampling: SamplingArgs,
    #[command(flatten)]
    pub(crate) overrides: OverrideArgs,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
    #[command(flatten)]
    pub(crate) tiles: TileBudgetArg,
}

/// Renders and writes the image. Everything it says is a message, on stderr (`say`): with
/// `-o -` stdout holds the PNG alone.
pub(crate) fn render(args: &RenderArgs) -> Result<()> {
    let output = match &args.output {
        Some(path) => path.clone(),
        None => default_output(&args.scene),
    };
    let to_stdout = is_stdout(&output);
    check_before_rendering(args, &output, to_stdout)?;
    let scene = args.overrides.load(&args.scene)?;
    let settings = scene.settings_with(&args.overrides.get())?;
    let cutoff = args.numerics.cutoff()?;
    detail(Features::of(&scene, &settings, cutoff).summary());
    // What renders goes out before the work, so that a long render is not silent.
    let image = match args.backend {
        Backend::Cpu => Picture::Float(render_on_cpu(args, &scene, &settings)?),
        Backend::Vulkan => {
            let png = to_stdout
                || paprsek::image::ImageFormat::from_path(&output)?
                    == paprsek::image::ImageFormat::Png;
            render_on_gpu(args, &scene, &settings, png)?
        }
    };
    if to_stdout {
        image.write_png_to_stdout()?;
    } else {
        image.save(&output)?;
    }
    note(format!(
        "{}: {}x{}, depth {}, {}; wrote {}",
        scene_label(&args.scene),
        settings.width,
        settings.height,
        settings.depth,
        count(
            u64::from(args.sampling.spp),
            "sample per pixel",
            "samples per pixel"
        ),
        if to_stdout {
            "a PNG to standard output".to_owned()
        } else {
            output.display().to_string()
        }
    ));
    Ok(())
}

/// A rendered picture: float, or already quantized for a PNG (on the GPU).
enum Picture {
    Float(paprsek::Image),
    Rgb8(paprsek::image::Rgb8Image),
}

impl Picture {
    fn save(&self, path: &Path) -> Result<()> {
        match self {
            Picture::Float(image) => image.save(path),
            Picture::Rgb8(image) => image.save(path),
        }
    }

    fn write_png_to_stdout(&self) -> Result<()> {
        match self {
            Picture::Float(image) => image.write_png_to_stdout(),
            Picture::Rgb8(image) => image.write_png_to_stdout(),
        }
    }
}

/// Refuses an unknown output format or schedule, an output that cannot be written, or
/// GPU options with the CPU backend, before spending time on the render.
fn check_before_rendering(args: &RenderArgs, output: &Path, to_stdout: bool) -> Result<()> {
    if !to_stdout {
        paprsek::image::ImageFormat::from_path(output)?;
        check_output_path(output)?;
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
    Ok(())
}

/// The f64 CPU reference's picture, with its time and rays said.
fn render_on_cpu(
    args: &RenderArgs,
    scene: &paprsek::Scene,
    settings: &RenderSettings,
) -> Result<paprsek::Image> {
    note(format!(
        "backend: cpu (f64 reference, {} threads)",
        rayon::current_num_threads()
    ));
    let start = Instant::now();
    let bar = progress_bar(u64::from(settings.height), "rows");
    let reference = paprsek::trace::CpuReference {
        numerics: args.numerics.get(),
        cutoff: args.numerics.cutoff()?,
        samples: args.sampling.spp,
        accel: args.accel.get(),
    };
    let (image, rays, bvh) =
        paprsek::trace::render_reporting(scene, settings, reference, &|| bar.inc(1));
    bar.finish_and_clear();
    paprsek::error::check_deadline("rendering on the CPU")?;
    detail(paprsek::bvh::describe(bvh.as_ref()));
    note(format!(
        "render time {:.3} s",
        start.elapsed().as_secs_f64()
    ));
    print_rays(&rays, settings, scene.lights.len() as u64);
    Ok(image)
}

/// The GPU's picture, with the device, the schedule, the frame's cost and its rays said:
/// quantized on the GPU for a PNG (`png`), float otherwise.
fn render_on_gpu(
    args: &RenderArgs,
    scene: &paprsek::Scene,
    settings: &RenderSettings,
    png: bool,
) -> Result<Picture> {
    let options = paprsek::gpu::context_options(args.device.clone());
    let renderer = GpuRenderer::new(&options)?
        .with_schedule(args.schedule.name())?
        .with_numerics(args.numerics.get())
        .with_cutoff(args.numerics.cutoff()?)
        .with_precision(args.sampling.precision())
        .with_samples(args.sampling.spp)
        .with_accel(args.accel.get());
    let mut renderer = args.tiles.apply(renderer);
    let prepared = renderer.prepare(scene)?;
    let chosen = renderer.schedule_for(&prepared, settings)?.name();
    let d = renderer.device();
    note(format!(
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
    if d.is_cpu() {
        // Measured, not assumed: docs/BENCHMARKS.md holds the runs.
        note(
            "note: this Vulkan device runs on the CPU, where `--backend cpu` (the f64 \
             reference) is about as fast or faster today: this path takes 0.9x to 1.3x its \
             time on the bench scenes at 700x700 (docs/BENCHMARKS.md)",
        );
    }
    let bar = progress_bar(0, "launches");
    no_eta_until_started(&bar, "launches");
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let mut started = false;
    let mut progress = |done, all| {
        if done > 0 && !started {
            started = true;
            with_eta(&bar, "launches");
        }
        bar.set_length(all);
        bar.set_position(done);
    };
    let (image, profile) = if png {
        let (image, profile) =
            renderer.render_rgb8_with_progress(&prepared, settings, &mut progress)?;
        (Picture::Rgb8(image), profile)
    } else {
        let (image, profile) =
            renderer.render_prepared_with_progress(&prepared, settings, &mut progress)?;
        (Picture::Float(image), profile)
    };
    bar.finish_and_clear();
    detail(paprsek::bvh::describe(prepared.bvh.as_ref()));
    print_gpu_frame(&profile);
    if profile.ray_counting {
        print_rays(&profile.rays, settings, scene.lights.len() as u64);
    }
    Ok(image)
}

/// The rays traced, by kind and by level, and what they saved against the full tree (the
/// detail, with `-v`).
pub(crate) fn print_rays(rays: &paprsek::render::RayStats, settings: &RenderSettings, lights: u64) {
    let t = rays.total();
    let full =
        paprsek::render::full_tree_rays(settings.pixel_count() as u64, settings.depth, lights);
    detail(format!(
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
        detail(format!("  {line}"));
    }
}

/// What the frame cost: a schedule rendered again is said (`note`), the tiles and the
/// kernels' shares are the detail; the frame time is said either way.
pub(crate) fn print_gpu_frame(profile: &FrameProfile) {
    if let Some(asked) = profile.instead_of {
        note(format!(
            "the driver cut the {asked} schedule's loops short (its cap on loop turns); \
             rendered again with the {}",
            profile.schedule
        ));
    }
    if profile.regrown > 0 {
        note(format!(
            "the {} queues overflowed; rendered again {} with {} rays per pixel per queue",
            profile.schedule,
            count(u64::from(profile.regrown), "time", "times"),
            profile.plan.queue_rays_per_pixel
        ));
    }
    if profile.plan.tiles > 1 {
        detail(format!(
            "{} of up to {} pixels ({:.1} MiB of buffers each)",
            count(profile.plan.tiles, "tile", "tiles"),
            profile.plan.tile_pixels,
            profile.plan.tile_bytes() as f64 / (1024.0 * 1024.0)
        ));
    }
    match profile.frame_ms {
        Some(frame) => {
            note(format!("frame time {frame:.3} ms (first kernel to frame buffer on the host, GPU timestamps)"));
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
            detail(format!("kernels: {}", shares.join(", ")));
        }
        None => note("frame time unavailable: this device's queue has no timestamps"),
    }
}
