//! The one interface every renderer answers: a scene and settings in, an image and the
//! rays it traced out. The CPU reference ([`crate::trace::CpuReference`]) and the GPU
//! renderer ([`crate::gpu::GpuRenderer`]) both implement it, so callers and tests can hold
//! any renderer against any other.

use crate::image::Image;
use crate::scene::{RenderSettings, Scene};
use crate::trace::RayStats;
use crate::Result;

/// What a render gives back.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// Linear RGB, f32, unclamped.
    pub image: Image,
    /// Rays traced, by level and kind.
    pub rays: RayStats,
}

/// A renderer: the CPU reference or the GPU on some device and schedule.
pub trait Renderer {
    /// Which renderer this is, in words, for logs and reports.
    fn describe(&self) -> String;

    /// Renders `scene` at `settings`.
    fn render(&mut self, scene: &Scene, settings: &RenderSettings) -> Result<Rendered>;
}
