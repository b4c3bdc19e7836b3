//! The thesis schedule on Vulkan: upload the scene, record the whole ray-tree walk of every
//! tile into one command buffer with a timestamp around each launch, download the frame.

use std::time::Instant;

use super::kernels::kernel;
use super::layout::{GpuScene, StepParams, PIXEL_BYTES, RAY_COUNTER_BYTES};
use super::tiles::{plan_tiles, TilePlan, MAX_THESIS_DEPTH};
use super::walk::{thesis_walk, RayKind, ThesisKernel};
use crate::image::Image;
use crate::scene::{RenderSettings, Scene};
pub use crate::trace::RayCounts;
use crate::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, ContextOptions, DescriptorSet,
    DeviceInfo, MemoryLocation, PipelineLayout, Recorder, TimestampPool,
};
use crate::{Error, Result};

/// The GPU time of one kernel launch.
#[derive(Debug, Clone, PartialEq)]
pub struct DispatchTiming {
    pub kernel: &'static str,
    /// Tree level of the node the launch worked on.
    pub level: u32,
    pub tile: u32,
    /// Milliseconds from the start of the frame to the start of the launch.
    pub start_ms: f64,
    pub ms: f64,
}

/// What one frame cost, measured with timestamp queries as the thesis measured with CUDA
/// events. `None` timings: the device's queue has no timestamps.
#[derive(Debug, Clone)]
pub struct FrameProfile {
    pub device: String,
    pub driver: String,
    /// From before the first kernel to after the frame buffer is in host-visible memory.
    pub frame_ms: Option<f64>,
    pub dispatches: Vec<DispatchTiming>,
    pub tiles: TilePlan,
    /// Host wall time of the scene upload and of reading the frame back into an Image.
    pub upload_ms: f64,
    pub download_ms: f64,
    /// Host wall time from recording to the image being ready.
    pub host_ms: f64,
    pub rays: RayCounts,
}

impl FrameProfile {
    /// Total GPU milliseconds of each kernel, in the thesis's order.
    pub fn kernel_totals(&self) -> Vec<(&'static str, f64, usize)> {
        ThesisKernel::ALL
            .iter()
            .map(|k| {
                let name = k.name();
                let of: Vec<_> = self
                    .dispatches
                    .iter()
                    .filter(|d| d.kernel == name)
                    .collect();
                (name, of.iter().map(|d| d.ms).sum(), of.len())
            })
            .collect()
    }
}

// Descriptor bindings, in the order of glsl/common/layout.glsl.
const BINDINGS: [vk::DescriptorType; 9] = [
    vk::DescriptorType::UNIFORM_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
];

/// A device with the thesis's six kernels ready to run.
pub struct GpuRenderer {
    // Declared before the context so they are destroyed first.
    pipelines: Vec<(ThesisKernel, ComputePipeline)>,
    layout: PipelineLayout,
    recorder: Recorder,
    ctx: Context,
    stack_budget: Option<u64>,
}

impl GpuRenderer {
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let ctx = Context::new(options)?;
        let layout =
            PipelineLayout::new(&ctx, &BINDINGS, std::mem::size_of::<StepParams>() as u32)?;
        let mut pipelines = Vec::new();
        for k in ThesisKernel::ALL {
            let name = format!("thesis/{}", k.name());
            let compiled =
                kernel(&name).ok_or_else(|| Error::Gpu(format!("kernel {name} was not built")))?;
            pipelines.push((
                k,
                ComputePipeline::new(
                    &ctx,
                    &layout,
                    compiled.name,
                    compiled.spirv,
                    compiled.workgroup_size,
                )?,
            ));
        }
        let recorder = Recorder::new(&ctx)?;
        let renderer = GpuRenderer {
            pipelines,
            layout,
            recorder,
            ctx,
            stack_budget: None,
        };
        renderer.check_validation()?;
        Ok(renderer)
    }

    /// Caps the bytes of one tile's stacks and frame buffer (default: half the largest
    /// device-local heap), which makes frames split into more tiles.
    pub fn with_stack_budget(mut self, bytes: u64) -> Self {
        self.stack_budget = Some(bytes);
        self
    }

    pub fn device(&self) -> &DeviceInfo {
        &self.ctx.info
    }

    pub fn validation_enabled(&self) -> bool {
        self.ctx.validation_enabled()
    }

    fn check_validation(&self) -> Result<()> {
        let errors = self.ctx.take_validation_errors();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(Error::Validation(errors))
        }
    }

    fn pipeline(&self, k: ThesisKernel) -> &ComputePipeline {
        &self
            .pipelines
            .iter()
            .find(|(p, _)| *p == k)
            .expect("all six are built")
            .1
    }

    fn upload<T: bytemuck::Pod>(
        &mut self,
        name: &str,
        data: &[T],
        usage: vk::BufferUsageFlags,
    ) -> Result<(Buffer, Buffer)> {
        let size = std::mem::size_of_val(data) as u64;
        let mut staging = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: &format!("{name} (staging)"),
                size,
                usage: vk::BufferUsageFlags::TRANSFER_SRC,
                location: MemoryLocation::CpuToGpu,
            },
        )?;
        staging.write(data)?;
        let device = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name,
                size,
                usage: usage | vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuOnly,
            },
        )?;
        Ok((staging, device))
    }

    /// Renders `scene` at `settings`: the same picture as the CPU reference, in f32.
    pub fn render(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
    ) -> Result<(Image, FrameProfile)> {
        settings.check()?;
        if settings.depth > MAX_THESIS_DEPTH {
            return Err(Error::Invalid(format!(
                "depth {}: the thesis schedule walks the full ray tree ({} kernel launches per \
                 tile) and accepts depths up to {MAX_THESIS_DEPTH}",
                settings.depth,
                4u64 << settings.depth
            )));
        }
        let host_start = Instant::now();
        let pixels = settings.pixel_count() as u64;
        let plan = plan_tiles(&self.ctx.info, pixels, settings.depth, self.stack_budget)?;

        // Upload: scene data and frame constants through staging buffers, one submit.
        let upload_start = Instant::now();
        let gpu = GpuScene::new(scene);
        let params = gpu.params(&scene.view(settings), settings.depth);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let uploads = [
            self.upload(
                "frame params",
                &[params],
                vk::BufferUsageFlags::UNIFORM_BUFFER,
            )?,
            self.upload("spheres", &gpu.spheres, storage)?,
            self.upload("triangles", &gpu.triangles, storage)?,
            self.upload("materials", &gpu.materials, storage)?,
            self.upload("lights", &gpu.lights, storage)?,
        ];
        self.recorder.begin()?;
        for (staging, device) in &uploads {
            self.recorder.copy(staging, 0, device, 0, staging.size);
        }
        self.recorder.submit_and_wait()?;
        let upload_ms = ms(upload_start);
        let [params_buf, spheres, triangles, materials, lights] = uploads.map(|(_, device)| device);

        let stack = |name: &str, size: u64, usage: vk::BufferUsageFlags, location| {
            Buffer::new(
                &self.ctx,
                &BufferDesc {
                    name,
                    size,
                    usage,
                    location,
                },
            )
        };
        let hit_stack = stack(
            "hit stack",
            plan.hit_stack_bytes,
            storage,
            MemoryLocation::GpuOnly,
        )?;
        let color_stack = stack(
            "colour stack",
            plan.color_stack_bytes,
            storage,
            MemoryLocation::GpuOnly,
        )?;
        let frame_buffer = stack(
            "tile frame buffer",
            plan.frame_buffer_bytes,
            storage | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let readback = stack(
            "frame readback",
            pixels * PIXEL_BYTES,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let counters = stack(
            "ray counters",
            RAY_COUNTER_BYTES,
            storage | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let counters_readback = stack(
            "ray counters readback",
            RAY_COUNTER_BYTES,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let set = DescriptorSet::new(
            &self.ctx,
            &self.layout,
            &[
                &params_buf,
                &spheres,
                &triangles,
                &materials,
                &lights,
                &hit_stack,
                &color_stack,
                &frame_buffer,
                &counters,
            ],
        )?;

        let walk = thesis_walk(settings.depth);
        let queries = (plan.tiles as usize * walk.len() * 2 + 2) as u32;
        let mut timestamps = TimestampPool::new(&self.ctx, queries)?;
        let bottom = vk::PipelineStageFlags::BOTTOM_OF_PIPE;

        self.recorder.begin()?;
        let cmd = self.recorder.raw;
        let stamp = |timestamps: &mut Option<TimestampPool>| {
            timestamps
                .as_mut()
                .map(|t| t.write(cmd, bottom))
                .transpose()
        };
        if let Some(t) = timestamps.as_mut() {
            t.reset(cmd);
        }
        self.recorder.fill(&counters, 0);
        // The kernels count into zeroed counters.
        self.recorder
            .barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE);
        let frame_start = stamp(&mut timestamps)?;
        let mut marks = Vec::with_capacity(walk.len() * plan.tiles as usize);
        for tile in 0..plan.tiles {
            let tile_start = tile * plan.tile_pixels;
            let tile_pixels = plan.tile_pixels.min(pixels - tile_start);
            for launch in &walk {
                let pipeline = self.pipeline(launch.kernel);
                // One invocation per pixel, in the workgroup size the shader declares.
                let groups = tile_pixels.div_ceil(u64::from(pipeline.workgroup_size[0])) as u32;
                let push = StepParams {
                    slot: launch.slot,
                    color_pos: launch.color_pos,
                    tile_start: tile_start as u32,
                    tile_pixels: tile_pixels as u32,
                    leaf: u32::from(launch.leaf),
                    ray_kind: launch.ray as u32,
                };
                let before = stamp(&mut timestamps)?;
                self.recorder.dispatch(
                    pipeline,
                    &self.layout,
                    &set,
                    bytemuck::bytes_of(&push),
                    groups,
                );
                let after = stamp(&mut timestamps)?;
                marks.push(Mark {
                    kernel: launch.kernel,
                    level: launch.level,
                    tile: tile as u32,
                    span: before.zip(after),
                });
                // Every launch reads what the one before it wrote (stacks, frame buffer).
                self.recorder
                    .barrier(Access::COMPUTE_READ_WRITE, Access::COMPUTE_READ_WRITE);
            }
            // final_color's tile goes to its place in the host-visible frame ...
            self.recorder
                .barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ);
            self.recorder.copy(
                &frame_buffer,
                0,
                &readback,
                tile_start * PIXEL_BYTES,
                tile_pixels * PIXEL_BYTES,
            );
            // ... before the next tile's final_color overwrites the tile frame buffer.
            self.recorder
                .barrier(Access::TRANSFER_READ, Access::COMPUTE_READ_WRITE);
        }
        // The host reads the frame once the copies are done.
        self.recorder
            .barrier(Access::TRANSFER_WRITE, Access::HOST_READ);
        let frame_end = stamp(&mut timestamps)?;
        // Outside the timed span: the ray counters, once the last kernel has counted.
        self.recorder
            .barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ);
        self.recorder
            .copy(&counters, 0, &counters_readback, 0, RAY_COUNTER_BYTES);
        self.recorder
            .barrier(Access::TRANSFER_WRITE, Access::HOST_READ);
        self.recorder.submit_and_wait()?;
        self.check_validation()?;

        let (frame_ms, dispatches) = match &timestamps {
            Some(t) => read_timings(t, frame_start.zip(frame_end), &marks)?,
            None => (None, Vec::new()),
        };
        let download_start = Instant::now();
        let image = read_image(&readback, settings)?;
        let download_ms = ms(download_start);
        let rays = read_rays(&counters_readback)?;
        let info = &self.ctx.info;
        Ok((
            image,
            FrameProfile {
                device: info.name.clone(),
                driver: format!("{} {}", info.driver_name, info.driver_info)
                    .trim()
                    .to_owned(),
                frame_ms,
                dispatches,
                tiles: plan,
                upload_ms,
                download_ms,
                host_ms: ms(host_start),
                rays,
            },
        ))
    }
}

/// A recorded launch and the indices of its two timestamps.
struct Mark {
    kernel: ThesisKernel,
    level: u32,
    tile: u32,
    span: Option<(u32, u32)>,
}

fn read_timings(
    t: &TimestampPool,
    frame: Option<(u32, u32)>,
    marks: &[Mark],
) -> Result<(Option<f64>, Vec<DispatchTiming>)> {
    let values = t.read()?;
    let frame_ms = frame.map(|(a, b)| t.elapsed_ms(&values, a, b));
    let dispatches = marks
        .iter()
        .filter_map(|m| {
            m.span.map(|(a, b)| DispatchTiming {
                kernel: m.kernel.name(),
                level: m.level,
                tile: m.tile,
                start_ms: frame.map_or(0.0, |(f, _)| t.elapsed_ms(&values, f, a)),
                ms: t.elapsed_ms(&values, a, b),
            })
        })
        .collect();
    Ok((frame_ms, dispatches))
}

fn read_image(readback: &Buffer, settings: &RenderSettings) -> Result<Image> {
    let floats: &[f32] = bytemuck::try_cast_slice(readback.read()?)
        .map_err(|e| Error::Gpu(format!("reading the frame back: {e}")))?;
    Ok(Image {
        width: settings.width,
        height: settings.height,
        pixels: floats
            .chunks_exact(4)
            .take(settings.pixel_count())
            .map(|p| [p[0], p[1], p[2]])
            .collect(),
    })
}

fn read_rays(readback: &Buffer) -> Result<RayCounts> {
    let words: &[u32] = bytemuck::try_cast_slice(&readback.read()?[..RAY_COUNTER_BYTES as usize])
        .map_err(|e| Error::Gpu(format!("reading the ray counters: {e}")))?;
    let count = |k: RayKind| {
        let i = 2 * k as usize;
        u64::from(words[i]) | (u64::from(words[i + 1]) << 32)
    };
    Ok(RayCounts {
        primary: count(RayKind::Primary),
        shadow: count(RayKind::Shadow),
        reflected: count(RayKind::Reflected),
        refracted: count(RayKind::Refracted),
    })
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
