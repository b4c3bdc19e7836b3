//! The ray tracer on the GPU, built on `vk`: the host/shader interface, prepared scenes,
//! the engine every schedule runs on, and the schedules: the thesis's six kernels with
//! per-pixel stacks, the megakernel and the wavefront.

mod engine;
mod environment;
pub mod kernels;
pub mod layout;
pub mod loop_cap;
mod megakernel;
mod prepared;
mod renderer;
mod schedule;
pub mod thesis;
mod wavefront;

pub use engine::{
    DeviceFrame, DispatchTiming, FrameOptions, FrameProfile, FrameRecording, GpuEngine, LaunchLabel,
};
pub use environment::context_options;
pub use layout::Precision;
pub use megakernel::MegakernelSchedule;
pub use prepared::PreparedScene;
pub use renderer::GpuRenderer;
pub use schedule::{
    frugal_loops, megakernel_turns, pick, schedule, FramePlan, FrameSpec, PlannedBuffer, Schedule,
    AUTO_WAVEFRONT_DEPTH, AUTO_WAVEFRONT_OBJECTS, FRUGAL_FROM_OBJECTS, SCHEDULES,
};
pub use wavefront::WavefrontSchedule;
