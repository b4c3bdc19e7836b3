//! What a schedule is: the way a frame's rays are organised into kernel launches. A
//! schedule names its kernels, plans a frame's memory (tiles and the buffers it needs),
//! and records its dispatches into a [`FrameRecording`]; the engine does the rest
//! (pipelines, scene and frame buffers, timestamps, ray counters, submission, readback).
//! Nothing outside a schedule's module knows its kernel names.

use super::engine::FrameRecording;
use super::layout::Binding;
use super::thesis::ThesisSchedule;
use crate::scene::RenderSettings;
use crate::vk::DeviceInfo;
use crate::{Error, Result};

/// A frame-owned buffer the schedule needs, bound at `binding`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PlannedBuffer {
    pub binding: Binding,
    pub bytes: u64,
}

/// How a frame is cut into tiles and what memory each tile uses; frames with equal plans
/// reuse the same buffers.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FramePlan {
    /// Pixels per tile (the last tile may have fewer), in row-major order.
    pub tile_pixels: u64,
    pub tiles: u64,
    /// The per-tile buffers (stacks, queues, the tile's frame buffer).
    pub buffers: Vec<PlannedBuffer>,
    /// Kernel launches the whole frame records (sizes its timestamp pool).
    pub launches: u64,
}

impl FramePlan {
    /// Bytes planned for `binding` (0 when the schedule does not use it).
    pub fn bytes(&self, binding: Binding) -> u64 {
        self.buffers
            .iter()
            .filter(|b| b.binding == binding)
            .map(|b| b.bytes)
            .sum()
    }

    /// Bytes of every per-tile buffer together.
    pub fn tile_bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.bytes).sum()
    }
}

/// A way to organise a frame's work into kernel launches.
pub trait Schedule {
    /// The name `--schedule` takes.
    fn name(&self) -> &'static str;

    /// The folder under `glsl/` that holds its kernels.
    fn kernel_folder(&self) -> &'static str;

    /// Its kernels (file names in `kernel_folder`), in the order reports list them.
    fn kernels(&self) -> &'static [&'static str];

    /// The kernel with one invocation per ray the schedule may trace: its invocations
    /// against the rays traced say how much of the launched work was useful.
    fn ray_kernel(&self) -> &'static str;

    /// The memory plan of a frame at `settings` on `device`, within `budget` bytes of
    /// per-tile buffers (default: the schedule's own share of device memory); an error
    /// when the settings are beyond what the schedule can do.
    fn plan(
        &self,
        device: &DeviceInfo,
        settings: &RenderSettings,
        budget: Option<u64>,
    ) -> Result<FramePlan>;

    /// Records the frame's work: every tile's dispatches and barriers, and the copy of
    /// each tile's pixels into the frame's readback buffer.
    fn record(
        &self,
        frame: &mut FrameRecording<'_>,
        settings: &RenderSettings,
        plan: &FramePlan,
    ) -> Result<()>;
}

/// The names `--schedule` accepts.
pub const SCHEDULES: [&str; 1] = ["thesis"];

/// The schedule called `name`.
pub fn schedule(name: &str) -> Result<Box<dyn Schedule>> {
    match name {
        "thesis" => Ok(Box::new(ThesisSchedule)),
        _ => Err(Error::Invalid(format!(
            "unknown schedule `{name}`; the schedules are {}",
            SCHEDULES.join(", ")
        ))),
    }
}
