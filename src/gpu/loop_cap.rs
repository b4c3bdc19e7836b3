//! A driver's cap on the loop turns of one invocation, measured on the device itself.
//!
//! llvmpipe (lavapipe's shader compiler) counts every loop turn an invocation's SIMD vector
//! takes, over all its loops, and leaves every loop once the count reaches its cap (Mesa's
//! `LP_MAX_TGSI_LOOP_ITERATIONS`, 65 535 in Mesa 22.3), silently. Every render kernel ends
//! with a guard that tells the host when that happened (glsl/common/loop_guard.glsl, the
//! `STATUS_LOOPS_CUT` flag), so no cut frame is ever returned; the measured cap lets the
//! `auto` schedule stay clear of it in the first place. docs/gpu.md, "Loop turns".

use std::sync::Arc;

use super::kernels::kernel;
use crate::constants::LOOP_GUARD_SEED;
use crate::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, DescriptorKind, DescriptorSet,
    KernelCode, MemoryLocation, PipelineCache, PipelineLayout, Recorder,
};
use crate::{Error, Result};

/// Turns the probe asks for: far past any cap seen, and quick on any device (a few
/// milliseconds on llvmpipe, which stops at its cap anyway).
pub const PROBE_TURNS: u32 = 1 << 20;

/// What the probe found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopCap {
    /// The most loop turns one invocation may take, or `None` where the probe's
    /// [`PROBE_TURNS`] all ran.
    pub turns: Option<u32>,
    /// The loop guard saw the probe's loop cut short.
    pub guard_saw_cut: bool,
}

/// One run of glsl/probe/loop_cap.comp: the turns one invocation took of `asked`, and
/// whether the loop guard after them saw loops cut short.
pub fn probe(ctx: &Context, recorder: &mut Recorder, asked: u32) -> Result<(u32, bool)> {
    let k = kernel("probe/loop_cap", "")
        .ok_or_else(|| Error::Gpu("kernel probe/loop_cap was not built".into()))?;
    let layout = PipelineLayout::new(ctx, &[DescriptorKind::StorageBuffer], 8)?;
    let cache = PipelineCache::new(ctx)?;
    let pipeline = ComputePipeline::new(
        ctx,
        &layout,
        &cache,
        KernelCode {
            name: k.name,
            spirv: k.spirv,
        },
        &[],
    )?;
    let result = Arc::new(Buffer::new(
        ctx,
        &BufferDesc {
            name: "loop probe",
            size: 16,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuToCpu,
        },
    )?);
    let set = DescriptorSet::new(ctx, &layout, &[(0, &result)])?;
    let push: Vec<u8> = [asked, LOOP_GUARD_SEED]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect();
    recorder.begin()?;
    recorder.dispatch(&pipeline, &set, &push, [1, 1, 1])?;
    recorder.barrier(Access::COMPUTE_READ_WRITE, Access::HOST_READ)?;
    recorder.submit_and_wait()?;
    let words: &[u32] = bytemuck::try_cast_slice(&result.read()?[..8])
        .map_err(|e| Error::Gpu(format!("reading the loop probe: {e}")))?;
    Ok((words[0], words[1] != 0))
}

/// Measures the device's cap on loop turns.
pub fn measure(ctx: &Context, recorder: &mut Recorder) -> Result<LoopCap> {
    let (taken, guard_saw_cut) = probe(ctx, recorder, PROBE_TURNS)?;
    Ok(LoopCap {
        turns: (taken < PROBE_TURNS).then_some(taken),
        guard_saw_cut,
    })
}
