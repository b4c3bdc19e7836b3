//! Host mirrors of the GLSL data layouts in `glsl/common/layout.glsl`. Sizes are checked at
//! compile time against the std430/std140 sizes the shaders expect.

use bytemuck::{Pod, Zeroable};

use crate::scene::{Material, Scene, View};
use crate::trace::{AMBIENT, BACKGROUND};

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuSphere {
    pub center_radius: [f32; 4],
    pub color: [f32; 3],
    pub material: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuTriangle {
    pub a: [f32; 4],
    pub b: [f32; 4],
    pub c: [f32; 4],
    /// Unit normal and `d` of `P.N + d = 0`.
    pub plane: [f32; 4],
    pub color: [f32; 3],
    pub material: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuMaterial {
    /// wl, wr, wt, ks (docs/shading.md).
    pub weights: [f32; 4],
    /// shininess, refractive index, 0, 0.
    pub optics: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 4],
    pub color: [f32; 4],
}

/// The uniform block `FrameParams` (std140).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameParams {
    pub origin: [f32; 4],
    pub forward: [f32; 4],
    pub right: [f32; 4],
    pub up: [f32; 4],
    /// width, height, spheres, triangles
    pub size: [u32; 4],
    /// lights, depth, 0, 0
    pub counts: [u32; 4],
    /// ambient, background r, g, b
    pub constants: [f32; 4],
}

/// The push constants `Step`: which step of the walk a dispatch is.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Eq)]
pub struct StepParams {
    pub slot: u32,
    pub color_pos: u32,
    pub tile_start: u32,
    pub tile_pixels: u32,
    pub leaf: u32,
    /// `RayKind` of the node's ray, for the counters.
    pub ray_kind: u32,
}

/// Bytes of one hit-stack node (`Node`: three vec4).
pub const NODE_BYTES: u64 = 48;
/// Bytes of one colour-stack entry (`vec4`: colour and weight).
pub const COLOR_BYTES: u64 = 16;
/// Bytes of one frame-buffer pixel (`vec4`).
pub const PIXEL_BYTES: u64 = 16;

const _: () = assert!(std::mem::size_of::<GpuSphere>() == 32);
const _: () = assert!(std::mem::size_of::<GpuTriangle>() == 80);
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 32);
const _: () = assert!(std::mem::size_of::<GpuLight>() == 32);
const _: () = assert!(std::mem::size_of::<FrameParams>() == 112);
const _: () = assert!(std::mem::size_of::<StepParams>() == 24);
/// Bytes of the ray counters: four kinds, each a (low, high) pair of u32.
pub const RAY_COUNTER_BYTES: u64 = 32;

fn v4(v: glam::DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

fn v3(v: glam::DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// The scene as the kernels read it. Planes and weights are computed in f64, as the CPU
/// reference computes them, then rounded; degenerate triangles are left out (never hit).
pub struct GpuScene {
    pub spheres: Vec<GpuSphere>,
    pub triangles: Vec<GpuTriangle>,
    pub materials: Vec<GpuMaterial>,
    pub lights: Vec<GpuLight>,
}

impl GpuScene {
    pub fn new(scene: &Scene) -> GpuScene {
        let spheres = scene
            .spheres
            .iter()
            .map(|s| GpuSphere {
                center_radius: v4(s.center, s.radius),
                color: v3(s.color),
                material: s.material as u32,
            })
            .collect();
        let triangles = scene
            .triangles
            .iter()
            .filter(|t| !t.is_degenerate())
            .map(|t| {
                let normal = t.cross().normalize();
                let [a, b, c] = t.vertices;
                GpuTriangle {
                    a: v4(a, 0.0),
                    b: v4(b, 0.0),
                    c: v4(c, 0.0),
                    plane: v4(normal, -normal.dot(a)),
                    color: v3(t.color),
                    material: t.material as u32,
                }
            })
            .collect();
        let materials = scene.materials.iter().map(gpu_material).collect();
        let lights = scene
            .lights
            .iter()
            .map(|l| GpuLight {
                position: v4(l.position, 1.0),
                color: v4(l.color, 0.0),
            })
            .collect();
        GpuScene {
            spheres,
            triangles,
            materials,
            lights,
        }
    }

    pub fn params(&self, view: &View, depth: u32) -> FrameParams {
        FrameParams {
            origin: v4(view.origin, 0.0),
            forward: v4(view.forward, 0.0),
            right: v4(view.right, 0.0),
            up: v4(view.up, 0.0),
            size: [
                view.width,
                view.height,
                self.spheres.len() as u32,
                self.triangles.len() as u32,
            ],
            counts: [self.lights.len() as u32, depth, 0, 0],
            constants: [
                AMBIENT as f32,
                BACKGROUND.x as f32,
                BACKGROUND.y as f32,
                BACKGROUND.z as f32,
            ],
        }
    }
}

fn gpu_material(m: &Material) -> GpuMaterial {
    GpuMaterial {
        weights: [
            m.local_weight() as f32,
            m.reflected_weight() as f32,
            m.refracted_weight() as f32,
            m.specular_weight() as f32,
        ],
        optics: [m.shininess as f32, m.refraction as f32, 0.0, 0.0],
    }
}
