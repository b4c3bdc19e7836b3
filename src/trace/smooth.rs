//! Smooth shading (docs/shading.md, "Smooth shading"): the normal that light and mirrors
//! see at a hit on a triangle with vertex normals, and the point its shadow rays leave
//! from. The geometric surface still decides which side a ray is on and where secondary
//! rays start, so the robust offsets keep their guarantee. The float32/float64 twin is
//! `shade_at` and its helpers in glsl/common/smooth.glsl.

use glam::DVec3;

use super::optics::reflect;

/// How a hit is shaded: the geometric normal on the side the ray arrived on, the shading
/// normal on that same side, and the point shadow rays leave from. Flat hits have
/// `normal == facing` and `light_point` the hit point itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shade {
    pub facing: DVec3,
    pub normal: DVec3,
    pub light_point: DVec3,
    /// The shading normal differs from the geometric one: reflected and refracted rays are
    /// checked against the geometric surface.
    pub smooth: bool,
}

impl Shade {
    /// A hit shaded with its geometric normal `facing` (already on the ray's side).
    pub fn flat(point: DVec3, facing: DVec3) -> Shade {
        Shade {
            facing,
            normal: facing,
            light_point: point,
            smooth: false,
        }
    }

    /// The shade at `point` on the triangle `vertices` with unit vertex `normals`, for a
    /// ray along `direction` that meets the triangle's geometric normal `facing` from its
    /// side (`direction.facing < 0`).
    ///
    /// - The shading normal is the vertex normals weighted by `point`'s barycentric
    ///   coordinates, renormalised, and put on `facing`'s side (a mesh whose normals point
    ///   against its winding is shaded as one whose normals agree with it).
    /// - Where the ray would meet that normal from behind (near a silhouette, where the
    ///   interpolated normal turns away from the eye), or the weights give no direction,
    ///   the hit is shaded flat.
    /// - Shadow rays leave from Hanika's point ("Hacking the Shadow Terminator", Ray
    ///   Tracing Gems II, 2021): `point` moved, vertex by vertex and by the same weights,
    ///   up to the plane tangent to the vertex normal there, never below the geometric
    ///   surface. On a coarse sphere that point lies on the sphere the normals describe,
    ///   so the facets next to a lit one no longer shadow it.
    pub fn smooth(
        point: DVec3,
        direction: DVec3,
        facing: DVec3,
        vertices: [DVec3; 3],
        normals: [DVec3; 3],
    ) -> Shade {
        let w = barycentric(point, vertices);
        let interpolated = w.x * normals[0] + w.y * normals[1] + w.z * normals[2];
        if !(interpolated.length_squared() > 0.0) {
            return Shade::flat(point, facing);
        }
        let side = if interpolated.dot(facing) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let normal = side * interpolated.normalize();
        if !(direction.dot(normal) < 0.0) {
            return Shade::flat(point, facing);
        }
        let mut light_point = point;
        for k in 0..3 {
            let n = side * normals[k];
            // How far the tangent plane at vertex k lies above the point, along n; only
            // upwards (a concave corner would pull the point below the surface).
            let rise = (vertices[k] - point).dot(n).max(0.0);
            light_point += w[k] * rise * n;
        }
        Shade {
            facing,
            normal,
            light_point,
            smooth: true,
        }
    }

    /// The mirror direction about the shading normal, or about the geometric one where the
    /// shading normal would send it through the surface.
    pub fn mirror(&self, direction: DVec3) -> DVec3 {
        let mirrored = reflect(direction, self.normal);
        if self.smooth && !(mirrored.dot(self.facing) > 0.0) {
            reflect(direction, self.facing)
        } else {
            mirrored
        }
    }

    /// The transmitted direction by `refract` (the thesis's Snell or the robust one) about
    /// the shading normal, with `eta`: `Ok(direction)` into the surface, or `Err(mirror)`
    /// on total internal reflection. Where the shading normal would keep the ray on the
    /// side it came from, the geometric normal decides instead.
    pub fn transmit(
        &self,
        direction: DVec3,
        eta: f64,
        refract: impl Fn(DVec3, DVec3, f64) -> Option<DVec3>,
    ) -> Result<DVec3, DVec3> {
        match refract(direction, self.normal, eta) {
            None => Err(self.mirror(direction)),
            Some(t) if !self.smooth || t.dot(self.facing) < 0.0 => Ok(t),
            Some(_) => refract(direction, self.facing, eta).ok_or(reflect(direction, self.facing)),
        }
    }
}

/// The barycentric weights of `p` (in the triangle's plane) for the vertices `a, b, c`:
/// the areas of the triangles `p` makes with the opposite edges, over the whole one's.
pub fn barycentric(p: DVec3, [a, b, c]: [DVec3; 3]) -> DVec3 {
    let n = (b - a).cross(c - a);
    let whole = n.length_squared();
    let wa = (c - b).cross(p - b).dot(n) / whole;
    let wb = (a - c).cross(p - c).dot(n) / whole;
    DVec3::new(wa, wb, 1.0 - wa - wb)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [DVec3; 3] = [DVec3::ZERO, DVec3::X, DVec3::Y];

    #[test]
    fn barycentric_weights_give_the_corners_and_the_centre() {
        for (k, &v) in TRI.iter().enumerate() {
            let w = barycentric(v, TRI);
            assert!((w[k] - 1.0).abs() < 1e-15 && (w.element_sum() - 1.0).abs() < 1e-15);
        }
        let w = barycentric(DVec3::new(1.0, 1.0, 0.0) / 3.0, TRI);
        assert!(
            (w - DVec3::splat(1.0 / 3.0)).abs().max_element() < 1e-15,
            "{w}"
        );
    }

    /// A triangle cut from the unit sphere's octant, with the sphere's normals: the shading
    /// normal at its centre points at the centre's direction, and Hanika's point lies on
    /// the sphere's side of the facet, between the facet and the sphere.
    #[test]
    fn on_a_facet_of_a_sphere_the_normal_and_the_light_point_are_the_spheres() {
        let v = [DVec3::X, DVec3::Y, DVec3::Z];
        let centre = (v[0] + v[1] + v[2]) / 3.0;
        let facing = DVec3::ONE.normalize();
        let shade = Shade::smooth(centre, -facing, facing, v, v);
        assert!(
            (shade.normal - facing).length() < 1e-15,
            "{:?}",
            shade.normal
        );
        let height = shade.light_point.length();
        assert!(
            height > centre.length() && height <= 1.0 + 1e-12,
            "{height}"
        );
        // At a vertex the point is the vertex itself (its tangent plane passes through it).
        let corner = Shade::smooth(DVec3::X, -facing, facing, v, v);
        assert!((corner.light_point - DVec3::X).length() < 1e-15);
        assert!((corner.normal - DVec3::X).length() < 1e-15);
    }

    #[test]
    fn normals_against_the_winding_are_turned_to_the_rays_side() {
        let up = DVec3::Z;
        let shade = Shade::smooth(DVec3::new(0.25, 0.25, 0.0), -up, up, TRI, [-up, -up, -up]);
        assert_eq!(shade.normal, up);
        assert_eq!(
            shade.light_point,
            DVec3::new(0.25, 0.25, 0.0),
            "flat normals: no rise"
        );
    }

    #[test]
    fn a_normal_the_ray_meets_from_behind_shades_the_hit_flat() {
        let up = DVec3::Z;
        let tilted = DVec3::new(1.0, 0.0, 0.2).normalize();
        let p = DVec3::new(0.25, 0.25, 0.0);
        // Grazing the facet from -x: the tilted normal faces away from the ray.
        let direction = DVec3::new(1.0, 0.0, -0.05).normalize();
        let shade = Shade::smooth(p, direction, up, TRI, [tilted; 3]);
        assert_eq!(shade, Shade::flat(p, up));
    }

    #[test]
    fn mirrors_and_transmissions_stay_on_the_geometric_side() {
        let up = DVec3::Z;
        let p = DVec3::new(0.25, 0.25, 0.0);
        // A normal tilted by 60 degrees: straight down, the mirror about it would go
        // under the surface, so the geometric normal mirrors the ray.
        let steep = DVec3::new(0.75f64.sqrt(), 0.0, 0.5);
        let direction = -up;
        let shade = Shade::smooth(p, direction, up, TRI, [steep; 3]);
        assert!(shade.smooth);
        assert!(reflect(direction, steep).z < 0.0, "the case bends");
        let mirrored = shade.mirror(direction);
        assert!(mirrored.z > 0.0);
        assert_eq!(mirrored, reflect(direction, up));
        // Straight down through glass: a gently tilted normal's refraction goes down.
        let tilted = DVec3::new(0.6, 0.0, 0.8);
        let down = -up;
        let glass = Shade::smooth(p, down, up, TRI, [tilted; 3]);
        let t = glass
            .transmit(down, 1.0 / 1.5, super::super::optics::refract)
            .unwrap();
        assert!(t.z < 0.0);
    }
}
