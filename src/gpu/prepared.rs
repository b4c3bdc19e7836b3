//! A scene uploaded once to device memory, ready to be rendered any number of times, at
//! any settings, with any schedule.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::layout::{FrameParams, GpuLight, GpuMaterial, GpuSphere, GpuTriangle};
use super::schedule::FrameSpec;
use crate::scene::{Camera, Features, Material, RenderSettings, Scene, SceneEffects, Screen, View};
use crate::trace::{AMBIENT, BACKGROUND};
use crate::vk::{vk, Buffer, BufferDesc, Context, MemoryLocation, Recorder};
use crate::Result;

/// The scene's objects, materials and lights in device-local buffers, and what a frame
/// needs of the rest (camera, counts).
pub struct PreparedScene {
    /// Tells prepared scenes apart (frame resources bind one scene's buffers at a time).
    pub(super) id: u64,
    /// The context that owns the buffers: a scene renders only on the engine that made it.
    pub(super) context_id: u64,
    camera: Camera,
    screen: Screen,
    counts: SceneCounts,
    /// What the scene's materials allow, for each frame's [`Features`].
    effects: SceneEffects,
    pub(super) spheres: Arc<Buffer>,
    pub(super) triangles: Arc<Buffer>,
    pub(super) materials: Arc<Buffer>,
    pub(super) lights: Arc<Buffer>,
    /// Host wall time of the upload, staging included.
    pub upload_ms: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct SceneCounts {
    spheres: u32,
    triangles: u32,
    lights: u32,
}

fn v4(v: glam::DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

fn v3(v: glam::DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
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

/// The scene as the kernels read it. Planes and weights are computed in f64, as the CPU
/// reference computes them, then rounded; degenerate triangles are left out (never hit).
struct GpuScene {
    spheres: Vec<GpuSphere>,
    triangles: Vec<GpuTriangle>,
    materials: Vec<GpuMaterial>,
    lights: Vec<GpuLight>,
}

impl GpuScene {
    fn new(scene: &Scene) -> GpuScene {
        GpuScene {
            spheres: scene
                .spheres
                .iter()
                .map(|s| GpuSphere {
                    center_radius: v4(s.center, s.radius),
                    color: v3(s.color),
                    material: s.material as u32,
                })
                .collect(),
            triangles: scene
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
                .collect(),
            materials: scene.materials.iter().map(gpu_material).collect(),
            lights: scene
                .lights
                .iter()
                .map(|l| GpuLight {
                    position: v4(l.position, 1.0),
                    color: v4(l.color, 0.0),
                })
                .collect(),
        }
    }
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

impl PreparedScene {
    /// Uploads `scene` through staging buffers in one submission on `recorder`, rebased on
    /// its camera in f64 first: the kernels see coordinates relative to the eye, as small
    /// as the scene around it, wherever the scene sits.
    pub(super) fn upload(
        ctx: &Context,
        context_id: u64,
        recorder: &mut Recorder,
        scene: &Scene,
    ) -> Result<PreparedScene> {
        let start = Instant::now();
        let effects = SceneEffects::of(scene);
        let scene = &scene.camera_relative();
        let gpu = GpuScene::new(scene);
        let upload = |name: &str, data: &[u8]| -> Result<(Arc<Buffer>, Arc<Buffer>)> {
            let size = data.len() as u64;
            let mut staging = Buffer::new(
                ctx,
                &BufferDesc {
                    name: &format!("{name} (staging)"),
                    size,
                    usage: vk::BufferUsageFlags::TRANSFER_SRC,
                    location: MemoryLocation::CpuToGpu,
                },
            )?;
            staging.write(data)?;
            let device = Buffer::new(
                ctx,
                &BufferDesc {
                    name,
                    size,
                    usage: vk::BufferUsageFlags::STORAGE_BUFFER
                        | vk::BufferUsageFlags::TRANSFER_DST,
                    location: MemoryLocation::GpuOnly,
                },
            )?;
            Ok((Arc::new(staging), Arc::new(device)))
        };
        let uploads = [
            upload("spheres", bytemuck::cast_slice(&gpu.spheres))?,
            upload("triangles", bytemuck::cast_slice(&gpu.triangles))?,
            upload("materials", bytemuck::cast_slice(&gpu.materials))?,
            upload("lights", bytemuck::cast_slice(&gpu.lights))?,
        ];
        recorder.begin()?;
        for (staging, device) in &uploads {
            // An empty list still gets a (minimal) buffer; there is nothing to copy.
            let size = staging.size.min(device.size);
            recorder.copy(staging, 0, device, 0, size)?;
        }
        recorder.submit_and_wait()?;
        let [spheres, triangles, materials, lights] = uploads.map(|(_, device)| device);
        Ok(PreparedScene {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            context_id,
            camera: scene.camera,
            screen: scene.screen(),
            effects,
            counts: SceneCounts {
                spheres: gpu.spheres.len() as u32,
                triangles: gpu.triangles.len() as u32,
                lights: gpu.lights.len() as u32,
            },
            spheres,
            triangles,
            materials,
            lights,
            upload_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// The camera as seen at `settings`' resolution.
    pub fn view(&self, settings: &RenderSettings) -> View {
        View::new(&self.camera, self.screen, settings)
    }

    /// The uniform block of one frame at `settings`.
    /// What a frame of this scene at `settings` under `cutoff` is asked to do: the
    /// effects it calls for, its lights and its objects as uploaded (degenerate triangles
    /// dropped).
    pub fn frame(&self, settings: &RenderSettings, cutoff: f32) -> FrameSpec {
        FrameSpec {
            settings: *settings,
            features: self.effects.at(settings.depth, cutoff),
            lights: self.counts.lights,
            objects: self.counts.spheres + self.counts.triangles,
        }
    }

    /// The frame constants at `settings`, tracing to the effective depth of `features`.
    pub(super) fn frame_params(
        &self,
        settings: &RenderSettings,
        features: &Features,
    ) -> FrameParams {
        let view = self.view(settings);
        FrameParams {
            origin: v4(view.origin, 0.0),
            forward: v4(view.forward, 0.0),
            right: v4(view.right, 0.0),
            up: v4(view.up, 0.0),
            size: [
                view.width,
                view.height,
                self.counts.spheres,
                self.counts.triangles,
            ],
            counts: [self.counts.lights, features.effective_depth, 0, 0],
            constants: [
                AMBIENT as f32,
                BACKGROUND.x as f32,
                BACKGROUND.y as f32,
                BACKGROUND.z as f32,
            ],
            cutoff: [features.cutoff, 0.0, 0.0, 0.0],
        }
    }
}
