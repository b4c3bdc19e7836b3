//! The CPU reference tracer: the thesis's recursive algorithm (SPEC section 1) in f64,
//! following docs/shading.md to the letter. It is the ground truth every GPU backend is
//! tested against. Parallel over rows with rayon; each pixel depends only on the scene, so
//! the output is the same bytes on every run and any thread count.

pub mod intersect;
pub mod optics;
pub mod smooth;

use glam::DVec3;
use rayon::prelude::*;

use crate::bvh::{Accel, BoxRay, Bvh};
use crate::image::Image;
use crate::render::{RayCounts, RayStats, Rendered, Renderer};
use crate::scene::{check_cutoff, check_samples, pixel_sample, traced_weight, DEFAULT_CUTOFF};
use crate::scene::{IntersectMethod, Numerics, OffsetMethod};
use crate::scene::{Material, RenderSettings, Scene, AMBIENT, BACKGROUND};
use intersect::{
    sphere_crossings, sphere_crossings_robust, sphere_nearest, sphere_nearest_robust,
    sphere_normal, sphere_point, sphere_roots, triangle_point, PlaneTriangle, RayShear,
};
use optics::{offset, offset_robust, reflect, refract, refract_robust, Ray};
use smooth::Shade;

/// Whether `ray`, starting on the surface of the sphere centred at `center`, leaves it
/// outwards.
fn leaves_outward(ray: &Ray, center: DVec3) -> bool {
    ray.direction.dot(ray.origin - center) >= 0.0
}

/// The share of its length by which a robust shadow ray stops short of its light.
pub const SHADOW_EPSILON: f64 = 1.0 / crate::constants::OFFSET_DIVISOR as f64;

/// The CPU reference as a [`Renderer`]: f64, on every core (rayon), with the numerical
/// methods it is given (robust by default) and a contribution cutoff (default
/// [`DEFAULT_CUTOFF`]).
#[derive(Debug, Clone, Copy)]
pub struct CpuReference {
    pub numerics: Numerics,
    /// Rays whose float32 path weight is below it are not traced ([`traced_weight`]).
    pub cutoff: f32,
    /// Samples per pixel (`scene::pixel_sample`): 1 traces each pixel's centre.
    pub samples: u32,
    /// The bounding volume hierarchy (the default), or brute force.
    pub accel: Accel,
}

impl Default for CpuReference {
    fn default() -> Self {
        CpuReference {
            numerics: Numerics::default(),
            cutoff: DEFAULT_CUTOFF,
            samples: 1,
            accel: Accel::Bvh,
        }
    }
}

impl Renderer for CpuReference {
    fn describe(&self) -> String {
        format!(
            "cpu (f64 reference, {} threads)",
            rayon::current_num_threads()
        )
    }

    fn render(&mut self, scene: &Scene, settings: &RenderSettings) -> crate::Result<Rendered> {
        settings.check()?;
        check_cutoff(self.cutoff)?;
        check_samples(self.samples)?;
        let (image, rays) = render_with(scene, settings, *self, &|| {});
        // Rows past the process's deadline were left black: report the timeout instead.
        crate::error::check_deadline("rendering on the CPU")?;
        Ok(Rendered { image, rays })
    }
}

/// What a frame will cost the CPU reference, from a small sample of it rendered now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The sample: the same view and depth at about 4096 pixels.
    pub sample: RenderSettings,
    pub sample_seconds: f64,
    /// The sample's time and rays scaled by the ratio of pixels.
    pub seconds: f64,
    pub rays: RayCounts,
}

/// Estimates the CPU reference's cost of `scene` at `settings` by rendering the same view at
/// about 4096 pixels (the faster of two runs) and scaling by the pixel count.
pub fn estimate(scene: &Scene, settings: &RenderSettings, reference: CpuReference) -> Estimate {
    let pixels = settings.pixel_count() as f64;
    let scale = (4096.0 / pixels).sqrt().min(1.0);
    let side = |n: u32| ((f64::from(n) * scale).round() as u32).max(1);
    let sample = RenderSettings {
        width: side(settings.width),
        height: side(settings.height),
        depth: settings.depth,
    };
    let (mut best, mut rays) = (f64::INFINITY, RayCounts::default());
    for _ in 0..2 {
        let start = std::time::Instant::now();
        let (_, counts) = render_with(scene, &sample, reference, &|| {});
        best = best.min(start.elapsed().as_secs_f64());
        rays = counts.total();
    }
    let factor = pixels / sample.pixel_count() as f64;
    let scaled = |n: u64| (n as f64 * factor).round() as u64;
    Estimate {
        sample,
        sample_seconds: best,
        seconds: best * factor,
        rays: RayCounts {
            primary: settings.pixel_count() as u64,
            shadow: scaled(rays.shadow),
            reflected: scaled(rays.reflected),
            refracted: scaled(rays.refracted),
        },
    }
}

/// Renders `scene` at `settings` on the CPU, with the robust methods and the default
/// cutoff.
pub fn render(scene: &Scene, settings: &RenderSettings) -> Image {
    render_counted(scene, settings).0
}

/// Renders `scene` and counts the rays traced, with the robust methods and the default
/// cutoff.
pub fn render_counted(scene: &Scene, settings: &RenderSettings) -> (Image, RayStats) {
    render_with(scene, settings, CpuReference::default(), &|| {})
}

/// Renders `scene` with the methods, cutoff and samples of `reference`, calling `row_done` (from
/// any thread) as each row is finished. The scene is rebased on its camera first (in
/// f64), so that the picture does not depend on where the scene sits.
pub fn render_with(
    scene: &Scene,
    settings: &RenderSettings,
    reference: CpuReference,
    row_done: &(dyn Fn() + Sync),
) -> (Image, RayStats) {
    let (image, rays, _) = render_reporting(scene, settings, reference, row_done);
    (image, rays)
}

/// As [`render_with`], also returning what the tracer's BVH is and cost to build (`None`
/// for brute force), for a report. Past the process's deadline ([`crate::deadline`]) the
/// remaining rows are left black: a caller that has one checks it before using the image.
pub fn render_reporting(
    scene: &Scene,
    settings: &RenderSettings,
    reference: CpuReference,
    row_done: &(dyn Fn() + Sync),
) -> (Image, RayStats, Option<crate::bvh::BvhStats>) {
    let rebased = scene.camera_relative();
    let tracer = Tracer::new(&rebased, settings.depth, reference.numerics)
        .with_cutoff(reference.cutoff)
        .with_accel(reference.accel);
    let view = rebased.view(settings);
    let mut image = Image::new(settings.width, settings.height);
    let counts = image
        .pixels
        .par_chunks_mut(settings.width as usize)
        .enumerate()
        .map(|(y, row)| {
            let mut counts = RayStats::default();
            // Past the command's deadline the rows are left black: the caller checks the
            // deadline and reports the timeout instead of the image.
            if crate::deadline::process_deadline_passed() {
                row_done();
                return counts;
            }
            for (x, pixel) in row.iter_mut().enumerate() {
                let (x, y) = (x as u32, y as u32);
                let mut c = DVec3::ZERO;
                for index in 0..reference.samples {
                    let sample = pixel_sample(reference.samples, index, x, y);
                    let ray = Ray {
                        origin: view.origin,
                        direction: view.sample_direction(x, y, sample.x, sample.y),
                    };
                    counts.level_mut(0).primary += 1;
                    c += sample.weight * tracer.trace(&ray, 0, &mut counts);
                }
                *pixel = [c.x as f32, c.y as f32, c.z as f32];
            }
            row_done();
            counts
        })
        .reduce(RayStats::default, RayStats::merge);
    (image, counts.trimmed(), tracer.bvh().map(|b| b.stats))
}

/// An object of the scene: a sphere by index, or a triangle by its slot in the tracer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Object {
    Sphere(usize),
    Triangle(usize),
}

/// A surface point found by a ray.
struct Hit {
    object: Object,
    point: DVec3,
    /// Unit geometric normal: outward for spheres, by vertex winding for triangles.
    normal: DVec3,
    color: DVec3,
    material: Material,
    /// A smooth triangle's vertices and vertex normals.
    smooth: Option<([DVec3; 3], [DVec3; 3])>,
}

/// The scene prepared for tracing: triangle planes computed once, degenerate ones dropped,
/// and the bounding volume hierarchy over the objects when one is asked for.
pub struct Tracer<'a> {
    scene: &'a Scene,
    triangles: Vec<(PlaneTriangle, usize)>,
    depth: u32,
    numerics: Numerics,
    cutoff: f32,
    bvh: Option<Bvh>,
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene, depth: u32, numerics: Numerics) -> Self {
        let triangles = scene
            .triangles
            .iter()
            .enumerate()
            .filter_map(|(i, t)| PlaneTriangle::new(t).map(|p| (p, i)))
            .collect();
        Tracer {
            scene,
            triangles,
            depth,
            numerics,
            cutoff: 0.0,
            bvh: None,
        }
    }

    /// Finds hits with `accel`: the tree is built here, over the scene the tracer traces
    /// (default: brute force, every object for every ray).
    pub fn with_accel(mut self, accel: Accel) -> Self {
        self.bvh = match accel {
            Accel::Bvh => Some(Bvh::of_scene(self.scene)),
            Accel::None => None,
        };
        self
    }

    /// The tracer's tree, when it has one.
    pub fn bvh(&self) -> Option<&Bvh> {
        self.bvh.as_ref()
    }

    /// The object numbered `o` (spheres, then the triangles that can be hit).
    fn object(&self, o: u32) -> Object {
        let spheres = self.scene.spheres.len();
        let o = o as usize;
        if o < spheres {
            Object::Sphere(o)
        } else {
            Object::Triangle(o - spheres)
        }
    }

    fn object_count(&self) -> u32 {
        (self.scene.spheres.len() + self.triangles.len()) as u32
    }

    /// Traces no ray whose float32 path weight is below `cutoff` (default 0: every ray).
    pub fn with_cutoff(mut self, cutoff: f32) -> Self {
        self.cutoff = cutoff;
        self
    }

    /// The colour seen along `ray`, which is at tree level `level` (0 = primary) with
    /// path weight 1; the shadow, reflected and refracted rays it spawns are added to
    /// `counts`.
    pub fn trace(&self, ray: &Ray, level: u32, counts: &mut RayStats) -> DVec3 {
        self.trace_from(ray, None, level, 1.0, counts)
    }

    /// As [`Tracer::trace`], for a ray that leaves the surface of `leaving`, with the
    /// float32 weight `path` along its path (which only the cutoff reads).
    fn trace_from(
        &self,
        ray: &Ray,
        leaving: Option<Object>,
        level: u32,
        path: f32,
        counts: &mut RayStats,
    ) -> DVec3 {
        let Some(hit) = self.nearest(ray, leaving) else {
            return BACKGROUND;
        };
        let m = hit.material;
        // The side of the surface the ray arrived on.
        let facing = if ray.direction.dot(hit.normal) < 0.0 {
            hit.normal
        } else {
            -hit.normal
        };
        let shade = match hit.smooth {
            Some((vertices, normals)) => {
                Shade::smooth(hit.point, ray.direction, facing, vertices, normals)
            }
            None => Shade::flat(hit.point, facing),
        };
        let (diffuse, specular) =
            self.direct_light(&hit, &shade, ray.direction, counts.level_mut(level));
        let mut color = m.local_weight() * (AMBIENT * hit.color + diffuse) + specular;
        if level < self.depth {
            let spawned = |weight: f64| traced_weight(path, weight as f32, self.cutoff);
            if let Some(weight) = spawned(m.reflected_weight()) {
                let reflected = Ray {
                    origin: self.leave(hit.point, facing),
                    direction: shade.mirror(ray.direction).normalize(),
                };
                counts.level_mut(level + 1).reflected += 1;
                color += m.reflected_weight()
                    * self.trace_from(&reflected, Some(hit.object), level + 1, weight, counts);
            }
            if let Some(weight) = spawned(m.refracted_weight()) {
                let entering = ray.direction.dot(hit.normal) < 0.0;
                let eta = if entering {
                    1.0 / m.refraction
                } else {
                    m.refraction
                };
                // Total internal reflection sends the transmitted share along the mirror
                // direction, from the side the ray came from.
                let snell = match self.numerics.intersect {
                    IntersectMethod::Thesis => refract,
                    IntersectMethod::Robust => refract_robust,
                };
                let continued = match shade.transmit(ray.direction, eta, snell) {
                    Ok(direction) => Ray {
                        origin: self.leave(hit.point, -facing),
                        direction: direction.normalize(),
                    },
                    Err(mirrored) => Ray {
                        origin: self.leave(hit.point, facing),
                        direction: mirrored.normalize(),
                    },
                };
                counts.level_mut(level + 1).refracted += 1;
                color += m.refracted_weight()
                    * self.trace_from(&continued, Some(hit.object), level + 1, weight, counts);
            }
        }
        color
    }

    /// Diffuse (already times the object colour) and specular light from every light at
    /// `hit`, each scaled by what reaches it through transparent occluders.
    fn direct_light(
        &self,
        hit: &Hit,
        shade: &Shade,
        incoming: DVec3,
        counts: &mut RayCounts,
    ) -> (DVec3, DVec3) {
        let m = hit.material;
        let mirrored = reflect(incoming, shade.normal);
        // Shadow rays leave from the point the shading normals imply (the hit point itself
        // on a flat surface), on the geometric surface's side.
        let origin = self.leave(shade.light_point, shade.facing);
        let mut diffuse = DVec3::ZERO;
        let mut specular = DVec3::ZERO;
        for light in &self.scene.lights {
            let to_light = light.position - shade.light_point;
            let distance = to_light.length();
            if !(distance > 0.0) {
                continue;
            }
            let l = to_light / distance;
            let cosine = shade.normal.dot(l);
            if cosine <= 0.0 {
                continue;
            }
            let shadow = Ray {
                origin,
                direction: l,
            };
            counts.shadow += 1;
            let reach = self.shadow_reach(origin, light.position);
            let kept = self.transmission(&shadow, reach, Some(hit.object));
            if kept == 0.0 {
                continue;
            }
            diffuse += kept * cosine * hit.color * light.color;
            let highlight = mirrored.dot(l);
            if m.specular > 0 && highlight > 0.0 {
                specular +=
                    kept * m.specular_weight() * highlight.powi(m.shininess as i32) * light.color;
            }
        }
        (diffuse, specular)
    }

    /// Where a ray that leaves the surface at `p` towards the side `n` points to starts.
    fn leave(&self, p: DVec3, n: DVec3) -> DVec3 {
        match self.numerics.offset {
            OffsetMethod::Thesis => p + offset(p) * n,
            OffsetMethod::Robust => offset_robust(p, n),
        }
    }

    /// How far a shadow ray from `origin` goes towards the light at `light`: short of it
    /// by the thesis's offset there, or by a relative 1e-4 of the distance.
    fn shadow_reach(&self, origin: DVec3, light: DVec3) -> f64 {
        let distance = (light - origin).length();
        match self.numerics.offset {
            OffsetMethod::Thesis => distance - offset(light),
            OffsetMethod::Robust => distance * (1.0 - SHADOW_EPSILON),
        }
    }

    /// Share of light that travels along `ray` for `reach` units: each surface crossed
    /// keeps the refracted weight of its material, so opaque surfaces stop it. The
    /// crossings are multiplied in object order whatever order the tree finds them in, so
    /// the product is the same bits as brute force's; an opaque crossing ends the query.
    fn transmission(&self, ray: &Ray, reach: f64, leaving: Option<Object>) -> f64 {
        let shear = RayShear::new(ray);
        // The transparent crossings, (object, factor); brute force finds them in object
        // order, the tree in its own, which the sort below undoes.
        let mut crossed: Vec<(u32, f64)> = Vec::new();
        let mut opaque = false;
        let mut visit = |o: u32, limit: &mut f64| {
            let factor = self.crossing_factor(ray, &shear, o, reach, leaving);
            if factor == 0.0 {
                opaque = true;
                // Nothing more can change the answer: end the search.
                *limit = -1.0;
            } else if factor != 1.0 {
                crossed.push((o, factor));
            }
        };
        match &self.bvh {
            Some(bvh) => bvh.traverse(&BoxRay::new(ray.origin, ray.direction), reach, visit),
            None => {
                let mut limit = reach;
                for o in 0..self.object_count() {
                    visit(o, &mut limit);
                    if limit < 0.0 {
                        break;
                    }
                }
            }
        }
        if opaque {
            return 0.0;
        }
        crossed.sort_unstable_by_key(|&(o, _)| o);
        let mut kept = 1.0;
        for (_, factor) in crossed {
            kept *= factor;
            if kept == 0.0 {
                return 0.0;
            }
        }
        kept
    }

    /// What crossing object `o` leaves of a shadow ray's light within `reach`: its
    /// material's refracted weight once per crossing (1 when it is not crossed).
    fn crossing_factor(
        &self,
        ray: &Ray,
        shear: &RayShear,
        o: u32,
        reach: f64,
        leaving: Option<Object>,
    ) -> f64 {
        let materials = &self.scene.materials;
        let robust = self.numerics.intersect == IntersectMethod::Robust;
        match self.object(o) {
            Object::Sphere(i) => {
                let s = &self.scene.spheres[i];
                let crossings = if robust && leaving == Some(Object::Sphere(i)) {
                    // Leaving a sphere outwards crosses it no more; inwards, once, at the
                    // far side (convexity, not arithmetic, decides).
                    match sphere_roots(ray, s.center, s.radius) {
                        Some((_, far)) if !leaves_outward(ray, s.center) => {
                            u32::from(far > 0.0 && far < reach)
                        }
                        _ => 0,
                    }
                } else if robust {
                    sphere_crossings_robust(ray, s.center, s.radius, reach)
                } else {
                    sphere_crossings(ray, s.center, s.radius, reach)
                };
                if crossings == 0 {
                    1.0
                } else {
                    materials[s.material]
                        .refracted_weight()
                        .powi(crossings as i32)
                }
            }
            Object::Triangle(slot) => {
                let (plane, index) = &self.triangles[slot];
                let t = self.triangle_t(ray, shear, slot, plane, leaving);
                if t.is_some_and(|t| t < reach) {
                    materials[self.scene.triangles[*index].material].refracted_weight()
                } else {
                    1.0
                }
            }
        }
    }

    /// Where `ray` meets the triangle in `slot`, by the render's method: with the robust
    /// one, never the triangle the ray leaves (a ray leaving a plane never meets it again)
    /// and never a plane behind the ray.
    fn triangle_t(
        &self,
        ray: &Ray,
        shear: &RayShear,
        slot: usize,
        plane: &PlaneTriangle,
        leaving: Option<Object>,
    ) -> Option<f64> {
        match self.numerics.intersect {
            IntersectMethod::Thesis => plane.intersect(ray),
            IntersectMethod::Robust => {
                if leaving == Some(Object::Triangle(slot)) || plane.behind(ray) {
                    None
                } else {
                    shear.triangle(&plane.vertices).map(|(t, _)| t)
                }
            }
        }
    }

    /// Where `ray` first meets object `o` at t > 0, by the render's method (see
    /// [`Tracer::nearest`] for what the robust methods do with the object left).
    fn object_t(
        &self,
        ray: &Ray,
        shear: &RayShear,
        o: u32,
        leaving: Option<Object>,
    ) -> Option<f64> {
        let robust = self.numerics.intersect == IntersectMethod::Robust;
        match self.object(o) {
            Object::Sphere(i) => {
                let s = &self.scene.spheres[i];
                if robust && leaving == Some(Object::Sphere(i)) {
                    match sphere_roots(ray, s.center, s.radius) {
                        Some((_, far)) if !leaves_outward(ray, s.center) && far > 0.0 => Some(far),
                        _ => None,
                    }
                } else if robust {
                    sphere_nearest_robust(ray, s.center, s.radius)
                } else {
                    sphere_nearest(ray, s.center, s.radius)
                }
            }
            Object::Triangle(slot) => {
                let (plane, _) = &self.triangles[slot];
                self.triangle_t(ray, shear, slot, plane, leaving)
            }
        }
    }

    /// The nearest hit along `ray` at t > 0; on equal t the object listed first wins
    /// (spheres before triangles, each in file order).
    ///
    /// With the robust methods, the object the ray leaves (`leaving`) is never found again
    /// where geometry says it cannot be: a triangle not at all, a sphere left outwards not
    /// at all, a sphere left inwards only at its far side. Self-intersection ("acne") is
    /// then impossible for that object, whatever the rounding.
    fn nearest(&self, ray: &Ray, leaving: Option<Object>) -> Option<Hit> {
        let scene = self.scene;
        let robust = self.numerics.intersect == IntersectMethod::Robust;
        let shear = RayShear::new(ray);
        // (t, object number): the lower number wins at equal t, whatever order the tree
        // visits objects in.
        let mut best: Option<(f64, u32)> = None;
        let mut consider = |o: u32, limit: &mut f64| {
            if let Some(t) = self.object_t(ray, &shear, o, leaving) {
                if best.is_none_or(|(bt, bo)| t < bt || (t == bt && o < bo)) {
                    best = Some((t, o));
                    *limit = t;
                }
            }
        };
        match &self.bvh {
            Some(bvh) => bvh.traverse(
                &BoxRay::new(ray.origin, ray.direction),
                f64::INFINITY,
                consider,
            ),
            None => {
                let mut limit = f64::INFINITY;
                for o in 0..self.object_count() {
                    consider(o, &mut limit);
                }
            }
        }
        let (t, o) = best?;
        let (index, is_sphere) = match self.object(o) {
            Object::Sphere(i) => (i, true),
            Object::Triangle(slot) => (slot, false),
        };
        Some(if is_sphere {
            let s = &scene.spheres[index];
            // The robust point lies on the sphere; the thesis's is where the ray says.
            let point = if robust {
                sphere_point(ray, t, s.center, s.radius)
            } else {
                ray.at(t)
            };
            Hit {
                object: Object::Sphere(index),
                point,
                normal: sphere_normal(point, s.center, ray.direction),
                color: s.color,
                material: scene.materials[s.material],
                smooth: None,
            }
        } else {
            let (plane, original) = &self.triangles[index];
            let tri = &scene.triangles[*original];
            let point = match robust.then(|| shear.triangle(&plane.vertices)).flatten() {
                Some((_, weights)) => triangle_point(&plane.vertices, weights),
                None => ray.at(t),
            };
            Hit {
                object: Object::Triangle(index),
                point,
                normal: plane.normal,
                color: tri.color,
                material: scene.materials[tri.material],
                smooth: tri.normals.map(|n| (tri.vertices, n)),
            }
        })
    }
}
