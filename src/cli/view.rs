//! `paprsek view`: a scene in a window.

use std::path::PathBuf;

use clap::Args;

use paprsek::Result;

use super::options::*;

#[derive(Args)]
pub(crate) struct ViewArgs {
    /// The scene file; it is watched, and read again whenever it is saved.
    pub(crate) scene: PathBuf,
    /// Vulkan device: an index from `paprsek devices` or part of its name.
    #[arg(long)]
    pub(crate) device: Option<String>,
    #[command(flatten)]
    pub(crate) schedule: ScheduleArg,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
    #[command(flatten)]
    pub(crate) sampling: SamplingArgs,
    /// The window's first inner width in pixels (default: the Screen block's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) width: Option<u32>,
    /// The window's first inner height in pixels (default: the Screen block's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, u64::from(paprsek::scene::MAX_SIDE)))]
    pub(crate) height: Option<u32>,
    /// Ray-tracing depth (default: the Screen block's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(0, u64::from(paprsek::scene::MAX_DEPTH)))]
    pub(crate) depth: Option<u32>,
    /// Render frame after frame, and end after this many are presented (for tests and
    /// timing; without it a frame is rendered only when something changes).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>(1, u64::MAX))]
    pub(crate) frames: Option<u64>,
    /// When the view ends, write the last frame presented, as read back from the window's
    /// swapchain image (.png, .exr or .pfm).
    #[arg(long)]
    pub(crate) screenshot: Option<PathBuf>,
}

/// `paprsek view`: the window, until it is closed.
pub(crate) fn view(args: ViewArgs) -> Result<()> {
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
        // -v, the global flag: a line on stderr per presented frame.
        verbose: super::say::verbosity() == super::say::Verbosity::Verbose,
    })
}
