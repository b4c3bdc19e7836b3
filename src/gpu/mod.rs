//! The ray tracer on the GPU, built on `vk`: data layouts, the scene upload, and the
//! thesis's six-kernel schedule with its per-pixel stacks.

pub mod kernels;
pub mod layout;
mod renderer;
mod tiles;
pub mod walk;

pub use renderer::{DispatchTiming, FrameProfile, GpuRenderer};
pub use tiles::{plan_tiles, TilePlan, MAX_THESIS_DEPTH};
