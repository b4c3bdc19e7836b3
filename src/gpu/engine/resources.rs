//! The frame resources the engine keeps per plan: buffers, readback, timestamps and the
//! descriptor set, made on first use and reused by frames with the same plan.

use std::collections::HashMap;
use std::sync::Arc;

use super::rgb8::Rgb8Buffers;
use super::{Destination, GpuEngine};
use crate::gpu::layout::{Binding, Precision, PIXEL_BYTES, RAY_COUNTER_BYTES};
use crate::gpu::prepared::PreparedScene;
use crate::gpu::schedule::{FramePlan, FrameSpec, Schedule};
use crate::vk::{vk, Buffer, DescriptorSet, MemoryLocation, TimestampPool};
use crate::{Error, Result};

/// What frame resources are made for: the schedule, its plan, the frame's pixels and the
/// kernels' precision (which sizes the uniform block).
pub(super) type FrameKey = (&'static str, FramePlan, u64, Precision);

/// The buffers of frames with one plan, and the set binding them with a prepared scene.
pub(super) struct FrameResources {
    pub(super) key: FrameKey,
    pub(super) buffers: HashMap<Binding, Arc<Buffer>>,
    /// The frame's floats where the host reads them, for frames read back as floats or
    /// left on the device (made on the first such frame: a frame for a PNG needs none).
    pub(super) readback: Option<Arc<Buffer>>,
    /// The whole frame in device memory, for frames that stay on the device (made on the
    /// first such frame).
    pub(super) device_frame: Option<Arc<Buffer>>,
    /// Where frames quantized on the device go (made on the first such frame).
    pub(super) rgb8: Option<Rgb8Buffers>,
    pub(super) counters_readback: Arc<Buffer>,
    pub(super) timestamps: Option<Arc<TimestampPool>>,
    /// The descriptor set for the last scene rendered with these resources.
    pub(super) set: Option<(u64, Arc<DescriptorSet>)>,
}

/// How many plans' resources are kept: enough to alternate between two sizes without
/// reallocating, few enough not to hoard device memory.
const KEPT_FRAMES: usize = 2;

impl FrameResources {
    /// Where the schedule's copies put the finished floats: none for a frame quantized for
    /// a PNG, whose tiles go through the 8-bit kernel (`rgb8`).
    pub(super) fn target(&self, destination: Destination) -> Option<Arc<Buffer>> {
        match destination {
            Destination::Host => self.readback.clone(),
            Destination::Device => self.device_frame.clone(),
            Destination::HostRgb8 => None,
        }
    }
}

impl GpuEngine {
    /// The buffers of frames with `plan` in `precision`: the frame constants, the ray
    /// counters, the plan's per-tile buffers, and a small one for each binding the
    /// schedule does not use (the set still needs one).
    fn frame_buffers(
        &self,
        plan: &FramePlan,
        precision: Precision,
    ) -> Result<HashMap<Binding, Arc<Buffer>>> {
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut buffers = HashMap::new();
        buffers.insert(
            Binding::Frame,
            self.buffer(
                "frame params",
                precision.frame_params_bytes(),
                vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?,
        );
        buffers.insert(
            Binding::RayCounters,
            self.buffer(
                "ray counters",
                RAY_COUNTER_BYTES,
                storage | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::GpuOnly,
            )?,
        );
        // The queues and the thesis stacks are read as texels too, in the `uniform` variant.
        let texels = |b: Binding| {
            if b.read_as_texels() {
                vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER
            } else {
                vk::BufferUsageFlags::empty()
            }
        };
        for planned in &plan.buffers {
            let name = format!("{:?}", planned.binding);
            // Kernels write the sizes of later dispatches into the queue state and the
            // thesis schedule's lists of live workgroups.
            let indirect = if matches!(planned.binding, Binding::QueueState | Binding::LiveGroups) {
                vk::BufferUsageFlags::INDIRECT_BUFFER
            } else {
                vk::BufferUsageFlags::empty()
            };
            buffers.insert(
                planned.binding,
                self.buffer(
                    &name,
                    planned.bytes,
                    storage
                        | vk::BufferUsageFlags::TRANSFER_SRC
                        | indirect
                        | texels(planned.binding),
                    MemoryLocation::GpuOnly,
                )?,
            );
        }
        // Bindings the schedule does not use still need a buffer in the set; a texel
        // binding takes the buffer it views (descriptor_set).
        for b in Binding::ALL {
            if !buffers.contains_key(&b) && !b.is_scene() && b.texels_of().is_none() {
                buffers.insert(
                    b,
                    self.buffer(
                        &format!("{b:?} (unused)"),
                        16,
                        storage | texels(b),
                        MemoryLocation::GpuOnly,
                    )?,
                );
            }
        }
        Ok(buffers)
    }

    /// The index in `frames` of the resources for `key`, made (and the oldest dropped)
    /// when there are none.
    fn frame_resources(&mut self, key: FrameKey) -> Result<usize> {
        if let Some(i) = self.frames.iter().position(|f| f.key == key) {
            // Most recently used last.
            let f = self.frames.remove(i);
            self.frames.push(f);
            return Ok(self.frames.len() - 1);
        }
        while self.frames.len() >= KEPT_FRAMES {
            self.frames.remove(0);
        }
        let (_, plan, _, precision) = &key;
        let buffers = self.frame_buffers(plan, *precision)?;
        let counters_readback = self.buffer(
            "ray counters readback",
            RAY_COUNTER_BYTES,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let queries = u32::try_from(2 * plan.launches + 2)
            .map_err(|_| Error::Gpu(format!("{} launches in one frame", plan.launches)))?;
        let timestamps = TimestampPool::new(&self.ctx, queries)?;
        self.frames.push(FrameResources {
            key,
            buffers,
            readback: None,
            device_frame: None,
            rgb8: None,
            counters_readback,
            timestamps,
            set: None,
        });
        Ok(self.frames.len() - 1)
    }

    /// The index of the frame resources for `plan`, with a device frame where the frame
    /// stays on the device.
    pub(super) fn resources_for(
        &mut self,
        schedule: &dyn Schedule,
        plan: &FramePlan,
        frame_spec: &FrameSpec,
        destination: Destination,
    ) -> Result<usize> {
        let pixels = frame_spec.pixels();
        let key = (schedule.name(), plan.clone(), pixels, frame_spec.precision);
        let index = match self.frame_resources(key.clone()) {
            Ok(index) => index,
            // The kept frames may hold the memory this one needs: free them all, try once more.
            Err(_) if !self.frames.is_empty() => {
                self.frames.clear();
                self.frame_resources(key)?
            }
            Err(e) => return Err(e),
        };
        if destination != Destination::HostRgb8 && self.frames[index].readback.is_none() {
            let buffer = self.buffer(
                "frame readback",
                pixels * PIXEL_BYTES,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?;
            self.frames[index].readback = Some(buffer);
        }
        if destination == Destination::Device && self.frames[index].device_frame.is_none() {
            let buffer = self.buffer(
                "device frame",
                pixels * PIXEL_BYTES,
                vk::BufferUsageFlags::STORAGE_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_DST
                    | vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::GpuOnly,
            )?;
            self.frames[index].device_frame = Some(buffer);
        }
        if destination == Destination::HostRgb8 && self.frames[index].rgb8.is_none() {
            let kernel = self
                .rgb8
                .as_ref()
                .ok_or_else(|| Error::Gpu("the 8-bit kernel was not made".into()))?;
            let tile_frame = self.frames[index]
                .buffers
                .get(&Binding::FrameBuffer)
                .ok_or_else(|| Error::Gpu("the plan has no tile frame buffer".into()))?;
            let buffers = Rgb8Buffers::new(self, kernel, tile_frame, plan.tile_pixels, pixels)?;
            self.frames[index].rgb8 = Some(buffers);
        }
        Ok(index)
    }

    /// The descriptor set binding the frame resources at `index` with `prepared`'s
    /// buffers, kept for the next frame of the same scene.
    pub(super) fn descriptor_set(
        &mut self,
        index: usize,
        prepared: &PreparedScene,
    ) -> Result<Arc<DescriptorSet>> {
        let layout = self.layout(prepared.memory).clone();
        let frame = &mut self.frames[index];
        if let Some((id, set)) = &frame.set {
            if *id == prepared.id {
                return Ok(set.clone());
            }
        }
        let scene_buffers = [
            (Binding::Spheres, &prepared.spheres),
            (Binding::Triangles, &prepared.triangles),
            (Binding::Materials, &prepared.materials),
            (Binding::Lights, &prepared.lights),
            (Binding::BvhEntries, &prepared.bvh_entries),
            (Binding::ShadingNormals, &prepared.vertex_normals),
        ];
        let mut all: Vec<(u32, &Arc<Buffer>)> = scene_buffers
            .iter()
            .map(|(b, buf)| (b.number(), *buf))
            .collect();
        all.extend(frame.buffers.iter().map(|(b, buf)| (b.number(), buf)));
        for view in Binding::ALL {
            if let Some(viewed) = view.texels_of().filter(|_| view.in_layout(prepared.memory)) {
                let buffer = frame
                    .buffers
                    .get(&viewed)
                    .ok_or_else(|| Error::Gpu(format!("no {viewed:?} buffer for its texels")))?;
                all.push((view.number(), buffer));
            }
        }
        let set = DescriptorSet::new(&self.ctx, &layout, &all)?;
        frame.set = Some((prepared.id, set.clone()));
        Ok(set)
    }
}
