//! `paprsek profile`: every GPU kernel's time over repeated frames.

use std::path::PathBuf;

use clap::Args;

use paprsek::gpu::GpuRenderer;
use paprsek::Result;

use super::options::*;
use super::output::*;
use super::say::{data, note};

#[derive(Args)]
pub(crate) struct ProfileArgs {
    /// The scene file (- reads it from standard input).
    pub(crate) scene: PathBuf,
    /// Measured frames; the table shows medians over them.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = whole::<u32>(1, 10_000))]
    pub(crate) repeat: u32,
    /// Frames rendered first and not measured (pipeline and cache warm-up).
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = whole::<u32>(0, 10_000))]
    pub(crate) warmup: u32,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Also write the numbers as JSON (docs/profile.md); - writes them to standard
    /// output, and the table to standard error.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Also write the last frame as a Chrome trace (Perfetto, chrome://tracing); - as
    /// --json.
    #[arg(long)]
    pub(crate) trace: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) schedule: ScheduleArg,
    #[command(flatten)]
    pub(crate) numerics: NumericsArgs,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
    #[command(flatten)]
    pub(crate) sampling: SamplingArgs,
    /// Run the kernels specialized without the ray counters (pure timing).
    #[arg(long)]
    pub(crate) no_ray_counts: bool,
    /// Frames as `render` makes them for a PNG: quantized to 8 bits on the GPU, 3 bytes a
    /// pixel read back instead of 12 floats' worth; the frame time includes the quantizing
    /// kernel.
    #[arg(long)]
    pub(crate) png: bool,
    #[command(flatten)]
    pub(crate) overrides: OverrideArgs,
    #[command(flatten)]
    pub(crate) limit: TimeoutArg,
    #[command(flatten)]
    pub(crate) tiles: TileBudgetArg,
}

pub(crate) fn profile(args: &ProfileArgs) -> Result<()> {
    args.schedule.check()?;
    let data_to_stderr = check_text_outputs(&[("--json", &args.json), ("--trace", &args.trace)])?;
    let scene = args.overrides.load(&args.scene)?;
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
    let mut frame = || match args.png {
        true => renderer.render_rgb8(&prepared, &settings).map(|(_, p)| p),
        false => renderer
            .render_prepared(&prepared, &settings)
            .map(|(_, p)| p),
    };
    let bar = progress_bar(u64::from(args.warmup + args.repeat), "frames");
    for _ in 0..args.warmup {
        frame()?;
        bar.inc(1);
    }
    let mut frames = Vec::new();
    for _ in 0..args.repeat {
        frames.push(frame()?);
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
    // The table is the data, unless the JSON or the trace takes standard output.
    if data_to_stderr {
        note(report.table().trim_end());
    } else {
        data(report.table());
    }
    if let Some(path) = &args.json {
        write_text(path, &report.to_json())?;
    }
    if let Some(path) = &args.trace {
        let last = frames.last().expect("--repeat is at least 1");
        write_text(path, &paprsek::profile::chrome_trace(last))?;
    }
    Ok(())
}
