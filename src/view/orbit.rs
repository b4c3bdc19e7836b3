//! The view's camera control: orbiting a point in front of the camera and moving towards
//! or away from it. It turns the scene's camera as a rigid body, so a thesis camera keeps
//! its own vectors' handedness, lengths and zoom.

use glam::{DQuat, DVec3};

use crate::scene::{Camera, Scene};

/// Closest the camera may come to the point it orbits, as a share of the first distance.
const NEAREST: f64 = 1e-3;
/// How near to straight up or down the view may turn: the least cosine between the
/// camera's up and the orbit's (about 84 degrees).
const LEAST_UPRIGHT: f64 = 0.1;

/// A camera that orbits `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub camera: Camera,
    pub target: DVec3,
    /// The axis turns go round: the scene camera's up as the file gave it.
    up: DVec3,
    first_distance: f64,
}

impl Orbit {
    /// Orbits the point straight ahead of `camera` as far away as the middle of `scene`'s
    /// bounds (or one unit, where the middle is not ahead).
    pub fn of_scene(camera: Camera, scene: &Scene) -> Orbit {
        let forward = camera.direction.normalize();
        let distance = bounds_middle(scene)
            .map(|m| (m - camera.position).dot(forward))
            .filter(|d| d.is_finite() && *d > 0.0)
            .unwrap_or(1.0);
        Orbit::new(camera, distance)
    }

    /// Orbits the point `distance` straight ahead of `camera`.
    pub fn new(camera: Camera, distance: f64) -> Orbit {
        Orbit {
            camera,
            target: camera.position + camera.direction.normalize() * distance,
            up: camera.up.normalize(),
            first_distance: distance,
        }
    }

    pub fn distance(&self) -> f64 {
        (self.camera.position - self.target).length()
    }

    /// Turns the camera `yaw` radians round the orbit's up and `pitch` radians round its
    /// own right, about the target. A pitch that would look (nearly) straight along the up,
    /// or past it (the picture upside down), is left out.
    pub fn rotate(&mut self, yaw: f64, pitch: f64) {
        self.turn(DQuat::from_axis_angle(self.up, yaw));
        let right = self.camera.right.normalize();
        let before = *self;
        self.turn(DQuat::from_axis_angle(right, pitch));
        if self.camera.up.normalize().dot(self.up) < LEAST_UPRIGHT {
            *self = before;
        }
    }

    fn turn(&mut self, q: DQuat) {
        let c = &mut self.camera;
        c.position = self.target + q * (c.position - self.target);
        c.direction = q * c.direction;
        c.up = q * c.up;
        c.right = q * c.right;
    }

    /// Moves the camera along its view to `factor` times its distance from the target.
    pub fn dolly(&mut self, factor: f64) {
        if !(factor > 0.0) || !factor.is_finite() {
            return;
        }
        let distance = (self.distance() * factor).max(self.first_distance * NEAREST);
        let back = (self.camera.position - self.target).normalize();
        self.camera.position = self.target + back * distance;
    }
}

/// The middle of the box round every sphere and triangle of `scene`.
fn bounds_middle(scene: &Scene) -> Option<DVec3> {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for s in &scene.spheres {
        lo = lo.min(s.center - s.radius);
        hi = hi.max(s.center + s.radius);
    }
    for t in &scene.triangles {
        for v in t.vertices {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let middle = (lo + hi) / 2.0;
    middle.is_finite().then_some(middle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: DVec3::new(0.0, 0.0, 5.0),
            direction: DVec3::new(0.0, 0.0, -2.0),
            up: DVec3::Y,
            right: DVec3::X,
            zoom: 400.0,
        }
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn a_quarter_turn_of_yaw_moves_the_camera_round_the_target() {
        let mut o = Orbit::new(camera(), 5.0);
        assert!(close(o.target, DVec3::ZERO));
        o.rotate(std::f64::consts::FRAC_PI_2, 0.0);
        // Round +y by a quarter turn: +z goes to +x.
        assert!(close(o.camera.position, DVec3::new(5.0, 0.0, 0.0)));
        assert!(close(o.camera.direction, DVec3::new(-2.0, 0.0, 0.0)));
        assert!(close(o.camera.right, DVec3::new(0.0, 0.0, -1.0)));
        assert!(close(o.camera.up, DVec3::Y));
        assert_eq!(o.camera.zoom, 400.0);
        // Still looking at the target, at the same distance.
        assert!(close(
            o.camera.position + o.camera.direction.normalize() * 5.0,
            o.target
        ));
    }

    #[test]
    fn pitch_stops_short_of_looking_straight_down() {
        let mut o = Orbit::new(camera(), 5.0);
        o.rotate(0.0, 0.5);
        let after_first = o;
        assert!(o.camera.direction.normalize().y.abs() > 0.4);
        o.rotate(0.0, 1.2);
        assert_eq!(o, after_first, "a turn past the pole is left out");
        o.rotate(0.0, 1.0);
        assert_eq!(o, after_first, "so is one to within 6 degrees of it");
        o.rotate(0.0, 0.9);
        assert_ne!(o, after_first, "one short of that is made");
    }

    #[test]
    fn dolly_scales_the_distance_and_keeps_the_view() {
        let mut o = Orbit::new(camera(), 5.0);
        o.dolly(0.5);
        assert!(close(o.camera.position, DVec3::new(0.0, 0.0, 2.5)));
        assert!(close(o.camera.direction, camera().direction));
        o.dolly(1e-9);
        assert!((o.distance() - 5.0 * NEAREST).abs() < 1e-12);
        o.dolly(f64::NAN);
        o.dolly(0.0);
        assert!((o.distance() - 5.0 * NEAREST).abs() < 1e-12);
    }

    #[test]
    fn the_target_is_as_far_as_the_middle_of_the_scene() {
        let scene = crate::scene::parse_str(
            "scene file version 1.0\nNumber of lights: 0\nNumber of objects: 1\n\
             Number of materials: 1\n<Camera>\n position: 0, 0, 10\n direction: 0, 0, -1\n \
             up direction: 0, 1, 0\n right direction: 1, 0, 0\n zoom: 100\n<end>\n\
             <Material>\n shininess: 1\n specular: 0\n reflection: 0\n refraction: 1\n \
             transparency: 0\n<end>\n<Sphere>\n position: 1, 0, 2\n radius: 1\n \
             color: 1, 1, 1\n material: 1\n<end>\n",
            "t",
        )
        .unwrap()
        .scene;
        let o = Orbit::of_scene(scene.camera, &scene);
        assert!(close(o.target, DVec3::new(0.0, 0.0, 2.0)));
    }
}
