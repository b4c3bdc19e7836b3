//! What a scene is, in f64: the precision of the CPU reference. GPU backends convert.

use glam::DVec3;

use super::settings::RenderSettings;

/// A whole scene as the thesis format describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    /// `None` when the file has no `<Screen>` block; [`Scene::screen`] then gives the
    /// documented default.
    pub screen: Option<Screen>,
    pub lights: Vec<Light>,
    pub spheres: Vec<Sphere>,
    pub triangles: Vec<Triangle>,
    /// Numbered from 1 in the file; stored from 0 here.
    pub materials: Vec<Material>,
    /// The `<Mesh>` items (our extension): their triangles are in `triangles`, after the
    /// file's own, once their OBJ files are read (`scene::resolve_meshes`).
    pub meshes: Vec<super::mesh::Mesh>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    /// View direction; not necessarily unit length in the file.
    pub direction: DVec3,
    pub up: DVec3,
    pub right: DVec3,
    /// Distance from the eye to the image plane, in pixels of the Screen's resolution.
    pub zoom: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Screen {
    pub width: u32,
    pub height: u32,
    /// Ray-tracing depth: how many reflection/refraction levels follow the primary ray.
    pub depth: u32,
}

impl Screen {
    /// Used when a file has no `<Screen>` block (the thesis's own example has none).
    pub const DEFAULT: Screen = Screen {
        width: 800,
        height: 600,
        depth: 3,
    };
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub position: DVec3,
    pub color: DVec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
    pub color: DVec3,
    /// Index into [`Scene::materials`] (0-based).
    pub material: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub vertices: [DVec3; 3],
    pub color: DVec3,
    /// Index into [`Scene::materials`] (0-based).
    pub material: usize,
    /// Unit vertex normals, one per vertex, for smooth shading (a `<Mesh>` with
    /// `normals: smooth` whose OBJ gives them); `None` shades the triangle flat, with its
    /// geometric normal (docs/shading.md, "Smooth shading").
    pub normals: Option<[DVec3; 3]>,
}

impl Triangle {
    /// `(B - A) x (C - A)`: its direction is the triangle's normal (vertex winding decides
    /// which side), its length twice the area.
    pub fn cross(&self) -> DVec3 {
        let [a, b, c] = self.vertices;
        (b - a).cross(c - a)
    }

    /// A triangle whose area is zero, or too small against its edges to give a normal
    /// direction. It is never hit (docs/shading.md), and the parser warns about it.
    pub fn is_degenerate(&self) -> bool {
        let [a, b, c] = self.vertices;
        let longest = (b - a)
            .length_squared()
            .max((c - b).length_squared())
            .max((a - c).length_squared());
        let cross = self.cross().length();
        !(cross > 1e-12 * longest) || !cross.is_finite()
    }
}

/// The shading model's constants, with the materials they apply to.
///
/// Share of an object's colour that it shows without any light (docs/shading.md).
pub const AMBIENT: f64 = 0.1;
/// Colour of a ray that hits nothing.
pub const BACKGROUND: DVec3 = DVec3::ZERO;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Phong exponent of the highlight.
    pub shininess: u32,
    /// Strength of the highlight in percent (0..=100).
    pub specular: u32,
    /// Share of the colour taken by the mirror image, 0..=1.
    pub reflection: f64,
    /// Refractive index of the material (air outside every object is 1).
    pub refraction: f64,
    /// Share of what reflection leaves that is seen through the surface, 0..=1.
    pub transparency: f64,
}

impl Material {
    /// Weight of the reflected ray's colour.
    pub fn reflected_weight(&self) -> f64 {
        self.reflection
    }

    /// Weight of the refracted ray's colour; also the share of light a shadow ray keeps
    /// each time it crosses this material's surface.
    pub fn refracted_weight(&self) -> f64 {
        (1.0 - self.reflection) * self.transparency
    }

    /// Weight of the surface's own ambient and diffuse colour.
    pub fn local_weight(&self) -> f64 {
        (1.0 - self.reflection) * (1.0 - self.transparency)
    }

    /// The highlight's coefficient, `specular / 100`.
    pub fn specular_weight(&self) -> f64 {
        f64::from(self.specular) / 100.0
    }
}

impl Scene {
    /// The Screen block, or [`Screen::DEFAULT`] when the file has none.
    pub fn screen(&self) -> Screen {
        self.screen.unwrap_or(Screen::DEFAULT)
    }

    /// Spheres plus triangles, the meshes' included: what the tracers see.
    pub fn object_count(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }

    /// Spheres plus the file's own triangles: what the header's "Number of objects"
    /// counts (a mesh's triangles come from its OBJ file).
    pub fn file_object_count(&self) -> usize {
        self.spheres.len() + self.file_triangles().len()
    }

    /// Triangles from the meshes' OBJ files (they follow the file's own).
    pub fn mesh_triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles).sum()
    }

    /// The materials the scene file itself defines, without those the meshes' `.mtl` files
    /// brought (which follow them).
    pub fn file_materials(&self) -> &[Material] {
        let made: usize = self.meshes.iter().map(|m| m.materials).sum();
        &self.materials[..self.materials.len() - made.min(self.materials.len())]
    }

    /// The triangles the scene file itself defines, without the meshes'.
    pub fn file_triangles(&self) -> &[Triangle] {
        let own = self.triangles.len() - self.mesh_triangle_count().min(self.triangles.len());
        &self.triangles[..own]
    }

    /// The settings the file itself asks for.
    pub fn settings(&self) -> RenderSettings {
        let screen = self.screen();
        RenderSettings {
            width: screen.width,
            height: screen.height,
            depth: screen.depth,
        }
    }

    /// The same scene moved by `by`: camera, lights and objects. Renderers rebase every
    /// scene on its camera this way, in f64, before anything else, so that a scene far from
    /// the origin is traced with the small coordinates it has around the eye.
    pub fn translated(&self, by: DVec3) -> Scene {
        let mut moved = self.clone();
        moved.camera.position += by;
        for l in &mut moved.lights {
            l.position += by;
        }
        for s in &mut moved.spheres {
            s.center += by;
        }
        for t in &mut moved.triangles {
            t.vertices = t.vertices.map(|v| v + by);
        }
        moved
    }

    /// The scene with the camera at the origin (see [`Scene::translated`]).
    pub fn camera_relative(&self) -> Scene {
        self.translated(-self.camera.position)
    }

    /// Axis-aligned bounds of all objects, or `None` for a scene without objects.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let sphere_boxes = self.spheres.iter().map(|s| {
            (
                s.center - DVec3::splat(s.radius),
                s.center + DVec3::splat(s.radius),
            )
        });
        let triangle_boxes = self.triangles.iter().map(|t| {
            let [a, b, c] = t.vertices;
            (a.min(b).min(c), a.max(b).max(c))
        });
        sphere_boxes
            .chain(triangle_boxes)
            .reduce(|(lo, hi), (l, h)| (lo.min(l), hi.max(h)))
    }
}
