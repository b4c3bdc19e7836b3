//! What a frame is asked for and what it gives back: the per-frame options, the profile
//! of what it cost, and a frame left in device memory.

use std::sync::Arc;

use crate::bvh::Accel;
use crate::gpu::layout::{Precision, SceneMemory};
use crate::gpu::schedule::{FramePlan, KernelShape};
use crate::render::RayStats;
use crate::scene::{Features, Numerics, DEFAULT_CUTOFF};
use crate::vk::Buffer;

/// The GPU time of one kernel launch.
#[derive(Debug, Clone, PartialEq)]
pub struct DispatchTiming {
    pub kernel: &'static str,
    pub level: u32,
    pub tile: u32,
    /// Milliseconds from the start of the frame to the start of the launch.
    pub start_ms: f64,
    pub ms: f64,
}

/// What one frame cost, measured with timestamp queries as the thesis measured with CUDA
/// events. `None` timings: the device's queue has no timestamps.
#[derive(Debug, Clone)]
pub struct FrameProfile {
    pub device: String,
    pub driver: String,
    pub schedule: &'static str,
    /// From before the first kernel to after the frame buffer is in host-visible memory.
    pub frame_ms: Option<f64>,
    pub dispatches: Vec<DispatchTiming>,
    /// Launches of each of the schedule's kernels, in the schedule's order, as recorded.
    pub launches: Vec<(&'static str, usize)>,
    /// Invocations of each kernel in the frame (the items its launches covered), same order.
    pub invocations: Vec<(&'static str, u64)>,
    /// The invocations that traced a ray or idled in a ray's place
    /// ([`Schedule::ray_slots`]).
    pub ray_slots: u64,
    /// Whether each of them traces at most one ray
    /// ([`Schedule::one_ray_per_invocation`]).
    pub one_ray_per_invocation: bool,
    pub plan: FramePlan,
    /// Host wall time of reading the frame back into an Image.
    pub download_ms: f64,
    /// Bytes of the frame the host read back: 12 a pixel as floats, 3 quantized for a PNG,
    /// none for a frame left on the device.
    pub readback_bytes: u64,
    /// Host wall time from the start of recording to the image being ready.
    pub host_ms: f64,
    /// False when the frame ran with the counters specialized away (all counts 0).
    pub ray_counting: bool,
    pub numerics: Numerics,
    /// The kernels' arithmetic and the samples per pixel.
    pub precision: Precision,
    pub samples: u32,
    /// How rays found what they met, and what the scene's tree is (built at prepare).
    pub accel: Accel,
    /// Where the kernels read the scene's arrays from.
    pub scene_memory: SceneMemory,
    /// The shapes of loop and kernel the kernels took.
    pub kernel_shape: KernelShape,
    pub bvh: Option<crate::bvh::BvhStats>,
    /// The effects the frame ran with, its effective depth and cutoff.
    pub features: Features,
    /// Lights of the scene (for the full tree's shadow rays).
    pub lights: u32,
    /// Rays traced, by level and kind (all 0 without ray counting).
    pub rays: RayStats,
    /// Times the frame was rendered again with larger queues, after its queues overflowed.
    pub regrown: u32,
    /// The schedule asked for, where the frame was rendered again with `schedule` because
    /// the driver cut that one's loops short (docs/gpu.md, "Loop turns").
    pub instead_of: Option<&'static str>,
}

impl FrameProfile {
    /// Total GPU milliseconds and launches of each kernel, in the schedule's order.
    pub fn kernel_totals(&self) -> Vec<(&'static str, f64, usize)> {
        self.launches
            .iter()
            .map(|&(name, launches)| {
                let total = self
                    .dispatches
                    .iter()
                    .filter(|d| d.kernel == name)
                    .map(|d| d.ms)
                    .sum();
                (name, total, launches)
            })
            .collect()
    }
}

/// Per-frame choices that are not render settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    /// Count rays by kind (a little slower); off, the kernels are specialized without the
    /// counters.
    pub count_rays: bool,
    /// Caps the bytes of one tile's buffers, which makes frames split into more tiles.
    pub tile_budget: Option<u64>,
    /// The numerical methods (robust by default).
    pub numerics: Numerics,
    /// Rays whose float32 path weight is below it are not traced (`scene::traced_weight`).
    pub cutoff: f32,
    /// The precision the kernels compute in; scenes are prepared at it.
    pub precision: Precision,
    /// Samples per pixel (`scene::pixel_sample`).
    pub samples: u32,
    /// How rays find what they meet; scenes are prepared with it.
    pub accel: Accel,
    /// Where scenes are prepared to keep their arrays; None: where the device reads them
    /// fastest (`SceneMemory::choose`), or `PAPRSEK_SCENE_MEMORY=storage|uniform`.
    pub scene_memory: Option<SceneMemory>,
    /// The shapes of loop and kernel the kernels take; None: those that suit the device
    /// (`KernelShape::of`). `GpuRenderer::new` takes it from `PAPRSEK_KERNEL_SHAPE=cpu|gpu`,
    /// for testing and measuring both on one device.
    pub kernel_shape: Option<KernelShape>,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            count_rays: true,
            tile_budget: None,
            numerics: Numerics::default(),
            cutoff: DEFAULT_CUTOFF,
            precision: Precision::F32,
            samples: 1,
            accel: Accel::Bvh,
            scene_memory: None,
            kernel_shape: None,
        }
    }
}

/// A frame left in device memory by `render_on_device`: `width * height` pixels of three
/// float32 channels (linear), row 0 at the top, in `buffer` (a storage buffer). The next
/// frame of the same plan reuses the buffer, so it holds this frame until then.
pub struct DeviceFrame {
    pub buffer: Arc<Buffer>,
    pub(super) readback: Arc<Buffer>,
    pub width: u32,
    pub height: u32,
}
