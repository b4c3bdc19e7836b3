//! Rays and the laws of optics the tracers share (SPEC section 1, docs/shading.md).

use glam::DVec3;

/// A ray `origin + t direction`, `direction` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub direction: DVec3,
}

impl Ray {
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + t * self.direction
    }
}

/// Mirror direction of `incoming` about the unit normal `n`: `I - 2 (N.I) N`.
pub fn reflect(incoming: DVec3, n: DVec3) -> DVec3 {
    incoming - 2.0 * n.dot(incoming) * n
}

/// Snell refraction of unit `incoming` through a surface whose unit normal `n` faces the
/// incoming side, with `eta = n1 / n2`:
/// `R = eta I + N (eta (-I.N) - sqrt(1 - eta^2 (1 - (I.N)^2)))`.
/// `None` on total internal reflection (negative radicand).
pub fn refract(incoming: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos_i = -incoming.dot(n);
    let radicand = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if radicand < 0.0 {
        return None;
    }
    Some(eta * incoming + n * (eta * cos_i - radicand.sqrt()))
}

/// The thesis's offset, relative to the point's size: 1e-4, as the kernels spell it.
const THESIS_OFFSET: f64 = 1.0 / crate::constants::OFFSET_DIVISOR as f64;

/// How far a secondary or shadow ray starts off the surface at `point`, along the normal,
/// so that it does not find the surface it leaves: `1e-4 max(1, |point|_inf)`.
pub fn offset(point: DVec3) -> f64 {
    THESIS_OFFSET * point.abs().max_element().max(1.0)
}

/// `p` moved off the surface along `n` (unit, on the side to leave towards) by the robust
/// offset of docs/shading.md (Waechter and Binder, Ray Tracing Gems ch. 6): `trunc(256 n_i)`
/// units in the last place of each coordinate *as a float32*, or `n_i / 65536` where
/// `|p_i| < 1/32`. The offset is part of the shading model, sized by the float32 rounding
/// of the GPU's hit points: the f64 reference displaces its rays by the very same amount,
/// so the two trace the same rays, and since it follows each coordinate's magnitude (in
/// the camera-relative frame) it does not depend on where the scene sits.
pub fn offset_robust(p: DVec3, n: DVec3) -> DVec3 {
    const ORIGIN: f64 = 1.0 / 32.0;
    const FLOAT_SCALE: f64 = 1.0 / 65536.0;
    const INT_SCALE: f64 = 256.0;
    // One float32 unit in the last place is 2^29 float64 ones, in the same binade.
    const F32_ULP_IN_F64_ULPS: i64 = 1 << 29;
    let one = |p: f64, n: f64| {
        if p.abs() < ORIGIN {
            return p + FLOAT_SCALE * n;
        }
        let ulps = (INT_SCALE * n) as i64 * F32_ULP_IN_F64_ULPS;
        // On the bit pattern: adding moves away from zero, so a negative p takes the
        // opposite sign to move the same way as n.
        let bits = p.to_bits() as i64;
        let moved = if p < 0.0 { bits - ulps } else { bits + ulps };
        f64::from_bits(moved as u64)
    };
    DVec3::new(one(p.x, n.x), one(p.y, n.y), one(p.z, n.z))
}

/// Snell refraction with total internal reflection decided before any square root, and
/// no NaN possible: `None` when `sin^2` of the refracted angle reaches 1.
pub fn refract_robust(incoming: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos_i = (-incoming.dot(n)).clamp(-1.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(eta * incoming + n * (eta * cos_i - cos_t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refraction_obeys_snell() {
        let theta: f64 = 40f64.to_radians();
        let incoming = DVec3::new(theta.sin(), 0.0, -theta.cos());
        let n = DVec3::Z;
        let out = refract(incoming, n, 1.0 / 1.5).unwrap();
        assert!((out.length() - 1.0).abs() < 1e-12);
        let sin_out = out.x;
        assert!((sin_out - theta.sin() / 1.5).abs() < 1e-12);
        assert!(out.z < 0.0);
    }

    #[test]
    fn total_internal_reflection_past_the_critical_angle() {
        let critical = (1.0f64 / 1.5).asin();
        for (degrees, expect_tir) in [
            (critical.to_degrees() - 0.1, false),
            (critical.to_degrees() + 0.1, true),
        ] {
            let theta = degrees.to_radians();
            let incoming = DVec3::new(theta.sin(), 0.0, -theta.cos());
            assert_eq!(
                refract(incoming, DVec3::Z, 1.5).is_none(),
                expect_tir,
                "{degrees}"
            );
        }
    }

    #[test]
    fn the_robust_offset_is_a_few_ulps_wherever_the_point_is() {
        for scale in [1.0, 1e3, 1e5, 1e6, 1e12] {
            let p = DVec3::new(scale, -scale * 0.5, scale * 0.25);
            let moved = offset_robust(p, DVec3::Z);
            let step = moved.z - p.z;
            // 256 float32 units in the last place of p.z: between 2^-16 and 2^-15 of it.
            let relative = step / p.z;
            assert!(
                relative > 2f64.powi(-16) && relative <= 2f64.powi(-15),
                "{scale}: {relative}"
            );
            assert_eq!((moved.x, moved.y), (p.x, p.y));
        }
        // The same step as a float32 bit-pattern add, as the GPU does it.
        let p = DVec3::new(3.7, -123.25, 0.5);
        let n = DVec3::new(0.6, -0.8, 0.0);
        let moved = offset_robust(p, n);
        let gpu = |p: f32, n: f32| {
            let ulps = (256.0 * n) as i32;
            f32::from_bits((p.to_bits() as i32 + if p < 0.0 { -ulps } else { ulps }) as u32)
        };
        assert_eq!(moved.x as f32, gpu(3.7, 0.6));
        assert_eq!(moved.y as f32, gpu(-123.25, -0.8));
        // Leaving downwards from a negative coordinate moves it further from zero.
        let p = DVec3::new(0.0, -5.0, 0.0);
        assert!(offset_robust(p, -DVec3::Y).y < -5.0);
        assert!(offset_robust(p, DVec3::Y).y > -5.0);
        // Near the origin a small fixed step.
        let near = offset_robust(DVec3::ZERO, DVec3::X);
        assert_eq!(near.x, 1.0 / 65536.0);
    }

    #[test]
    fn robust_refraction_decides_total_internal_reflection_first() {
        let critical = (1.0f64 / 1.5).asin();
        for (degrees, tir) in [(critical.to_degrees() - 0.01, false), (89.999, true)] {
            let theta = f64::to_radians(degrees);
            let incoming = DVec3::new(theta.sin(), 0.0, -theta.cos());
            let out = refract_robust(incoming, DVec3::Z, 1.5);
            assert_eq!(out.is_none(), tir, "{degrees}");
            if let Some(d) = out {
                assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-9);
            }
        }
        // Grazing exactly: no NaN from rounding past 1.
        let grazing = DVec3::new(1.0, 0.0, -1e-17).normalize();
        assert!(refract_robust(grazing, DVec3::Z, 1.0 / 1.5).is_some_and(|d| d.is_finite()));
    }

    #[test]
    fn reflection_keeps_the_angle() {
        let incoming = DVec3::new(1.0, -1.0, 0.0).normalize();
        let out = reflect(incoming, DVec3::Y);
        assert!((out - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15);
    }
}
