//! What one render is asked for (resolution, depth) and the camera view that follows from it.

use glam::DVec3;

use super::model::{Camera, Scene, Screen};
use crate::{Error, Result};

/// Largest accepted width or height.
pub const MAX_SIDE: u32 = 16_384;
/// Largest accepted pixel count (8192 x 8192): bounds every per-pixel allocation.
pub const MAX_PIXELS: u64 = 1 << 26;
/// Largest accepted ray-tracing depth.
pub const MAX_DEPTH: u32 = 64;

/// Resolution and depth of one render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub depth: u32,
}

/// Values given on the command line that replace the Screen block's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Overrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub depth: Option<u32>,
}

impl RenderSettings {
    /// Checks the limits above; the message says which one was broken.
    pub fn check(&self) -> Result<()> {
        let pixels = u64::from(self.width) * u64::from(self.height);
        if self.width == 0 || self.height == 0 || self.width > MAX_SIDE || self.height > MAX_SIDE {
            return Err(Error::Invalid(format!(
                "resolution {}x{}: width and height must be from 1 to {MAX_SIDE}",
                self.width, self.height
            )));
        }
        if pixels > MAX_PIXELS {
            return Err(Error::Invalid(format!(
                "resolution {}x{} has {pixels} pixels; at most {MAX_PIXELS} are accepted",
                self.width, self.height
            )));
        }
        if self.depth > MAX_DEPTH {
            return Err(Error::Invalid(format!(
                "depth {}: at most {MAX_DEPTH} is accepted",
                self.depth
            )));
        }
        Ok(())
    }

    /// Pixels in the image.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

impl Scene {
    /// The file's settings with `overrides` applied, checked against the limits.
    pub fn settings_with(&self, overrides: &Overrides) -> Result<RenderSettings> {
        let (width, height) = self.screen().size_for(overrides.width, overrides.height);
        let settings = RenderSettings {
            width,
            height,
            depth: overrides.depth.unwrap_or(self.screen().depth),
        };
        settings.check()?;
        Ok(settings)
    }

    /// The camera as seen at `settings`' resolution.
    pub fn view(&self, settings: &RenderSettings) -> View {
        View::new(&self.camera, self.screen(), settings)
    }
}

impl Camera {
    /// The thesis camera that sees what the look-at form describes: from `position`
    /// towards `target`, `up` (any vector not along the view) upwards, `degrees` of
    /// horizontal field of view across `screen_width` pixels. Unit vectors, right =
    /// direction x up, and the image plane where half the width spans half the field of
    /// view. The caller has checked the look-at form's rules (a target apart from the
    /// position, an up not along the view, 0 < degrees < 180).
    pub fn looking_at(
        position: DVec3,
        target: DVec3,
        up: DVec3,
        degrees: f64,
        screen_width: u32,
    ) -> Camera {
        let direction = (target - position).normalize();
        let right = direction.cross(up).normalize();
        let half_width = f64::from(screen_width) / 2.0;
        Camera {
            position,
            direction,
            up: right.cross(direction),
            right,
            zoom: half_width / (degrees.to_radians() / 2.0).tan(),
        }
    }

    /// Its horizontal field of view in degrees across `screen_width` pixels.
    pub fn field_of_view(&self, screen_width: u32) -> f64 {
        2.0 * (f64::from(screen_width) / 2.0 / self.zoom)
            .atan()
            .to_degrees()
    }
}

impl Screen {
    /// The size of a render asked for `width` and `height`, either of which may be
    /// missing: both as given; one alone, the other in this block's aspect (to the nearest
    /// pixel, at least 1, at most u32::MAX for the limits to refuse); neither, the block's.
    /// Every command sizes its renders by it.
    pub fn size_for(&self, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
        // `a * num / den` to the nearest integer, halves up, in integers.
        let scaled = |a: u32, num: u32, den: u32| -> u32 {
            let den = u64::from(den.max(1));
            let v = (u64::from(a) * u64::from(num) + den / 2) / den;
            u32::try_from(v.max(1)).unwrap_or(u32::MAX)
        };
        match (width, height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, scaled(w, self.height, self.width)),
            (None, Some(h)) => (scaled(h, self.width, self.height), h),
            (None, None) => (self.width, self.height),
        }
    }
}

/// The camera resolved for one output resolution: unit basis vectors and the image-plane
/// distance in output pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub origin: DVec3,
    /// Unit view direction times the image-plane distance in output pixels.
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub width: u32,
    pub height: u32,
}

impl View {
    /// `zoom` is measured in pixels of the Screen block's resolution; an output of another
    /// width scales it, so that the horizontal field of view stays what the file asks for
    /// (docs/scene-format.md).
    pub fn new(camera: &Camera, screen: Screen, settings: &RenderSettings) -> View {
        let zoom = camera.zoom * f64::from(settings.width) / f64::from(screen.width);
        View {
            origin: camera.position,
            forward: camera.direction.normalize() * zoom,
            right: camera.right.normalize(),
            up: camera.up.normalize(),
            width: settings.width,
            height: settings.height,
        }
    }

    /// Unit direction of the primary ray through the centre of pixel `(x, y)`, row 0 at the
    /// top: `forward + right (x - w/2 + 0.5) + up (h/2 - y - 0.5)`.
    pub fn primary_direction(&self, x: u32, y: u32) -> DVec3 {
        self.sample_direction(x, y, 0.5, 0.5)
    }

    /// Unit direction of the primary ray through the point (`sx`, `sy`) of pixel `(x, y)`,
    /// each in [0, 1) from the pixel's top-left corner (`scene::pixel_sample`).
    pub fn sample_direction(&self, x: u32, y: u32, sx: f64, sy: f64) -> DVec3 {
        let dx = f64::from(x) - f64::from(self.width) / 2.0 + sx;
        let dy = f64::from(self.height) / 2.0 - f64::from(y) - sy;
        (self.forward + self.right * dx + self.up * dy).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_side_given_keeps_the_screen_blocks_aspect() {
        let screen = Screen {
            width: 640,
            height: 480,
            depth: 3,
        };
        assert_eq!(screen.size_for(None, None), (640, 480));
        assert_eq!(screen.size_for(Some(160), None), (160, 120));
        assert_eq!(screen.size_for(None, Some(120)), (160, 120));
        assert_eq!(screen.size_for(Some(100), Some(50)), (100, 50));
        assert_eq!(screen.size_for(Some(1), None), (1, 1));
        // To the nearest pixel: 101 * 3 / 4 = 75.75.
        assert_eq!(screen.size_for(Some(101), None), (101, 76));
        // Past u32 the limits refuse it, never a wrapped size.
        let tall = Screen {
            width: 1,
            height: 16_384,
            depth: 3,
        };
        assert_eq!(tall.size_for(Some(u32::MAX), None), (u32::MAX, u32::MAX));
    }
}
