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

    /// True when the triangle's plane lies behind the ray's origin (`t < 0`): a cheap test
    /// that lets the robust method skip the edge functions for half the triangles. A ray
    /// starting on the plane is never skipped by it.
    pub fn behind(&self, ray: &Ray) -> bool {
        (ray.origin.dot(self.normal) + self.d) * ray.direction.dot(self.normal) > 0.0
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

/// The two roots of the sphere's quadratic by the stable method of Haines et al. (Ray
/// Tracing Gems, ch. 7), near first: the discriminant from the perpendicular distance, the
/// larger root without cancellation, the smaller one from Vieta. `None` when the line
/// misses. `direction` is of unit length.
pub fn sphere_roots(ray: &Ray, center: DVec3, radius: f64) -> Option<(f64, f64)> {
    let f = ray.origin - center;
    let b = -f.dot(ray.direction);
    let perpendicular = f + b * ray.direction;
    let discriminant = radius * radius - perpendicular.length_squared();
    if !(discriminant >= 0.0) {
        return None;
    }
    let q = b + b.signum() * discriminant.sqrt();
    let c = f.length_squared() - radius * radius;
    if q == 0.0 {
        // Origin at the centre of a zero-radius sphere: touching it at t = 0 is no hit.
        return None;
    }
    let t0 = c / q;
    // A root within its own rounding error of 0 is no hit ahead (-1): a ray starting on
    // one sphere would otherwise find another that touches it there at t ~ 1e-17.
    let (t0_clear, q_clear) = roots_clear_their_errors(f, radius, c, q, t0);
    let t0 = if t0 > 0.0 && !t0_clear { -1.0 } else { t0 };
    let t1 = if q > 0.0 && !q_clear { -1.0 } else { q };
    Some(if t0 <= t1 { (t0, t1) } else { (t1, t0) })
}

/// Whether the sphere's roots `t0 = c / q` and `q` clear their own rounding errors, from
/// the origin's offset `f` from the centre. `q = b +- sqrt(discriminant)` is off by at most
/// `gamma(7) (|f| + r)`, since `|b| <= |f|` and the root is at most `r` (a first-order
/// bound: it does not cover the discriminant's own error at a tangent; `|f|` is taken as
/// its L1 norm, larger and without a square root). `c = |f|^2 - r^2` is off by at most
/// `gamma(5) |f|^2 + gamma(2) r^2`: two roundings of `f` (the subtraction that forms it),
/// three of the sum of squares, and those of `r^2` and of the difference. `t0` clears its
/// error when `|c|` exceeds `c`'s error, `t0`'s share of `q`'s and the division's, all
/// times `|q|`, so that nothing is divided. The GPU twin in `sphere_roots`
/// (glsl/common/intersect.glsl) computes `c` compensated (fma), bounded by
/// `gamma(3) |f|^2 + gamma(1) r^2`.
fn roots_clear_their_errors(f: DVec3, radius: f64, c: f64, q: f64, t0: f64) -> (bool, bool) {
    let q_error = gamma(7.0) * (f.abs().element_sum() + radius);
    let t0_error =
        gamma(5.0) * f.length_squared() + gamma(2.0) * radius * radius + t0.abs() * q_error;
    (c.abs() * (1.0 - gamma(1.0)) > t0_error, q > q_error)
}

/// The robust sphere test: nearest `t > 0` (the far root when the origin is inside).
pub fn sphere_nearest_robust(ray: &Ray, center: DVec3, radius: f64) -> Option<f64> {
    let (near, far) = sphere_roots(ray, center, radius)?;
    if near > 0.0 {
        Some(near)
    } else {
        (far > 0.0).then_some(far)
    }
}

/// Crossings of the segment `(0, reach)` with the sphere, by the robust roots.
pub fn sphere_crossings_robust(ray: &Ray, center: DVec3, radius: f64, reach: f64) -> u32 {
    sphere_roots(ray, center, radius).map_or(0, |(near, far)| {
        u32::from(near > 0.0 && near < reach) + u32::from(far > 0.0 && far < reach)
    })
}

/// The robust hit point on the sphere along `ray` at `t`. Past the sphere's own size
/// (`t > r`) the rounding of `origin + t direction` grows with `t`, and moving the point
/// onto the surface leaves only that of the centre and radius; closer than that (a huge
/// sphere under the eye) the centre is far away and the point along the ray is the better
/// one. The GPU chooses the same way.
pub fn sphere_point(ray: &Ray, t: f64, center: DVec3, radius: f64) -> DVec3 {
    let along = ray.at(t);
    if t <= radius {
        return along;
    }
    let from_center = along - center;
    let length = from_center.length();
    if length > 0.0 {
        center + from_center * (radius / length)
    } else {
        along
    }
}

/// The outward unit normal of a sphere at `point`. A sphere smaller than the precision of
/// its centre (a radius of 1e-19 at 2.5) can put the hit point on the centre itself: then
/// no direction is outward, and the normal faces the ray (`direction`), as a point-like
/// sphere's would. A point so near the centre that the squared distance underflows is
/// scaled first. The GPU's `nearest_hit` does the same.
pub fn sphere_normal(point: DVec3, center: DVec3, direction: DVec3) -> DVec3 {
    let outward = point - center;
    outward
        .try_normalize()
        .or_else(|| (outward / outward.abs().max_element()).try_normalize())
        .unwrap_or(-direction)
}

/// The watertight ray-triangle test of Woop, Benthin and Wald (JCGT 2013): the triangle is
/// sheared into the ray's frame so that the three edge functions of neighbouring triangles
/// are computed from the same numbers and never leave a crack; edges and vertices count as
/// inside. Returns `t > 0` and the barycentric weights of the three vertices, `None` for a
/// miss, a ray in the triangle's plane, or a degenerate triangle.
pub fn triangle_watertight(ray: &Ray, vertices: &[DVec3; 3]) -> Option<(f64, [f64; 3])> {
    RayShear::new(ray).triangle(vertices)
}

/// What the watertight test needs of a ray, computed once for all the triangles it is
/// tested against: the axis where the direction is largest (as z) and the shear that
/// makes the direction that axis.
#[derive(Debug, Clone, Copy)]
pub struct RayShear {
    origin: DVec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
}

impl RayShear {
    pub fn new(ray: &Ray) -> RayShear {
        let d = ray.direction;
        let abs = d.abs();
        let kz = if abs.x >= abs.y && abs.x >= abs.z {
            0
        } else if abs.y >= abs.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // Keep the winding when z is flipped.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        RayShear {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
        }
    }

    /// [`triangle_watertight`] for this ray.
    pub fn triangle(&self, vertices: &[DVec3; 3]) -> Option<(f64, [f64; 3])> {
        let &RayShear {
            origin,
            kx,
            ky,
            kz,
            sx,
            sy,
            sz,
        } = self;
        let [a, b, c] = vertices.map(|v| v - origin);
        let (ax, ay) = (a[kx] - sx * a[kz], a[ky] - sy * a[kz]);
        let (bx, by) = (b[kx] - sx * b[kz], b[ky] - sy * b[kz]);
        let (cx, cy) = (c[kx] - sx * c[kz], c[ky] - sy * c[kz]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let (az, bz, cz) = (sz * a[kz], sz * b[kz], sz * c[kz]);
        let t_scaled = u * az + v * bz + w * cz;
        let t = t_scaled / det;
        if !(t > 0.0) || !t.is_finite() {
            return None;
        }
        // A distance within its own rounding error of 0 is no hit: a ray starting on the
        // triangle's plane would otherwise find it again at t ~ 1e-17 (hard case 19).
        let error = t_error([ax, bx, cx], [ay, by, cy], [az, bz, cz], [u, v, w]);
        if !(t_scaled.abs() > error) {
            return None;
        }
        Some((t, [u / det, v / det, w / det]))
    }
}

/// The bound on the relative error of `n` roundings in f64, `n u / (1 - n u)` (Higham;
/// pbrt-v4's `gamma`).
pub fn gamma(n: f64) -> f64 {
    let u = f64::EPSILON / 2.0;
    n * u / (1.0 - n * u)
}

/// The bound on the rounding error of the watertight test's distance times `|det|` (so
/// that nothing is divided: `t = t_scaled / det` clears it when `|t_scaled|` does), from the
/// sheared vertex coordinates and the edge functions `e`: the bound of pbrt-v4's
/// `Triangle::Intersect` (Pharr, Jakob, Humphreys, section 6.8.4), term for term. The GPU
/// twin is `triangle_t_error` in glsl/common/intersect.glsl.
fn t_error(xs: [f64; 3], ys: [f64; 3], zs: [f64; 3], e: [f64; 3]) -> f64 {
    let largest = |v: [f64; 3]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (max_x, max_y, max_z, max_e) = (largest(xs), largest(ys), largest(zs), largest(e));
    let delta_z = gamma(3.0) * max_z;
    let delta_x = gamma(5.0) * (max_x + max_z);
    let delta_y = gamma(5.0) * (max_y + max_z);
    let delta_e = 2.0 * (gamma(2.0) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    3.0 * (gamma(3.0) * max_e * max_z + delta_e * max_z + delta_z * max_e)
}

/// The hit point rebuilt from barycentric weights: it lies on the triangle to the rounding
/// of its vertices, however far along the ray.
pub fn triangle_point(vertices: &[DVec3; 3], weights: [f64; 3]) -> DVec3 {
    weights[0] * vertices[0] + weights[1] * vertices[1] + weights[2] * vertices[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(origin: DVec3, direction: DVec3) -> Ray {
        Ray {
            origin,
            direction: direction.normalize(),
        }
    }

    #[test]
    fn a_sphere_below_its_centres_precision_faces_the_ray() {
        // Found by the render property test: a mirror ray hit a sphere of radius 1.2e-19
        // centred 2.58 from the origin on its very centre, whose normal was NaN.
        let center = DVec3::new(0.0, 0.0, -2.584478125484182);
        let direction = DVec3::new(0.6, 0.0, -0.8);
        assert_eq!(sphere_normal(center, center, direction), -direction);
        // Anywhere else it is the outward normal, the very bits of `normalize`.
        let q = DVec3::new(0.1, 0.7, -3.0);
        assert_eq!(
            sphere_normal(q, center, direction),
            (q - center).normalize()
        );
        let tiny = center + DVec3::new(1e-200, 0.0, 0.0);
        assert_eq!(sphere_normal(tiny, center, direction), DVec3::X);
    }

    #[test]
    fn the_stable_roots_are_the_sphere_distances() {
        // From 10 units away, head on: t = 9 and 11.
        let r = ray(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z);
        assert_eq!(sphere_roots(&r, DVec3::ZERO, 1.0), Some((9.0, 11.0)));
        // Far away, where the thesis's D^2 loses the radius in float32 but not here.
        let far = ray(DVec3::new(0.0, 0.5, 1e5), -DVec3::Z);
        let (near, _) = sphere_roots(&far, DVec3::ZERO, 1.0).unwrap();
        let want = 1e5 - 0.75f64.sqrt();
        assert!(
            (near - want).abs() <= 4.0 * f64::EPSILON * want,
            "{near} {want}"
        );
        // From inside: the far root.
        let inside = ray(DVec3::ZERO, DVec3::X);
        assert_eq!(sphere_nearest_robust(&inside, DVec3::ZERO, 2.0), Some(2.0));
        // Past it: nothing.
        let past = ray(DVec3::new(0.0, 0.0, -10.0), -DVec3::Z);
        assert_eq!(sphere_nearest_robust(&past, DVec3::ZERO, 1.0), None);
    }

    #[test]
    fn the_reprojected_point_is_on_the_sphere() {
        let center = DVec3::new(1e5, -3e4, 2e5);
        let r = ray(DVec3::ZERO, center - DVec3::new(0.0, 0.3, 0.0));
        let t = sphere_nearest_robust(&r, center, 1.0).unwrap();
        let p = sphere_point(&r, t, center, 1.0);
        assert!(((p - center).length() - 1.0).abs() < 1e-10);
    }

    #[test]
    fn the_watertight_test_has_no_crack_at_a_shared_edge() {
        // Two triangles sharing the diagonal of a unit square; rays along the diagonal
        // hit at least one of them, never neither.
        let square = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let first = [square[0], square[1], square[2]];
        let second = [square[0], square[2], square[3]];
        for i in 0..=1000 {
            let s = f64::from(i) / 1000.0;
            let r = ray(DVec3::new(s, s, 10.0), DVec3::new(0.0, 0.0, -1.0));
            let hits = [first, second]
                .iter()
                .filter(|t| triangle_watertight(&r, t).is_some())
                .count();
            assert!(hits >= 1, "the diagonal at {s} fell through");
            // The Oblikovati quad ray of numerics.md, on a split quad's diagonal.
        }
        let o = ray(
            DVec3::new(0.0, 0.0, 10.0),
            DVec3::new(0.30458447, 0.30458447, -0.9024725),
        );
        let quad = [
            DVec3::new(-10.0, -10.0, 0.0),
            DVec3::new(10.0, -10.0, 0.0),
            DVec3::new(10.0, 10.0, 0.0),
            DVec3::new(-10.0, 10.0, 0.0),
        ];
        let hit = [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
            .iter()
            .find_map(|t| triangle_watertight(&o, t).map(|(t_, w)| (t_, triangle_point(t, w))))
            .expect("the split quad's diagonal is hit");
        assert!(
            (hit.1 - DVec3::new(3.375, 3.375, 0.0)).length() < 1e-6,
            "{hit:?}"
        );
    }

    #[test]
    fn rays_in_the_plane_and_degenerate_triangles_are_misses_without_nan() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let in_plane = ray(DVec3::new(-1.0, 0.2, 0.0), DVec3::X);
        assert_eq!(triangle_watertight(&in_plane, &t), None);
        let degenerate = [DVec3::ZERO, DVec3::X, 2.0 * DVec3::X];
        let down = ray(DVec3::new(0.5, 0.0, 1.0), -DVec3::Z);
        assert_eq!(triangle_watertight(&down, &degenerate), None);
        let point = [DVec3::ONE; 3];
        assert_eq!(triangle_watertight(&down, &point), None);
    }
}
