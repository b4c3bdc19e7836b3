//! The ray tracer on the GPU, built on `vk`: the host/shader interface, prepared scenes,
//! the engine every schedule runs on, and the schedules: the thesis's six kernels with
//! per-pixel stacks, the megakernel and the wavefront.

mod engine;
mod environment;
mod frame;
pub mod kernels;
pub mod layout;
pub mod loop_cap;
pub mod pipeline_store;
mod prepared;
mod renderer;
pub mod schedule;
pub mod schedules;

pub use engine::GpuEngine;
pub use environment::context_options;
pub use frame::{DeviceFrame, DispatchTiming, FrameOptions, FrameProfile};
pub use layout::{Precision, SceneMemory};
pub use prepared::PreparedScene;
pub use renderer::GpuRenderer;
pub use schedule::{
    FrameCounts, FramePlan, FrameRecording, FrameSpec, KernelShape, LaunchLabel, PlannedBuffer,
    Schedule,
};
pub use schedules::megakernel::MegakernelSchedule;
pub use schedules::wavefront::WavefrontSchedule;
pub use schedules::{
    frugal_loops, megakernel_turns, pick, schedule, thesis, AUTO_WAVEFRONT_DEPTH,
    AUTO_WAVEFRONT_OBJECTS, FRUGAL_FROM_OBJECTS, SCHEDULES,
};
