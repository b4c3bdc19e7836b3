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

/// How far a secondary or shadow ray starts off the surface at `point`, along the normal,
/// so that it does not find the surface it leaves: `1e-4 max(1, |point|_inf)`.
pub fn offset(point: DVec3) -> f64 {
    1e-4 * point.abs().max_element().max(1.0)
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
    fn reflection_keeps_the_angle() {
        let incoming = DVec3::new(1.0, -1.0, 0.0).normalize();
        let out = reflect(incoming, DVec3::Y);
        assert!((out - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15);
    }
}
