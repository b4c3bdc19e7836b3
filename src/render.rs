//! The one interface every renderer answers: a scene and settings in, an image and the
//! rays it traced out. The CPU reference ([`crate::trace::CpuReference`]) and the GPU
//! renderer ([`crate::gpu::GpuRenderer`]) both implement it, so callers and tests can hold
//! any renderer against any other.

use crate::image::Image;
use crate::scene::{RenderSettings, Scene};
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

/// Rays traced, by kind. Only rays that are traced count: a ray whose weight would be 0
/// is never made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub primary: u64,
    pub shadow: u64,
    pub reflected: u64,
    pub refracted: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflected + self.refracted
    }

    /// Both counts, kind by kind.
    pub fn plus(self, o: RayCounts) -> RayCounts {
        RayCounts {
            primary: self.primary + o.primary,
            shadow: self.shadow + o.shadow,
            reflected: self.reflected + o.reflected,
            refracted: self.refracted + o.refracted,
        }
    }
}

/// Rays traced by kind and by tree level: entry `l` holds the rays of level `l` (0: the
/// primary rays; a reflected or refracted ray is one level below the ray that spawned it)
/// and the shadow rays traced from their hits.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RayStats {
    pub levels: Vec<RayCounts>,
}

impl RayStats {
    /// Every level's counts added together.
    pub fn total(&self) -> RayCounts {
        self.levels
            .iter()
            .fold(RayCounts::default(), |a, &b| a.plus(b))
    }

    /// The counts of `level`, made (with every level above it) if there are none yet.
    pub fn level_mut(&mut self, level: u32) -> &mut RayCounts {
        let l = level as usize;
        if self.levels.len() <= l {
            self.levels.resize(l + 1, RayCounts::default());
        }
        &mut self.levels[l]
    }

    /// Both counts, level by level.
    pub fn merge(mut self, other: RayStats) -> RayStats {
        for (l, c) in other.levels.into_iter().enumerate() {
            let mine = self.level_mut(l as u32);
            *mine = mine.plus(c);
        }
        self
    }

    /// The levels, without empty ones at the bottom of the tree.
    pub fn trimmed(mut self) -> RayStats {
        while self.levels.last().is_some_and(|c| c.total() == 0) {
            self.levels.pop();
        }
        self
    }
}

/// Rays of the thesis's full ray tree for `pixels` pixels at `depth` with `lights`
/// lights: every pixel's full binary tree of `2^(depth+1) - 1` segments, each with one
/// shadow ray per light. As f64, since it overflows u64 at depth 64.
pub fn full_tree_rays(pixels: u64, depth: u32, lights: u64) -> f64 {
    let segments = 2f64.powi(depth as i32 + 1) - 1.0;
    pixels as f64 * segments * (1.0 + lights as f64)
}
