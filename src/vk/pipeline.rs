//! Compute pipelines, the layout they share, the pipeline cache, and descriptor sets.
//! Every pipeline is checked against its kernel's reflected SPIR-V when it is made: each
//! binding the kernel declares must exist in the layout with the same descriptor kind, its
//! push constants must fit, and every specialization constant given must exist.

use std::sync::Arc;

use ash::vk;

use super::context::{Context, DeviceInfo, Shared};
use super::error::check;
use super::error::{Error, Result};
use super::spirv::{self, DescriptorKind, Reflection};
use super::Buffer;

fn descriptor_type(kind: DescriptorKind) -> vk::DescriptorType {
    match kind {
        DescriptorKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        DescriptorKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        DescriptorKind::UniformTexels => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
    }
}

impl DescriptorKind {
    /// The usage a buffer must be made with to be bound as this kind.
    pub fn buffer_usage(self) -> vk::BufferUsageFlags {
        match self {
            DescriptorKind::UniformBuffer => vk::BufferUsageFlags::UNIFORM_BUFFER,
            DescriptorKind::StorageBuffer => vk::BufferUsageFlags::STORAGE_BUFFER,
            DescriptorKind::UniformTexels => vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        }
    }

    /// The most bytes of one buffer that a binding of this kind may address on `device`.
    pub fn max_bytes(self, device: &DeviceInfo) -> u64 {
        match self {
            DescriptorKind::UniformBuffer => u64::from(device.max_uniform_buffer_range),
            DescriptorKind::StorageBuffer => u64::from(device.max_storage_buffer_range),
            DescriptorKind::UniformTexels => {
                u64::from(device.max_texel_buffer_elements) * TEXEL_BUFFER_BYTES
            }
        }
    }
}

/// The format a texel binding's view reads its buffer in (`DescriptorKind::UniformTexels`).
pub const TEXEL_BUFFER_FORMAT: vk::Format = vk::Format::R32G32B32A32_UINT;
/// Bytes of one texel in `TEXEL_BUFFER_FORMAT`.
pub const TEXEL_BUFFER_BYTES: u64 = 16;

/// Descriptor set layout (set 0, bindings 0..n, all visible to compute) plus one push
/// constant range starting at byte 0.
pub struct PipelineLayout {
    pub(super) shared: Arc<Shared>,
    set_layout: vk::DescriptorSetLayout,
    pub(super) raw: vk::PipelineLayout,
    bindings: Vec<DescriptorKind>,
    pub push_bytes: u32,
}

impl PipelineLayout {
    pub fn new(ctx: &Context, bindings: &[DescriptorKind], push_bytes: u32) -> Result<Arc<Self>> {
        let device = ctx.device();
        let layout_bindings: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, &kind)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(descriptor_type(kind))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings);
        // SAFETY: valid create infos on a live device.
        let set_layout = check(
            unsafe { device.create_descriptor_set_layout(&info, None) },
            "creating the descriptor set layout",
        )?;
        let push = vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_bytes);
        let layouts = [set_layout];
        let ranges: &[vk::PushConstantRange] = if push_bytes > 0 {
            std::slice::from_ref(&push)
        } else {
            &[]
        };
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(ranges);
        // SAFETY: as above.
        let raw = unsafe { device.create_pipeline_layout(&info, None) };
        let raw = match raw {
            Ok(raw) => raw,
            Err(result) => {
                // SAFETY: the set layout is not used by anything yet.
                unsafe { device.destroy_descriptor_set_layout(set_layout, None) };
                return check(Err(result), "creating the pipeline layout");
            }
        };
        Ok(Arc::new(PipelineLayout {
            shared: ctx.shared.clone(),
            set_layout,
            raw,
            bindings: bindings.to_vec(),
            push_bytes,
        }))
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines and sets made with this layout hold an Arc to it, so none is
        // left, and recordings hold those until their submission completed.
        unsafe {
            self.shared.device.destroy_pipeline_layout(self.raw, None);
            self.shared
                .device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// A Vulkan pipeline cache: pipelines made through it reuse the driver's compiled code
/// for identical kernels and constants.
pub struct PipelineCache {
    pub(super) shared: Arc<Shared>,
    raw: vk::PipelineCache,
}

impl PipelineCache {
    pub fn new(ctx: &Context) -> Result<Self> {
        PipelineCache::with_data(ctx, &[])
    }

    /// A cache that starts from `data`, saved earlier by [`PipelineCache::data`], where it
    /// is this device's (`fits`); else an empty one.
    pub fn with_data(ctx: &Context, data: &[u8]) -> Result<Self> {
        let initial = if PipelineCache::fits(&ctx.info, data) {
            data
        } else {
            &[]
        };
        let info = vk::PipelineCacheCreateInfo::default().initial_data(initial);
        // SAFETY: a live device; the initial data (if any) carries this device's header.
        let raw = check(
            unsafe { ctx.device().create_pipeline_cache(&info, None) },
            "creating the pipeline cache",
        )?;
        Ok(PipelineCache {
            shared: ctx.shared.clone(),
            raw,
        })
    }

    /// Whether `data` begins with the header of a cache of `device`'s driver
    /// (`VkPipelineCacheHeaderVersionOne`: its size, version 1, the vendor and device ids
    /// and the driver's cache UUID): the driver checks it too, but not every driver
    /// survives data it did not write.
    fn fits(device: &DeviceInfo, data: &[u8]) -> bool {
        let word = |i: usize| {
            data.get(4 * i..4 * i + 4)
                .map(|b| u32::from_ne_bytes([b[0], b[1], b[2], b[3]]))
        };
        data.len() >= 32
            && word(0) == Some(32)
            && word(1) == Some(1)
            && word(2) == Some(device.vendor_id)
            && word(3) == Some(device.device_id)
            && data[16..32] == device.pipeline_cache_uuid
    }

    /// What the cache holds now, to start a later one from.
    pub fn data(&self) -> Result<Vec<u8>> {
        // SAFETY: the cache is live; no pipeline is being made from it concurrently
        // (pipelines are made through `&mut` engine calls).
        check(
            unsafe { self.shared.device.get_pipeline_cache_data(self.raw) },
            "reading the pipeline cache",
        )
    }
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        // SAFETY: the cache is only used during pipeline creation, which has returned.
        unsafe { self.shared.device.destroy_pipeline_cache(self.raw, None) };
    }
}

/// A kernel to build a pipeline from.
#[derive(Debug, Clone, Copy)]
pub struct KernelCode<'a> {
    /// Names the kernel in errors.
    pub name: &'static str,
    pub spirv: &'a [u32],
}

/// One specialization constant's value (`constant_id` in GLSL); bools are 0 or 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Specialization {
    pub id: u32,
    pub value: u32,
}

/// One compiled kernel, specialized.
pub struct ComputePipeline {
    pub(super) shared: Arc<Shared>,
    pub(super) raw: vk::Pipeline,
    module: vk::ShaderModule,
    layout: Arc<PipelineLayout>,
    pub name: &'static str,
    /// The workgroup size after specialization.
    pub workgroup_size: [u32; 3],
}

/// Errors unless what `reflection` binds and pushes fits `layout`.
fn check_interface(name: &str, reflection: &Reflection, layout: &PipelineLayout) -> Result<()> {
    for b in &reflection.bindings {
        let declared = layout.bindings.get(b.binding as usize);
        if b.set != 0 || declared != Some(&b.kind) {
            return Err(Error::Refused(format!(
                "kernel {name} binds `{}` as {:?} at set {}, binding {}; the layout has {}",
                b.block.name,
                b.kind,
                b.set,
                b.binding,
                match declared {
                    Some(kind) if b.set == 0 => format!("{kind:?} there"),
                    _ => "no such binding".to_owned(),
                }
            )));
        }
    }
    if let Some(push) = &reflection.push_constants {
        let bytes = push.size().unwrap_or(u32::MAX);
        if bytes > layout.push_bytes {
            return Err(Error::Refused(format!(
                "kernel {name} takes {bytes} bytes of push constants (`{}`); the layout has {}",
                push.name, layout.push_bytes
            )));
        }
    }
    Ok(())
}

impl ComputePipeline {
    pub fn new(
        ctx: &Context,
        layout: &Arc<PipelineLayout>,
        cache: &PipelineCache,
        kernel: KernelCode<'_>,
        specialization: &[Specialization],
    ) -> Result<Arc<Self>> {
        let name = kernel.name;
        if !Arc::ptr_eq(&layout.shared, &ctx.shared) || !Arc::ptr_eq(&cache.shared, &ctx.shared) {
            return Err(Error::Refused(format!(
                "kernel {name}: its layout or pipeline cache was made on another device"
            )));
        }
        let reflection = spirv::reflect(kernel.spirv)
            .map_err(|e| Error::Refused(format!("kernel {name}: {e}")))?;
        check_interface(name, &reflection, layout)?;
        let workgroup_size = specialized_workgroup_size(name, &reflection, specialization)?;
        let device = ctx.device();
        let info = vk::ShaderModuleCreateInfo::default().code(kernel.spirv);
        // SAFETY: SPIR-V produced by shaderc at build time (and reflected above).
        let module = check(
            unsafe { device.create_shader_module(&info, None) },
            &format!("loading kernel {name}"),
        )?;
        let raw = create_pipeline(device, module, layout, cache, specialization)
            .inspect_err(|_| {
                // SAFETY: the module is not used by any pipeline.
                unsafe { device.destroy_shader_module(module, None) };
            })
            .map_err(|result| {
                super::error::failure(result, &format!("creating the pipeline of {name}"))
            })?;
        Ok(Arc::new(ComputePipeline {
            shared: ctx.shared.clone(),
            raw,
            module,
            layout: layout.clone(),
            name,
            workgroup_size,
        }))
    }

    pub fn layout(&self) -> &Arc<PipelineLayout> {
        &self.layout
    }
}

/// The workgroup size of a kernel with `reflection` once specialized by
/// `specialization`; an error for a constant the kernel does not have, or a size of zero.
fn specialized_workgroup_size(
    name: &str,
    reflection: &Reflection,
    specialization: &[Specialization],
) -> Result<[u32; 3]> {
    for s in specialization {
        if !reflection.spec_constants.iter().any(|c| c.id == s.id) {
            return Err(Error::Refused(format!(
                "kernel {name} has no specialization constant {}",
                s.id
            )));
        }
    }
    let size = reflection.workgroup_size;
    let mut workgroup_size = size.default;
    for (dim, id) in size.spec_ids.iter().enumerate() {
        if let Some(s) = id.and_then(|id| specialization.iter().find(|s| s.id == id)) {
            workgroup_size[dim] = s.value;
        }
    }
    if workgroup_size.contains(&0) {
        return Err(Error::Refused(format!(
            "kernel {name}: workgroup size {workgroup_size:?} has a zero"
        )));
    }
    Ok(workgroup_size)
}

/// The compute pipeline of `module` with `layout`, specialized, through `cache`.
fn create_pipeline(
    device: &ash::Device,
    module: vk::ShaderModule,
    layout: &PipelineLayout,
    cache: &PipelineCache,
    specialization: &[Specialization],
) -> std::result::Result<vk::Pipeline, vk::Result> {
    let entries: Vec<vk::SpecializationMapEntry> = specialization
        .iter()
        .enumerate()
        .map(|(i, s)| vk::SpecializationMapEntry {
            constant_id: s.id,
            offset: 4 * i as u32,
            size: 4,
        })
        .collect();
    let data: Vec<u8> = specialization
        .iter()
        .flat_map(|s| s.value.to_ne_bytes())
        .collect();
    let spec_info = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(&data);
    let mut stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main");
    if !specialization.is_empty() {
        stage = stage.specialization_info(&spec_info);
    }
    let info = vk::ComputePipelineCreateInfo::default()
        .stage(stage)
        .layout(layout.raw);
    // SAFETY: the module, layout and cache are live; the infos outlive the call.
    let created = unsafe { device.create_compute_pipelines(cache.raw, &[info], None) };
    created
        .map(|pipelines| pipelines[0])
        .map_err(|(_, result)| result)
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: recordings hold pipelines until their submission has completed.
        unsafe {
            self.shared.device.destroy_pipeline(self.raw, None);
            self.shared.device.destroy_shader_module(self.module, None);
        }
    }
}

/// A descriptor set (from its own pool) binding one whole buffer to each binding of a
/// layout, through a view of its own for a texel binding; it keeps those buffers alive.
pub struct DescriptorSet {
    pub(super) shared: Arc<Shared>,
    pool: vk::DescriptorPool,
    pub(super) raw: vk::DescriptorSet,
    layout: Arc<PipelineLayout>,
    /// The texel bindings' views, destroyed with the set.
    views: Vec<vk::BufferView>,
    _buffers: Vec<Arc<Buffer>>,
}

impl DescriptorSet {
    /// `buffers` gives each binding of `layout` its buffer, as (binding, buffer) pairs in
    /// any order; every binding exactly once.
    pub fn new(
        ctx: &Context,
        layout: &Arc<PipelineLayout>,
        buffers: &[(u32, &Arc<Buffer>)],
    ) -> Result<Arc<Self>> {
        let ordered = in_binding_order(layout, buffers)?;
        check_bindings(ctx, layout, &ordered)?;
        let device = ctx.device();
        let sizes = pool_sizes(layout);
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create info on a live device.
        let pool = check(
            unsafe { device.create_descriptor_pool(&info, None) },
            "creating the descriptor pool",
        )?;
        let layouts = [layout.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for exactly this set.
        let raw = match unsafe { device.allocate_descriptor_sets(&alloc) } {
            Ok(sets) => sets[0],
            Err(result) => {
                // SAFETY: nothing was allocated from the pool.
                unsafe { device.destroy_descriptor_pool(pool, None) };
                return check(Err(result), "allocating the descriptor set");
            }
        };
        let mut set = DescriptorSet {
            shared: ctx.shared.clone(),
            pool,
            raw,
            layout: layout.clone(),
            views: Vec::new(),
            _buffers: ordered.iter().map(|&b| b.clone()).collect(),
        };
        // Made before any write refers to them; a failure drops the set, and with it the
        // pool and the views made so far.
        let views = set.make_views(&ordered)?;
        let infos: Vec<vk::DescriptorBufferInfo> = ordered
            .iter()
            .map(|b| vk::DescriptorBufferInfo {
                buffer: b.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = layout
            .bindings
            .iter()
            .enumerate()
            .map(|(i, &kind)| {
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(raw)
                    .dst_binding(i as u32)
                    .descriptor_type(descriptor_type(kind));
                match kind {
                    DescriptorKind::UniformTexels => {
                        write.texel_buffer_view(std::slice::from_ref(&views[i]))
                    }
                    _ => write.buffer_info(std::slice::from_ref(&infos[i])),
                }
            })
            .collect();
        // SAFETY: every write names a live buffer or view and a binding of the set's layout.
        unsafe { device.update_descriptor_sets(&writes, &[]) };
        Ok(Arc::new(set))
    }

    pub fn layout(&self) -> &Arc<PipelineLayout> {
        &self.layout
    }

    /// A view per binding of `ordered`'s buffers: a texel binding's own, kept with the set
    /// (so that a failure part way drops the ones made), null where a binding takes its
    /// buffer itself.
    fn make_views(&mut self, ordered: &[&Arc<Buffer>]) -> Result<Vec<vk::BufferView>> {
        let mut views = Vec::with_capacity(ordered.len());
        for (b, &kind) in ordered.iter().zip(&self.layout.bindings) {
            if kind != DescriptorKind::UniformTexels {
                views.push(vk::BufferView::null());
                continue;
            }
            let info = vk::BufferViewCreateInfo::default()
                .buffer(b.raw)
                .format(TEXEL_BUFFER_FORMAT)
                .offset(0)
                .range(vk::WHOLE_SIZE);
            // SAFETY: a live buffer made with UNIFORM_TEXEL_BUFFER (check_bindings).
            let view = check(
                unsafe { self.shared.device.create_buffer_view(&info, None) },
                "creating a texel buffer view",
            )?;
            self.views.push(view);
            views.push(view);
        }
        Ok(views)
    }
}

/// The descriptors of each type that one set of `layout` takes.
fn pool_sizes(layout: &PipelineLayout) -> Vec<vk::DescriptorPoolSize> {
    let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
    for &kind in &layout.bindings {
        let ty = descriptor_type(kind);
        match sizes.iter_mut().find(|s| s.ty == ty) {
            Some(s) => s.descriptor_count += 1,
            None => sizes.push(vk::DescriptorPoolSize {
                ty,
                descriptor_count: 1,
            }),
        }
    }
    sizes
}

/// `buffers` (binding, buffer) in the order of `layout`'s bindings: an error unless every
/// binding has exactly one.
fn in_binding_order<'b>(
    layout: &PipelineLayout,
    buffers: &[(u32, &'b Arc<Buffer>)],
) -> Result<Vec<&'b Arc<Buffer>>> {
    let n = layout.bindings.len();
    let mut by_binding: Vec<Option<&Arc<Buffer>>> = vec![None; n];
    for &(binding, buffer) in buffers {
        match by_binding.get_mut(binding as usize) {
            Some(slot @ None) => *slot = Some(buffer),
            Some(Some(_)) => {
                return Err(Error::Refused(format!("binding {binding} is given twice")))
            }
            None => {
                return Err(Error::Refused(format!(
                    "binding {binding} (`{}`) is not in the layout of {n} bindings",
                    buffer.name()
                )))
            }
        }
    }
    let ordered: Vec<&Arc<Buffer>> = by_binding
        .iter()
        .enumerate()
        .map(|(i, b)| b.ok_or_else(|| Error::Refused(format!("binding {i} has no buffer"))))
        .collect::<Result<_>>()?;
    Ok(ordered)
}

/// Errors unless `ordered`'s buffers and `layout` are of `ctx`'s device, and each buffer
/// may be bound whole as its binding's kind.
fn check_bindings(ctx: &Context, layout: &PipelineLayout, ordered: &[&Arc<Buffer>]) -> Result<()> {
    if !Arc::ptr_eq(&layout.shared, &ctx.shared) {
        return Err(Error::Refused(
            "the descriptor set's layout was made on another device".into(),
        ));
    }
    for (i, (buffer, &kind)) in ordered.iter().zip(&layout.bindings).enumerate() {
        if !Arc::ptr_eq(&buffer.shared, &ctx.shared) {
            return Err(Error::Refused(format!(
                "binding {i}: `{}` was made on another device",
                buffer.name()
            )));
        }
        // The whole buffer is bound: it must fit the range the kind may address.
        let what = match kind {
            DescriptorKind::StorageBuffer => "a storage buffer",
            DescriptorKind::UniformBuffer => "a uniform buffer",
            DescriptorKind::UniformTexels => "a texel buffer",
        };
        let limit = kind.max_bytes(&ctx.info);
        buffer.check_usage(kind.buffer_usage(), &format!("{what} at binding {i}"))?;
        if buffer.size > limit {
            return Err(Error::Refused(format!(
                "binding {i}: `{}` ({} bytes) is larger than {what} of {} may be ({limit} \
                 bytes)",
                buffer.name(),
                buffer.size,
                ctx.info.name
            )));
        }
    }
    Ok(())
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: destroying the pool frees the set; recordings hold the set until their
        // submission has completed, and with it its views.
        unsafe {
            for &view in &self.views {
                self.shared.device.destroy_buffer_view(view, None);
            }
            self.shared.device.destroy_descriptor_pool(self.pool, None);
        }
    }
}
