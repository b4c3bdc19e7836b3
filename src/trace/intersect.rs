//! Ray-object intersection exactly as the thesis gives it (SPEC section 1): the geometric
//! sphere test, and the plane test with three edge signs for triangles.

use glam::DVec3;

use super::optics::Ray;
use crate::scene::Triangle;

/// Squared distance from the centre to the ray's line, the thesis's `D^2 = Vs - tc^2`,
/// evaluated as `|V - tc Rd|^2`, which does not cancel when the sphere is large against
/// its distance (it matters in float32 on the GPU; the CPU uses the same form so that both
/// compute the same thing).
fn line_distance2(v: DVec3, direction: DVec3, tc: f64) -> f64 {
    (v - tc * direction).length_squared()
}

/// The thesis's sphere test: nearest `t > 0`, the far root when the origin is inside.
pub fn sphere_nearest(ray: &Ray, center: DVec3, radius: f64) -> Option<f64> {
    let v = center - ray.origin;
    let vs = v.dot(v);
    let r2 = radius * radius;
    let inside = vs < r2;
    let tc = v.dot(ray.direction);
    if !inside && tc < 0.0 {
        return None;
    }
    let ts2 = r2 - line_distance2(v, ray.direction, tc);
    if ts2 < 0.0 {
        return None;
    }
    let ts = ts2.sqrt();
    let t = if inside { tc + ts } else { tc - ts };
    (t > 0.0).then_some(t)
}

/// How many times the segment `t` in `(0, reach)` crosses the sphere's surface (0, 1 or 2).
pub fn sphere_crossings(ray: &Ray, center: DVec3, radius: f64, reach: f64) -> u32 {
    let v = center - ray.origin;
    let tc = v.dot(ray.direction);
    let ts2 = radius * radius - line_distance2(v, ray.direction, tc);
    if ts2 < 0.0 {
        return 0;
    }
    let ts = ts2.sqrt();
    [tc - ts, tc + ts]
        .into_iter()
        .filter(|&t| t > 0.0 && t < reach)
        .count() as u32
}

/// A triangle with its plane `P.N + d = 0` precomputed.
#[derive(Debug, Clone, Copy)]
pub struct PlaneTriangle {
    pub vertices: [DVec3; 3],
    /// Unit normal `(B - A) x (C - A)`, normalised.
    pub normal: DVec3,
    pub d: f64,
}

impl PlaneTriangle {
    /// `None` for a degenerate triangle, which is never hit.
    pub fn new(t: &Triangle) -> Option<Self> {
        if t.is_degenerate() {
            return None;
        }
        let normal = t.cross().normalize();
        Some(PlaneTriangle {
            vertices: t.vertices,
            normal,
            d: -normal.dot(t.vertices[0]),
        })
    }

    /// `t > 0` where the ray meets the plane inside the triangle (edges included).
    pub fn intersect(&self, ray: &Ray) -> Option<f64> {
        let n = self.normal;
        let denom = ray.direction.dot(n);
        if denom == 0.0 {
            return None;
        }
        let t = -(ray.origin.dot(n) + self.d) / denom;
        if !(t > 0.0) {
            return None;
        }
        let p = ray.at(t);
        let [a, b, c] = self.vertices;
        let inside = (b - a).cross(p - a).dot(n) >= 0.0
            && (c - b).cross(p - b).dot(n) >= 0.0
            && (a - c).cross(p - c).dot(n) >= 0.0;
        inside.then_some(t)
    }
}
