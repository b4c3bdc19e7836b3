//! A scene uploaded once to device memory, ready to be rendered any number of times, at
//! any settings, with any schedule.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::layout::{Binding, Precision, SceneMemory};
use super::schedule::{FrameSpec, KernelShape};
use crate::bvh::{Accel, Bvh, BvhStats};
use crate::constants::LEAF_OF_TRIANGLES;
use crate::scene::{Camera, Features, RenderSettings, Scene, SceneEffects, Screen, View};
use crate::vk::{vk, Buffer, BufferDesc, Context, DescriptorKind, MemoryLocation, Recorder};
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
    /// The precision of the uploaded buffers, which the kernels must compute in.
    pub precision: Precision,
    /// Where the kernels read the scene's arrays: the kernel variants and pipeline layout
    /// its frames take.
    pub memory: SceneMemory,
    pub(super) spheres: Arc<Buffer>,
    pub(super) triangles: Arc<Buffer>,
    pub(super) materials: Arc<Buffer>,
    pub(super) lights: Arc<Buffer>,
    /// The flattened BVH: its nodes, then an entry per object of its leaves
    /// (`walk_entries`); a minimal buffer that no kernel reads when the scene is prepared
    /// for brute force.
    pub(super) bvh_entries: Arc<Buffer>,
    /// The smooth triangles' vertex normals (`VertexNormals`, one per triangle uploaded);
    /// one flat entry when no triangle is smooth.
    pub(super) vertex_normals: Arc<Buffer>,
    /// How frames of this scene find hits.
    pub accel: Accel,
    /// The kernel shape that suits the device it was uploaded to.
    shape: KernelShape,
    /// The tree's size and build time, when it has one.
    pub bvh: Option<BvhStats>,
    /// Host wall time of the upload, staging included (the BVH's build is not).
    pub upload_ms: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct SceneCounts {
    spheres: u32,
    triangles: u32,
    lights: u32,
}

/// The scene's buffers as the kernels read them at one precision, and its counts.
struct SceneBytes {
    spheres: Vec<u8>,
    triangles: Vec<u8>,
    materials: Vec<u8>,
    lights: Vec<u8>,
    vertex_normals: Vec<u8>,
    /// `walk_entries`; empty without a tree.
    bvh_entries: Vec<u8>,
    counts: SceneCounts,
}

/// What a frame's uniform block is made of, whatever the precision.
struct FrameValues {
    view: View,
    counts: SceneCounts,
    effective_depth: u32,
    samples: u32,
    cutoff: f32,
}

/// The scene and frame uploads at one precision (`$real` for GLSL's `real`), from the
/// f64 scene: planes and weights are computed in f64, as the CPU reference computes them,
/// then rounded; degenerate triangles are left out (never hit).
macro_rules! uploads_at {
    ($module:ident, $real:ty) => {
        mod $module {
            use super::{walk_entries, FrameValues, SceneBytes, SceneCounts};
            use crate::bvh::Bvh;
            use crate::gpu::layout::$module::{
                FrameParams, GpuLight, GpuMaterial, GpuSphere, GpuTriangle, GpuVertexNormals,
            };
            use crate::scene::{Material, Scene};
            use crate::scene::{AMBIENT, BACKGROUND};
            use glam::DVec3;

            fn v4(v: DVec3, w: f64) -> [$real; 4] {
                [v.x as $real, v.y as $real, v.z as $real, w as $real]
            }

            fn v3(v: DVec3) -> [$real; 3] {
                [v.x as $real, v.y as $real, v.z as $real]
            }

            fn material(m: &Material) -> GpuMaterial {
                GpuMaterial {
                    weights: [
                        m.local_weight() as $real,
                        m.reflected_weight() as $real,
                        m.refracted_weight() as $real,
                        m.specular_weight() as $real,
                    ],
                    optics: [m.shininess as $real, m.refraction as $real, 0.0, 0.0],
                }
            }

            /// The tree's entries (`walk_entries`) with the float32 shapes of the uploaded
            /// objects: the same values (in float64, rounded; the f64 kernels read only
            /// the object numbers).
            fn entries(
                bvh: &Bvh,
                spheres: &[GpuSphere],
                triangles: &[GpuTriangle],
                materials: &[GpuMaterial],
            ) -> Vec<u8> {
                let sphere_shapes: Vec<[f32; 4]> = spheres
                    .iter()
                    .map(|s| s.center_radius.map(|x| x as f32))
                    .collect();
                let triangle_shapes: Vec<[[f32; 4]; 4]> = triangles
                    .iter()
                    .map(|t| [t.a, t.b, t.c, t.plane].map(|v| v.map(|x| x as f32)))
                    .collect();
                let transmitted = |m: u32| materials[m as usize].weights[2] as f32;
                let transmitted: Vec<f32> = spheres
                    .iter()
                    .map(|s| transmitted(s.material))
                    .chain(triangles.iter().map(|t| transmitted(t.material)))
                    .collect();
                let entries = walk_entries(bvh, &sphere_shapes, &triangle_shapes, &transmitted);
                bytemuck::cast_slice(&entries).to_vec()
            }

            pub(super) fn scene(scene: &Scene, bvh: Option<&Bvh>) -> SceneBytes {
                let spheres: Vec<GpuSphere> = scene
                    .spheres
                    .iter()
                    .map(|s| GpuSphere {
                        center_radius: v4(s.center, s.radius),
                        color: v3(s.color),
                        material: s.material as u32,
                        _pad: Default::default(),
                    })
                    .collect();
                let triangles: Vec<GpuTriangle> = scene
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
                            _pad: Default::default(),
                        }
                    })
                    .collect();
                // In the triangles' order; a = 1 in `a[3]` marks a smooth triangle.
                let mut vertex_normals: Vec<GpuVertexNormals> = scene
                    .triangles
                    .iter()
                    .filter(|t| !t.is_degenerate())
                    .map(|t| match t.normals {
                        Some([na, nb, nc]) => GpuVertexNormals {
                            a: v4(na, 1.0),
                            b: v4(nb, 0.0),
                            c: v4(nc, 0.0),
                        },
                        None => bytemuck::Zeroable::zeroed(),
                    })
                    .collect();
                if !vertex_normals.iter().any(|n| n.a[3] != 0.0) {
                    vertex_normals = vec![bytemuck::Zeroable::zeroed()];
                }
                let materials: Vec<GpuMaterial> = scene.materials.iter().map(material).collect();
                let lights: Vec<GpuLight> = scene
                    .lights
                    .iter()
                    .map(|l| GpuLight {
                        position: v4(l.position, 1.0),
                        color: v4(l.color, 0.0),
                    })
                    .collect();
                SceneBytes {
                    bvh_entries: bvh
                        .map_or_else(Vec::new, |b| entries(b, &spheres, &triangles, &materials)),
                    counts: SceneCounts {
                        spheres: spheres.len() as u32,
                        triangles: triangles.len() as u32,
                        lights: lights.len() as u32,
                    },
                    spheres: bytemuck::cast_slice(&spheres).to_vec(),
                    triangles: bytemuck::cast_slice(&triangles).to_vec(),
                    materials: bytemuck::cast_slice(&materials).to_vec(),
                    lights: bytemuck::cast_slice(&lights).to_vec(),
                    vertex_normals: bytemuck::cast_slice(&vertex_normals).to_vec(),
                }
            }

            pub(super) fn frame(f: &FrameValues) -> Vec<u8> {
                let view = &f.view;
                let params = FrameParams {
                    origin: v4(view.origin, 0.0),
                    forward: v4(view.forward, 0.0),
                    right: v4(view.right, 0.0),
                    up: v4(view.up, 0.0),
                    size: [
                        view.width,
                        view.height,
                        f.counts.spheres,
                        f.counts.triangles,
                    ],
                    counts: [
                        f.counts.lights,
                        f.effective_depth,
                        f.samples,
                        crate::constants::LOOP_GUARD_SEED,
                    ],
                    constants: [
                        AMBIENT as $real,
                        BACKGROUND.x as $real,
                        BACKGROUND.y as $real,
                        BACKGROUND.z as $real,
                    ],
                    cutoff: [f.cutoff as $real, 0.0, 0.0, 0.0],
                };
                bytemuck::bytes_of(&params).to_vec()
            }
        }
    };
}

uploads_at!(single, f32);
uploads_at!(double, f64);

/// Errors unless `bytes` of the scene's `what` at `precision` fit one storage buffer.
fn fits_one_buffer(ctx: &Context, precision: Precision, what: &str, bytes: usize) -> Result<()> {
    let range = u64::from(ctx.info.max_storage_buffer_range);
    if bytes as u64 > range {
        return Err(crate::Error::Invalid(format!(
            "the scene's {what} take {bytes} bytes at {precision}, more than one storage \
             buffer holds on {} (maxStorageBufferRange {range} bytes); use fewer objects{}",
            ctx.info.name,
            if precision == Precision::F64 {
                " or --precision f32"
            } else {
                ""
            }
        )));
    }
    Ok(())
}

/// A device-local buffer called `name` for `data`, bound as `kind` (a storage buffer, a
/// uniform buffer of the data's own size: the kernels declare blocks of
/// `UNIFORM_BLOCK_BYTES` and read only the entries the scene has, or texels), and the
/// staging buffer that holds `data` until it is copied over.
fn staged(
    ctx: &Context,
    kind: DescriptorKind,
    name: &str,
    data: &[u8],
) -> Result<(Arc<Buffer>, Arc<Buffer>)> {
    let size = data.len() as u64;
    let usage = kind.buffer_usage();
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
            usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        },
    )?;
    Ok((Arc::new(staging), Arc::new(device)))
}

/// The scene's arrays (name, bytes) placed where `SceneMemory::choose` says for this device
/// (`asked` overriding its preference) and copied to the device in one submission on
/// `recorder`: the memory, and a device buffer per array, in order.
fn upload_arrays(
    ctx: &Context,
    recorder: &mut Recorder,
    arrays: &[(Binding, &str, &[u8]); 6],
    asked: Option<SceneMemory>,
) -> Result<(SceneMemory, [Arc<Buffer>; 6])> {
    // What the `uniform` variant binds as blocks must fit one; its texels, a view.
    let bound_as = |kind| {
        arrays
            .iter()
            .filter(move |(b, ..)| b.kind(SceneMemory::Uniform) == kind)
            .map(|(.., data)| data.len() as u64)
    };
    let largest_block = bound_as(DescriptorKind::UniformBuffer).max();
    let texel_limit = DescriptorKind::UniformTexels.max_bytes(&ctx.info);
    let texels_fit = bound_as(DescriptorKind::UniformTexels).all(|bytes| bytes <= texel_limit);
    let memory = match SceneMemory::choose(
        asked,
        ctx.info.is_cpu(),
        largest_block.unwrap_or(0),
        u64::from(ctx.info.max_uniform_buffer_range),
    ) {
        SceneMemory::Uniform if !texels_fit => SceneMemory::Storage,
        chosen => chosen,
    };
    let uploads = arrays
        .iter()
        .map(|&(binding, name, data)| staged(ctx, binding.kind(memory), name, data))
        .collect::<Result<Vec<_>>>()?;
    recorder.begin()?;
    for (staging, device) in &uploads {
        // An empty list still gets a (minimal) buffer; there is nothing to copy.
        let size = staging.size.min(device.size);
        recorder.copy(staging, 0, device, 0, size)?;
    }
    recorder.submit_and_wait()?;
    let devices: Vec<Arc<Buffer>> = uploads.into_iter().map(|(_, device)| device).collect();
    let Ok(devices) = <[Arc<Buffer>; 6]>::try_from(devices) else {
        unreachable!("one buffer per array")
    };
    Ok((memory, devices))
}

/// The tree as the kernels walk it (glsl/common/bvh.glsl, `entry_shape`): its nodes, their
/// leaves pointing at entries past the nodes, then an entry per object of the leaves in
/// leaf order, carrying the object number and the float32 shape the walk tests: for a
/// sphere its centre and radius, for a triangle its corners and plane, and the bits of its
/// material's refracted weight. A turn of the walk then reads one 64-byte entry, node or
/// object. `spheres` and `triangles` are the uploaded shapes (a triangle's a, b, c and
/// plane), and `transmitted` the refracted weights, by object number.
fn walk_entries(
    bvh: &Bvh,
    spheres: &[[f32; 4]],
    triangles: &[[[f32; 4]; 4]],
    transmitted: &[f32],
) -> Vec<crate::bvh::Node> {
    let first_object = bvh.nodes.len() as u32;
    // A leaf's first entry, and its kind in its count.
    let rebase = |child: &mut u32, count: &mut u32| {
        if *count > 0 {
            if bvh.objects[*child as usize] as usize >= spheres.len() {
                *count |= LEAF_OF_TRIANGLES;
            }
            *child += first_object;
        }
    };
    let mut entries = bvh.nodes.clone();
    for n in &mut entries {
        rebase(&mut n.child_a, &mut n.count_a);
        rebase(&mut n.child_b, &mut n.count_b);
    }
    let xyz = |v: [f32; 4]| [v[0], v[1], v[2]];
    entries.extend(bvh.objects.iter().map(|&o| {
        let weight = transmitted[o as usize].to_bits();
        match spheres.get(o as usize) {
            Some(&s) => crate::bvh::Node {
                lo_a: xyz(s),
                child_a: o,
                hi_a: [s[3], 0.0, 0.0],
                count_a: weight,
                lo_b: [0.0; 3],
                child_b: 0,
                hi_b: [0.0; 3],
                count_b: 0,
            },
            None => {
                let [a, b, c, plane] = triangles[o as usize - spheres.len()];
                crate::bvh::Node {
                    lo_a: xyz(a),
                    child_a: o,
                    hi_a: xyz(b),
                    count_a: weight,
                    lo_b: xyz(c),
                    child_b: 0,
                    hi_b: xyz(plane),
                    count_b: plane[3].to_bits(),
                }
            }
        }
    }));
    entries
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

impl PreparedScene {
    /// Uploads `scene` through staging buffers in one submission on `recorder`, rebased on
    /// its camera in f64 first: the kernels see coordinates relative to the eye, as small
    /// as the scene around it, wherever the scene sits. Its arrays go where
    /// `upload_arrays` places them.
    pub(super) fn upload(
        ctx: &Context,
        context_id: u64,
        recorder: &mut Recorder,
        scene: &Scene,
        (precision, accel): (Precision, Accel),
        asked: Option<SceneMemory>,
    ) -> Result<PreparedScene> {
        let effects = SceneEffects::of(scene);
        let scene = &scene.camera_relative();
        let start = Instant::now();
        // Over the rebased scene, as the CPU reference builds it: the same tree.
        let bvh = (accel == Accel::Bvh).then(|| Bvh::of_scene(scene));
        let gpu = match precision {
            Precision::F32 => single::scene(scene, bvh.as_ref()),
            Precision::F64 => double::scene(scene, bvh.as_ref()),
        };
        let fits = |what: &str, bytes: usize| fits_one_buffer(ctx, precision, what, bytes);
        fits("spheres", gpu.spheres.len())?;
        fits("triangles", gpu.triangles.len())?;
        fits("BVH entries", gpu.bvh_entries.len())?;
        fits("vertex normals", gpu.vertex_normals.len())?;
        let arrays: [(Binding, &str, &[u8]); 6] = [
            (Binding::Spheres, "spheres", &gpu.spheres),
            (Binding::Triangles, "triangles", &gpu.triangles),
            (Binding::Materials, "materials", &gpu.materials),
            (Binding::Lights, "lights", &gpu.lights),
            (Binding::BvhEntries, "BVH entries", &gpu.bvh_entries),
            (
                Binding::ShadingNormals,
                "vertex normals",
                &gpu.vertex_normals,
            ),
        ];
        let (memory, [spheres, triangles, materials, lights, bvh_entries, vertex_normals]) =
            upload_arrays(ctx, recorder, &arrays, asked)?;
        Ok(PreparedScene {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            context_id,
            camera: scene.camera,
            screen: scene.screen(),
            effects,
            precision,
            memory,
            counts: gpu.counts,
            spheres,
            triangles,
            materials,
            lights,
            bvh_entries,
            vertex_normals,
            accel,
            shape: KernelShape::of(&ctx.info),
            bvh: bvh.map(|b| b.stats),
            upload_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// The camera as seen at `settings`' resolution.
    pub fn view(&self, settings: &RenderSettings) -> View {
        View::new(&self.camera, self.screen, settings)
    }

    /// What a frame of this scene at `settings` under `cutoff`, with `samples` per pixel,
    /// is asked to do: the effects it calls for, its lights and its objects as uploaded
    /// (degenerate triangles dropped), at the scene's precision, in the kernel shape
    /// `asked` or else the one that suits the scene's device.
    pub fn frame(
        &self,
        settings: &RenderSettings,
        cutoff: f32,
        samples: u32,
        asked: Option<KernelShape>,
    ) -> FrameSpec {
        FrameSpec {
            settings: *settings,
            features: self.effects.at(settings.depth, cutoff),
            lights: self.counts.lights,
            objects: self.counts.spheres + self.counts.triangles,
            precision: self.precision,
            samples,
            accel: self.accel,
            bvh_nodes: self.bvh.map_or(0, |b| b.nodes),
            shape: asked.unwrap_or(self.shape),
            memory: self.memory,
        }
    }

    /// The frame's uniform block at the scene's precision: `settings`' view, tracing to
    /// the effective depth of `features`, with `samples` per pixel.
    pub(super) fn frame_params(
        &self,
        settings: &RenderSettings,
        features: &Features,
        samples: u32,
    ) -> Vec<u8> {
        let values = FrameValues {
            view: self.view(settings),
            counts: self.counts,
            effective_depth: features.effective_depth,
            samples,
            cutoff: features.cutoff,
        };
        match self.precision {
            Precision::F32 => single::frame(&values),
            Precision::F64 => double::frame(&values),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::Aabb;
    use glam::DVec3;

    /// Each leaf names its kind for the walk, which joins a node's two leaves of one kind
    /// into one range of entries: every entry of a leaf is an object of that kind, with its
    /// number and shape.
    #[test]
    fn the_walk_entries_name_each_leaf_s_kind() {
        // Spheres and triangles in pairs at the same places, so that a leaf would hold both
        // if the build allowed it.
        let spheres = 6;
        let boxes: Vec<Aabb> = (0..2 * spheres)
            .map(|i| {
                let c = DVec3::new((i % spheres) as f64 * 3.0, 0.0, 0.0);
                Aabb {
                    lo: c - 1.0,
                    hi: c + 1.0,
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes, spheres);
        let sphere_shapes: Vec<[f32; 4]> =
            (0..spheres).map(|i| [i as f32, 0.0, 0.0, 1.0]).collect();
        let triangle_shapes: Vec<[[f32; 4]; 4]> = (0..spheres)
            .map(|i| {
                [
                    [i as f32, 1.0, 0.0, 0.0],
                    [0.0; 4],
                    [0.0; 4],
                    [0.0, 0.0, 1.0, 2.0],
                ]
            })
            .collect();
        let transmitted: Vec<f32> = (0..2 * spheres).map(|i| i as f32 / 16.0).collect();
        let entries = walk_entries(&bvh, &sphere_shapes, &triangle_shapes, &transmitted);
        assert_eq!(entries.len(), bvh.nodes.len() + boxes.len());
        let mut leaves = [0, 0];
        for node in &entries[..bvh.nodes.len()] {
            for (child, count) in [(node.child_a, node.count_a), (node.child_b, node.count_b)] {
                if count == 0 {
                    continue;
                }
                let triangles = count & LEAF_OF_TRIANGLES != 0;
                leaves[usize::from(triangles)] += 1;
                let n = count & !LEAF_OF_TRIANGLES;
                for e in &entries[child as usize..(child + n) as usize] {
                    let o = e.child_a as usize;
                    assert_eq!(
                        o >= spheres,
                        triangles,
                        "object {o} in a leaf of the other kind"
                    );
                    assert_eq!(e.count_a, transmitted[o].to_bits());
                    assert_eq!(e.lo_a[0], (o % spheres) as f32);
                }
            }
        }
        assert!(
            leaves[0] > 0 && leaves[1] > 0,
            "leaves of both kinds: {leaves:?}"
        );
    }
}
