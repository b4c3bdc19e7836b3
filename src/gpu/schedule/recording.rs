//! A frame being recorded: what a schedule's `record` works through. It launches the
//! schedule's kernels by their declarations, times each launch, and places the barriers:
//! before each launch or copy, the ones its declared accesses need after what came before
//! it (a read or write after a write, a write after a read), and no others.

use std::collections::HashMap;
use std::sync::Arc;

use super::KernelDecl;
use crate::gpu::layout::{Binding, PIXEL_BYTES};
use crate::vk::{vk, Access, Buffer, ComputePipeline, DescriptorSet, Recorder, TimestampPool};
use crate::{Error, Result};

/// Where in a schedule's work a launch sits, for profiles and traces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaunchLabel {
    /// Depth level of the rays the launch works on (0 = primary rays).
    pub level: u32,
    pub tile: u32,
}

/// A recorded launch and the indices of its two timestamps.
pub struct Mark {
    pub kernel: &'static str,
    pub label: LaunchLabel,
    pub span: Option<(u32, u32)>,
}

/// What a finished recording hands back to the engine.
pub struct RecordedFrame {
    pub marks: Vec<Mark>,
    /// Launches and invocations of each of the schedule's kernels, in its order.
    pub launches: Vec<usize>,
    pub invocations: Vec<u64>,
}

/// Workgroups along x of a quantizer's dispatch, within every device's
/// `maxComputeWorkGroupCount` (at least 65 535); larger tiles take rows of them along y.
const QUANTIZER_GROUPS_PER_ROW: u64 = 32_768;

/// Sets of bindings, one bit per binding number.
type Bindings = u32;

fn bits(bindings: &[Binding]) -> Bindings {
    bindings.iter().fold(0, |set, b| set | 1 << b.number())
}

/// The accesses since the last barrier of each kind: what the next launch or copy may
/// have to wait for.
#[derive(Debug, Default)]
struct Pending {
    /// Written by kernels since the last compute-to-compute barrier.
    written: Bindings,
    /// Read by kernels since the last compute-to-compute barrier.
    read: Bindings,
    /// Written by kernels and not yet made visible to indirect dispatch.
    unseen_by_indirect: Bindings,
    /// Read as workgroup counts since the last indirect-to-compute barrier.
    read_as_indirect: Bindings,
    /// Written by kernels and not yet made visible to transfers.
    unseen_by_transfer: Bindings,
    /// Read by transfers since the last transfer-to-compute barrier.
    read_by_transfer: Bindings,
}

/// Where [`FrameRecording::copy_tile_to_readback`] puts a tile's finished pixels.
#[derive(Clone, Copy)]
pub enum TileOutput<'a> {
    /// Their floats, copied into this buffer at the tile's place.
    Floats(&'a Arc<Buffer>),
    /// Quantized to 8-bit RGB for a PNG, then copied into a buffer at the tile's place.
    Rgb8(Quantizer<'a>),
}

/// A kernel that quantizes the tile frame buffer's floats for a PNG (glsl/output/to_rgb8.comp),
/// with what it reads and writes.
#[derive(Clone, Copy)]
pub struct Quantizer<'a> {
    pub pipeline: &'a Arc<ComputePipeline>,
    /// Binds the tile frame buffer, `tile_bytes` and the count of non-finite values.
    pub set: &'a Arc<DescriptorSet>,
    /// Where the kernel writes a tile's bytes, four values a word.
    pub tile_bytes: &'a Arc<Buffer>,
    /// Where the frame's bytes go, three a pixel.
    pub bytes: &'a Arc<Buffer>,
}

/// The schedule's kernels, in its order, each with its pipeline for the frame: none for a
/// kernel the frame does not launch (`Schedule::launches`).
pub type FramePipelines = Vec<(&'static KernelDecl, Option<Arc<ComputePipeline>>)>;

/// A frame being recorded.
pub struct FrameRecording<'a> {
    recorder: &'a mut Recorder,
    set: &'a Arc<DescriptorSet>,
    pipelines: FramePipelines,
    launches: Vec<usize>,
    invocations: Vec<u64>,
    timestamps: Option<&'a Arc<TimestampPool>>,
    marks: Vec<Mark>,
    buffers: &'a HashMap<Binding, Arc<Buffer>>,
    output: TileOutput<'a>,
    pending: Pending,
    /// A copy has read the quantizer's tile bytes since the last barrier after transfers.
    tile_bytes_copied: bool,
}

impl<'a> FrameRecording<'a> {
    /// A recording into `recorder` (between its `begin` and its submission) of launches
    /// with `pipelines` bound to `set`, whose frame buffers are `buffers`, putting the
    /// finished pixels where `output` says. Everything recorded before it is taken as made
    /// visible to the kernels.
    pub fn new(
        recorder: &'a mut Recorder,
        set: &'a Arc<DescriptorSet>,
        pipelines: FramePipelines,
        timestamps: Option<&'a Arc<TimestampPool>>,
        buffers: &'a HashMap<Binding, Arc<Buffer>>,
        output: TileOutput<'a>,
    ) -> Self {
        FrameRecording {
            recorder,
            set,
            launches: vec![0; pipelines.len()],
            invocations: vec![0; pipelines.len()],
            pipelines,
            timestamps,
            marks: Vec::new(),
            buffers,
            output,
            pending: Pending::default(),
            tile_bytes_copied: false,
        }
    }

    /// The launches recorded, and the recorder for the work after them.
    pub fn finish(self) -> (&'a mut Recorder, RecordedFrame) {
        let recorded = RecordedFrame {
            marks: self.marks,
            launches: self.launches,
            invocations: self.invocations,
        };
        (self.recorder, recorded)
    }

    /// The kernel's place in the schedule's list, and its pipeline.
    fn pipeline(&self, kernel: &'static KernelDecl) -> Result<(usize, Arc<ComputePipeline>)> {
        let index = self
            .pipelines
            .iter()
            .position(|(k, _)| k.is(kernel))
            .ok_or_else(|| Error::Gpu(format!("kernel {} is not in the schedule", kernel.path)))?;
        let pipeline = self.pipelines[index].1.clone().ok_or_else(|| {
            Error::Gpu(format!(
                "kernel {} was launched in a frame that said it would not be",
                kernel.path
            ))
        })?;
        Ok((index, pipeline))
    }

    /// A timestamp where the queue has them.
    pub fn stamp(&mut self) -> Result<Option<u32>> {
        match self.timestamps {
            Some(t) => Ok(Some(
                self.recorder
                    .timestamp(t, vk::PipelineStageFlags::BOTTOM_OF_PIPE)?,
            )),
            None => Ok(None),
        }
    }

    /// The barriers `kernel` needs after what was recorded before it, launched with its
    /// workgroup count read from its `indirect` buffer or not.
    fn order_before(&mut self, kernel: &KernelDecl, sized_by_gpu: bool) -> Result<()> {
        let (reads, writes) = (bits(kernel.reads), bits(kernel.writes));
        let indirect = match kernel.indirect {
            Some(b) if sized_by_gpu => bits(&[b]),
            _ => 0,
        };
        let p = &mut self.pending;
        if (reads | writes) & p.written != 0 || writes & p.read != 0 {
            self.recorder
                .barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
            (p.written, p.read) = (0, 0);
        }
        if indirect & p.unseen_by_indirect != 0 {
            self.recorder
                .barrier(Access::COMPUTE_READ_WRITE, Access::INDIRECT_READ)?;
            p.unseen_by_indirect = 0;
        }
        if writes & p.read_as_indirect != 0 {
            self.recorder
                .barrier(Access::INDIRECT_READ, Access::COMPUTE_READ_WRITE)?;
            p.read_as_indirect = 0;
        }
        if writes & p.read_by_transfer != 0 {
            self.recorder
                .barrier(Access::TRANSFER_READ, Access::COMPUTE_READ_WRITE)?;
            p.read_by_transfer = 0;
        }
        p.written |= writes;
        p.read |= reads;
        p.unseen_by_indirect |= writes;
        p.unseen_by_transfer |= writes;
        p.read_as_indirect |= indirect;
        Ok(())
    }

    /// One invocation per item of `invocations` of the schedule's `kernel`, in the
    /// workgroup size the kernel declares, timed.
    pub fn dispatch<P: bytemuck::Pod>(
        &mut self,
        kernel: &'static KernelDecl,
        push: &P,
        invocations: u64,
        label: LaunchLabel,
    ) -> Result<()> {
        let (index, pipeline) = self.pipeline(kernel)?;
        let groups = u32::try_from(invocations.div_ceil(u64::from(pipeline.workgroup_size[0])))
            .map_err(|_| Error::Gpu(format!("{invocations} invocations of {}", kernel.path)))?;
        self.order_before(kernel, false)?;
        let before = self.stamp()?;
        self.recorder.dispatch(
            &pipeline,
            self.set,
            bytemuck::bytes_of(push),
            [groups, 1, 1],
        )?;
        self.invocations[index] += invocations;
        self.mark(index, label, before)
    }

    /// A launch of the schedule's `kernel` whose workgroup count the GPU wrote: the
    /// (x, y, z) words at byte `offset` of the buffer the kernel declares as `indirect`,
    /// timed.
    pub fn dispatch_indirect<P: bytemuck::Pod>(
        &mut self,
        kernel: &'static KernelDecl,
        push: &P,
        offset: u64,
        label: LaunchLabel,
    ) -> Result<()> {
        let (index, pipeline) = self.pipeline(kernel)?;
        let arguments = kernel
            .indirect
            .ok_or_else(|| Error::Gpu(format!("kernel {} declares no sizes", kernel.path)))?;
        let buffer = self.buffer(arguments)?.clone();
        self.order_before(kernel, true)?;
        let before = self.stamp()?;
        self.recorder.dispatch_indirect(
            &pipeline,
            self.set,
            bytemuck::bytes_of(push),
            &buffer,
            offset,
        )?;
        self.mark(index, label, before)
    }

    /// Counts a launch and keeps its timestamps.
    fn mark(&mut self, index: usize, label: LaunchLabel, before: Option<u32>) -> Result<()> {
        let after = self.stamp()?;
        self.launches[index] += 1;
        self.marks.push(Mark {
            kernel: self.pipelines[index].0.name(),
            label,
            span: before.zip(after),
        });
        Ok(())
    }

    fn buffer(&self, binding: Binding) -> Result<&Arc<Buffer>> {
        self.buffers
            .get(&binding)
            .ok_or_else(|| Error::Gpu(format!("the plan has no {binding:?} buffer")))
    }

    /// Puts the tile frame buffer's first `tile_pixels` pixels in their place in the
    /// frame's output: their floats, or their bytes for a PNG (`TileOutput`).
    pub fn copy_tile_to_readback(&mut self, tile_start: u64, tile_pixels: u64) -> Result<()> {
        match self.output {
            TileOutput::Floats(_) => self.copy_to_readback(
                Binding::FrameBuffer,
                0,
                tile_start * PIXEL_BYTES,
                tile_pixels * PIXEL_BYTES,
            ),
            TileOutput::Rgb8(q) => self.quantize_tile(q, tile_start, tile_pixels),
        }
    }

    /// Quantizes the tile's pixels with `q` into its tile bytes and copies those to their
    /// place among the frame's bytes, once the kernels that wrote the pixels are done and
    /// the last tile's bytes were copied.
    fn quantize_tile(&mut self, q: Quantizer<'a>, tile_start: u64, tile_pixels: u64) -> Result<()> {
        let pixels = bits(&[Binding::FrameBuffer]);
        if pixels & self.pending.written != 0 {
            self.recorder
                .barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE)?;
            (self.pending.written, self.pending.read) = (0, 0);
        }
        if self.tile_bytes_copied {
            self.recorder
                .barrier(Access::TRANSFER_READ, Access::COMPUTE_READ_WRITE)?;
            self.tile_bytes_copied = false;
        }
        let values = u32::try_from(3 * tile_pixels)
            .map_err(|_| Error::Gpu(format!("{tile_pixels} pixels in one tile")))?;
        let width = u64::from(q.pipeline.workgroup_size[0]);
        let groups = u64::from(values).div_ceil(4).div_ceil(width);
        // Rows of workgroups along y, within every device's maxComputeWorkGroupCount.
        let x = groups.clamp(1, QUANTIZER_GROUPS_PER_ROW);
        let y = groups.div_ceil(x);
        self.recorder.dispatch(
            q.pipeline,
            q.set,
            &values.to_ne_bytes(),
            [x as u32, y as u32, 1],
        )?;
        // The next kernel to write the tile's pixels waits for this one's reads.
        self.pending.read |= pixels;
        self.recorder
            .barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)?;
        self.pending.unseen_by_transfer = 0;
        self.recorder
            .copy(q.tile_bytes, 0, q.bytes, 3 * tile_start, u64::from(values))?;
        self.tile_bytes_copied = true;
        Ok(())
    }

    /// Copies `bytes` from the frame buffer bound at `binding`, at `src_offset`, into the
    /// frame's readback buffer at `dst_offset`, once the kernels that wrote it are done.
    pub fn copy_to_readback(
        &mut self,
        binding: Binding,
        src_offset: u64,
        dst_offset: u64,
        bytes: u64,
    ) -> Result<()> {
        let source = bits(&[binding]);
        if source & self.pending.unseen_by_transfer != 0 {
            self.recorder
                .barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)?;
            self.pending.unseen_by_transfer = 0;
        }
        self.pending.read_by_transfer |= source;
        let src = self.buffer(binding)?.clone();
        let TileOutput::Floats(readback) = &self.output else {
            return Err(Error::Gpu("this frame's floats are not read back".into()));
        };
        Ok(self
            .recorder
            .copy(&src, src_offset, readback, dst_offset, bytes)?)
    }
}
