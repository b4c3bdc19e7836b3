//! The ray tracer on the GPU, built on `vk`: the host/shader interface, prepared scenes,
//! the engine every schedule runs on, and the schedules (today the thesis's six kernels
//! with per-pixel stacks).

mod engine;
pub mod kernels;
pub mod layout;
mod prepared;
mod renderer;
mod schedule;
pub mod thesis;

pub use engine::{
    DispatchTiming, FrameOptions, FrameProfile, FrameRecording, GpuEngine, LaunchLabel,
};
pub use prepared::PreparedScene;
pub use renderer::GpuRenderer;
pub use schedule::{schedule, FramePlan, PlannedBuffer, Schedule, SCHEDULES};
