//! Compute pipelines, their shared layout, and the one descriptor set they read.

use std::sync::Arc;

use ash::vk;

use super::check;
use super::context::{Context, Shared};
use super::Buffer;
use crate::Result;

/// Descriptor set layout (bindings 0..n, all visible to compute) plus push constants.
pub struct PipelineLayout {
    shared: Arc<Shared>,
    pub set_layout: vk::DescriptorSetLayout,
    pub raw: vk::PipelineLayout,
    bindings: Vec<vk::DescriptorType>,
}

impl PipelineLayout {
    pub fn new(ctx: &Context, bindings: &[vk::DescriptorType], push_bytes: u32) -> Result<Self> {
        let device = ctx.device();
        let layout_bindings: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, &kind)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(kind)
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
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(std::slice::from_ref(&push));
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
        Ok(PipelineLayout {
            shared: ctx.shared.clone(),
            set_layout,
            raw,
            bindings: bindings.to_vec(),
        })
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines and sets made with this layout hold no reference to it after
        // creation, and the GPU is idle when owners drop it.
        unsafe {
            self.shared.device.destroy_pipeline_layout(self.raw, None);
            self.shared
                .device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// One compiled kernel.
pub struct ComputePipeline {
    shared: Arc<Shared>,
    pub raw: vk::Pipeline,
    module: vk::ShaderModule,
    pub name: &'static str,
    pub workgroup_size: [u32; 3],
}

impl ComputePipeline {
    pub fn new(
        ctx: &Context,
        layout: &PipelineLayout,
        name: &'static str,
        spirv: &[u32],
        workgroup_size: [u32; 3],
    ) -> Result<Self> {
        let device = ctx.device();
        let info = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: SPIR-V produced by shaderc at build time.
        let module = check(
            unsafe { device.create_shader_module(&info, None) },
            &format!("loading kernel {name}"),
        )?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout.raw);
        // SAFETY: the module and layout are live.
        let created =
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) };
        let raw = match created {
            Ok(pipelines) => pipelines[0],
            Err((_, result)) => {
                // SAFETY: the module is not used by any pipeline.
                unsafe { device.destroy_shader_module(module, None) };
                return check(Err(result), &format!("creating the pipeline of {name}"));
            }
        };
        Ok(ComputePipeline {
            shared: ctx.shared.clone(),
            raw,
            module,
            name,
            workgroup_size,
        })
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: owners drop pipelines only once the GPU is done with them.
        unsafe {
            self.shared.device.destroy_pipeline(self.raw, None);
            self.shared.device.destroy_shader_module(self.module, None);
        }
    }
}

/// A descriptor set (from its own pool) binding one buffer to each binding of a layout.
pub struct DescriptorSet {
    shared: Arc<Shared>,
    pool: vk::DescriptorPool,
    pub raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// `buffers[i]` goes to binding `i`, whole.
    pub fn new(ctx: &Context, layout: &PipelineLayout, buffers: &[&Buffer]) -> Result<Self> {
        assert_eq!(
            buffers.len(),
            layout.bindings.len(),
            "one buffer per binding"
        );
        let device = ctx.device();
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &kind in &layout.bindings {
            match sizes.iter_mut().find(|s| s.ty == kind) {
                Some(s) => s.descriptor_count += 1,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty: kind,
                    descriptor_count: 1,
                }),
            }
        }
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
        let infos: Vec<vk::DescriptorBufferInfo> = buffers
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
                vk::WriteDescriptorSet::default()
                    .dst_set(raw)
                    .dst_binding(i as u32)
                    .descriptor_type(kind)
                    .buffer_info(std::slice::from_ref(&infos[i]))
            })
            .collect();
        // SAFETY: every write names a live buffer and a binding of the set's layout.
        unsafe { device.update_descriptor_sets(&writes, &[]) };
        Ok(DescriptorSet {
            shared: ctx.shared.clone(),
            pool,
            raw,
        })
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: destroying the pool frees the set; the GPU is done with it.
        unsafe { self.shared.device.destroy_descriptor_pool(self.pool, None) };
    }
}
