//! The vk layer on its own, with the validation layer on: specialization constants (a
//! workgroup size among them), 3-D and indirect dispatch, buffer-range barriers, build-time
//! kernel variants, optional device features, recordings that keep what they use alive,
//! the huge-page advice for a CPU device's buffers, and the errors that safe code gets for
//! misuse. Runs the test kernel glsl/test/probe.comp.

use std::sync::Arc;

use paprsek::gpu::kernels::kernel;
use paprsek::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, Context, ContextOptions, DescriptorKind,
    DescriptorSet, DeviceFeatures, KernelCode, MemoryLocation, PipelineLayout, Recorder,
    Specialization, TimestampPool, DEDICATED_READBACK_FROM,
};

mod common;

use common::{context, device_options as options};

/// The push constants of probe.comp: grid width, height, depth, and what to add.
fn push(grid: [u32; 3], add: u32) -> Vec<u8> {
    [grid[0], grid[1], grid[2], add]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect()
}

/// probe.comp's device: its layout takes `push`'s 16 bytes.
type Probe = common::Kernels;

impl Probe {
    fn new(features: DeviceFeatures) -> Probe {
        Probe::open(features, 16)
    }

    fn pipeline(
        &self,
        variant: &str,
        spec: &[Specialization],
    ) -> paprsek::vk::Result<Arc<ComputePipeline>> {
        let k = kernel("test/probe", variant).unwrap();
        ComputePipeline::new(
            &self.ctx,
            &self.layout,
            &self.cache,
            KernelCode {
                name: k.name,
                spirv: k.spirv,
            },
            spec,
        )
    }

    fn buffer(
        &self,
        name: &str,
        bytes: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Buffer {
        Buffer::new(
            &self.ctx,
            &BufferDesc {
                name,
                size: bytes,
                usage,
                location,
            },
        )
        .unwrap()
    }

    /// A device-local buffer holding 0, 1, 2, ... `n - 1`, and a readback buffer for it.
    fn values(&mut self, n: u32) -> (Arc<Buffer>, Arc<Buffer>) {
        let bytes = 4 * u64::from(n);
        let mut staging = self.buffer(
            "staging",
            bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        );
        staging.write(&(0..n).collect::<Vec<u32>>()).unwrap();
        let values = Arc::new(self.buffer(
            "values",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        ));
        let readback = Arc::new(self.buffer(
            "readback",
            bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        ));
        self.recorder.begin().unwrap();
        self.recorder
            .copy(&Arc::new(staging), 0, &values, 0, bytes)
            .unwrap();
        self.recorder.submit_and_wait().unwrap();
        (values, readback)
    }

    /// Ends the open recording with the copy of `values` into `readback`, submits it, and
    /// returns what the GPU left there, failing on any validation error.
    fn finish(&mut self, values: &Arc<Buffer>, readback: &Arc<Buffer>) -> Vec<u32> {
        let r = &mut self.recorder;
        r.barrier(Access::COMPUTE_READ_WRITE, Access::TRANSFER_READ)
            .unwrap();
        r.copy(values, 0, readback, 0, values.size).unwrap();
        r.barrier(Access::TRANSFER_WRITE, Access::HOST_READ)
            .unwrap();
        r.submit_and_wait().unwrap();
        self.assert_valid();
        bytemuck::cast_slice(readback.read().unwrap()).to_vec()
    }

    fn assert_valid(&self) {
        let errors = self.ctx.take_validation_errors();
        assert!(
            errors.is_empty(),
            "validation errors:\n{}",
            errors.join("\n")
        );
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn specialized_3d_dispatches_with_a_range_barrier_between_them() {
    let mut p = Probe::new(DeviceFeatures::default());
    let grid = [10, 3, 2];
    let n = grid.iter().product::<u32>();
    let (values, readback) = p.values(n);
    // Workgroups of 8 (from the default 32) and SCALE 3.
    let pipeline = p
        .pipeline(
            "",
            &[
                Specialization { id: 0, value: 8 },
                Specialization { id: 1, value: 3 },
            ],
        )
        .unwrap();
    assert_eq!(pipeline.workgroup_size, [8, 1, 1]);
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    let groups = [grid[0].div_ceil(8), grid[1], grid[2]];
    let bytes = 4 * u64::from(n);
    p.recorder.begin().unwrap();
    p.recorder
        .dispatch(&pipeline, &set, &push(grid, 5), groups)
        .unwrap();
    p.recorder
        .buffer_barrier(
            &values,
            0,
            bytes,
            Access::COMPUTE_READ_WRITE,
            Access::COMPUTE_READ_WRITE,
        )
        .unwrap();
    p.recorder
        .dispatch(&pipeline, &set, &push(grid, 1), groups)
        .unwrap();
    // The recording holds what it references: these may go before the submission.
    drop((pipeline, set));
    let want: Vec<u32> = (0..n).map(|i| (i * 3 + 5) * 3 + 1).collect();
    assert_eq!(p.finish(&values, &readback), want);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn an_indirect_dispatch_reads_its_group_counts_from_the_gpu() {
    let mut p = Probe::new(DeviceFeatures::default());
    let grid = [64, 2, 3];
    let n = grid.iter().product::<u32>();
    let (values, readback) = p.values(n);
    let pipeline = p.pipeline("", &[]).unwrap();
    assert_eq!(pipeline.workgroup_size, [32, 1, 1], "the default width");
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    let arguments = Arc::new(p.buffer(
        "dispatch arguments",
        16,
        vk::BufferUsageFlags::INDIRECT_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    ));
    // Only the first row of groups in x: half the grid's width runs.
    let groups: Vec<u8> = [1u32, 2, 3].iter().flat_map(|v| v.to_ne_bytes()).collect();
    p.recorder.begin().unwrap();
    p.recorder.update(&arguments, 0, &groups).unwrap();
    p.recorder
        .barrier(Access::TRANSFER_WRITE, Access::INDIRECT_READ)
        .unwrap();
    p.recorder
        .dispatch_indirect(&pipeline, &set, &push(grid, 7), &arguments, 0)
        .unwrap();
    let got = p.finish(&values, &readback);
    for (i, v) in got.iter().enumerate() {
        let x = i as u32 % grid[0];
        let want = if x < 32 { i as u32 + 7 } else { i as u32 };
        assert_eq!(*v, want, "value {i}");
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn optional_features_are_enabled_only_when_asked_for_and_present() {
    let present = context(DeviceFeatures::default()).info.features;
    let all = DeviceFeatures {
        float64: true,
        int64: true,
        int64_atomics: true,
    };
    match Context::new(&options(all)) {
        Ok(ctx) => {
            assert_eq!(
                present, all,
                "opened with features the device says it lacks"
            );
            assert_eq!(ctx.enabled, all);
        }
        Err(e) => {
            let missing = all.missing_from(&present);
            assert!(!missing.is_empty(), "refused although present: {e}");
            assert!(matches!(e, paprsek::vk::Error::Unsupported(_)), "{e}");
            for name in missing {
                assert!(e.to_string().contains(name), "{e} should name {name}");
            }
        }
    }
    let plain = context(DeviceFeatures::default());
    assert_eq!(plain.enabled, DeviceFeatures::default());
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_float64_variant_runs_with_the_feature_and_computes_the_same() {
    let present = context(DeviceFeatures::default()).info.features;
    if !present.float64 {
        eprintln!("this device has no shaderFloat64: nothing to run");
        return;
    }
    let mut p = Probe::new(DeviceFeatures {
        float64: true,
        ..DeviceFeatures::default()
    });
    let grid = [100, 1, 1];
    let (values, readback) = p.values(100);
    let pipeline = p
        .pipeline("f64", &[Specialization { id: 1, value: 4 }])
        .unwrap();
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    p.recorder.begin().unwrap();
    p.recorder
        .dispatch(&pipeline, &set, &push(grid, 2), [4, 1, 1])
        .unwrap();
    assert_eq!(
        p.finish(&values, &readback),
        (0..100).map(|i| i * 4 + 2).collect::<Vec<u32>>()
    );

    // Without the feature enabled, the validation layer refuses the f64 kernel.
    let without = Probe::new(DeviceFeatures::default());
    let _ = without.pipeline("f64", &[]);
    assert!(
        !without.ctx.take_validation_errors().is_empty(),
        "a Float64 kernel on a device without shaderFloat64 enabled went unreported"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn misuse_is_an_error_not_undefined_behaviour() {
    let mut p = Probe::new(DeviceFeatures::default());
    let (values, readback) = p.values(16);
    let pipeline = p.pipeline("", &[]).unwrap();
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    let message = |r: paprsek::vk::Result<()>| r.unwrap_err().to_string();

    assert!(message(
        p.recorder
            .dispatch(&pipeline, &set, &push([1, 1, 1], 0), [1, 1, 1])
    )
    .contains("outside a recording"));
    p.recorder.begin().unwrap();
    assert!(message(p.recorder.begin()).contains("already open"));
    assert!(
        message(p.recorder.dispatch(&pipeline, &set, &[0; 8], [1, 1, 1]))
            .contains("push constants")
    );
    assert!(message(p.recorder.copy(&values, 8, &readback, 0, 64)).contains("outside"));
    assert!(message(p.recorder.update(&values, 0, &[1, 2, 3])).contains("multiples of 4"));
    p.recorder.submit_and_wait().unwrap();

    let Err(e) = p.pipeline("", &[Specialization { id: 9, value: 1 }]) else {
        panic!("an unknown specialization constant was accepted");
    };
    assert!(
        e.to_string().contains("no specialization constant 9"),
        "{e}"
    );
    let Err(e) = DescriptorSet::new(&p.ctx, &p.layout, &[]) else {
        panic!("a set without its buffer was made");
    };
    assert!(e.to_string().contains("binding 0 has no buffer"), "{e}");
    let Err(e) = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values), (1, &values)]) else {
        panic!("a set with a binding the layout lacks was made");
    };
    assert!(e.to_string().contains("not in the layout"), "{e}");
    // A layout whose binding 0 is a uniform buffer does not fit the kernel's storage buffer.
    let uniform = PipelineLayout::new(&p.ctx, &[DescriptorKind::UniformBuffer], 16).unwrap();
    let k = kernel("test/probe", "").unwrap();
    let Err(e) = ComputePipeline::new(
        &p.ctx,
        &uniform,
        &p.cache,
        KernelCode {
            name: k.name,
            spirv: k.spirv,
        },
        &[],
    ) else {
        panic!("a pipeline on a mismatched layout was made");
    };
    assert!(
        e.to_string().contains("binds `Values` as StorageBuffer"),
        "{e}"
    );
    // A texel binding takes only a buffer made for texels.
    let texels = PipelineLayout::new(&p.ctx, &[DescriptorKind::UniformTexels], 16).unwrap();
    let Err(e) = DescriptorSet::new(&p.ctx, &texels, &[(0, &values)]) else {
        panic!("a storage buffer was bound as texels");
    };
    assert!(e.to_string().contains("UNIFORM_TEXEL_BUFFER"), "{e}");
    let texel_buffer = Arc::new(p.buffer(
        "texels",
        64,
        vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        MemoryLocation::GpuOnly,
    ));
    DescriptorSet::new(&p.ctx, &texels, &[(0, &texel_buffer)]).unwrap();
    p.assert_valid();
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn what_another_device_made_is_refused_everywhere() {
    // Two contexts on the same physical device are two Vulkan devices: a handle of one
    // given to the other is undefined behaviour, which safe code must not reach.
    let mut p = Probe::new(DeviceFeatures::default());
    let other = Probe::new(DeviceFeatures::default());
    let (values, readback) = p.values(16);
    let foreign = Arc::new(other.buffer(
        "foreign",
        64,
        vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::GpuOnly,
    ));
    let message = |r: paprsek::vk::Result<()>| r.unwrap_err().to_string();
    let Err(e) = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &foreign)]) else {
        panic!("a set with another device's buffer was made");
    };
    assert!(e.to_string().contains("made on another device"), "{e}");
    let Err(e) = DescriptorSet::new(&p.ctx, &other.layout, &[(0, &values)]) else {
        panic!("a set on another device's layout was made");
    };
    assert!(e.to_string().contains("another device"), "{e}");
    let k = kernel("test/probe", "").unwrap();
    let code = KernelCode {
        name: k.name,
        spirv: k.spirv,
    };
    let Err(e) = ComputePipeline::new(&p.ctx, &other.layout, &p.cache, code, &[]) else {
        panic!("a pipeline on another device's layout was made");
    };
    assert!(e.to_string().contains("another device"), "{e}");
    let foreign_pipeline = other.pipeline("", &[]).unwrap();
    let foreign_set = DescriptorSet::new(&other.ctx, &other.layout, &[(0, &foreign)]).unwrap();
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    let pipeline = p.pipeline("", &[]).unwrap();
    p.recorder.begin().unwrap();
    let r = &mut p.recorder;
    let grid = push([1, 1, 1], 0);
    assert!(
        message(r.dispatch(&foreign_pipeline, &set, &grid, [1, 1, 1])).contains("another device")
    );
    assert!(
        message(r.dispatch(&pipeline, &foreign_set, &grid, [1, 1, 1])).contains("another device")
    );
    assert!(message(r.copy(&foreign, 0, &readback, 0, 16)).contains("another device"));
    assert!(message(r.fill(&foreign, 0)).contains("another device"));
    assert!(message(r.buffer_barrier(
        &foreign,
        0,
        16,
        Access::COMPUTE_READ_WRITE,
        Access::TRANSFER_READ
    ))
    .contains("another device"));
    let foreign_pool = TimestampPool::new(&other.ctx, 2).unwrap();
    if let Some(pool) = foreign_pool {
        assert!(message(r.reset_timestamps(&pool)).contains("another device"));
    }
    r.submit_and_wait().unwrap();
    p.assert_valid();
    other.assert_valid();
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn buffers_serve_only_the_uses_they_were_made_for_within_the_devices_limits() {
    let mut p = Probe::new(DeviceFeatures::default());
    let (values, readback) = p.values(16);
    let pipeline = p.pipeline("", &[]).unwrap();
    let set = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &values)]).unwrap();
    let message = |r: paprsek::vk::Result<()>| r.unwrap_err().to_string();
    let only = |p: &Probe, usage| Arc::new(p.buffer("narrow", 64, usage, MemoryLocation::GpuOnly));
    let storage_only = only(&p, vk::BufferUsageFlags::STORAGE_BUFFER);
    let transfer_only = only(&p, vk::BufferUsageFlags::TRANSFER_DST);
    // A storage binding needs a storage buffer.
    let Err(e) = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &transfer_only)]) else {
        panic!("a transfer-only buffer was bound as storage");
    };
    assert!(e.to_string().contains("without STORAGE_BUFFER"), "{e}");
    // A buffer past the device's storage range cannot be bound whole.
    let range = u64::from(p.ctx.info.max_storage_buffer_range);
    if range < 1 << 30 {
        let huge = Arc::new(p.buffer(
            "huge",
            range + 16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuOnly,
        ));
        let Err(e) = DescriptorSet::new(&p.ctx, &p.layout, &[(0, &huge)]) else {
            panic!("a buffer past maxStorageBufferRange was bound");
        };
        assert!(
            e.to_string().contains("larger than a storage buffer"),
            "{e}"
        );
    }
    p.recorder.begin().unwrap();
    let r = &mut p.recorder;
    assert!(message(r.copy(&storage_only, 0, &readback, 0, 16)).contains("TRANSFER_SRC"));
    assert!(message(r.copy(&values, 0, &storage_only, 0, 16)).contains("TRANSFER_DST"));
    assert!(message(r.fill(&storage_only, 0)).contains("TRANSFER_DST"));
    assert!(message(r.update(&storage_only, 0, &[0; 4])).contains("TRANSFER_DST"));
    let grid = push([1, 1, 1], 0);
    assert!(
        message(r.dispatch_indirect(&pipeline, &set, &grid, &values, 0))
            .contains("INDIRECT_BUFFER")
    );
    // No dispatch past maxComputeWorkGroupCount, on any axis.
    let max = p.ctx.info.max_workgroup_count;
    for axis in 0..3 {
        let mut groups = [1, 1, 1];
        groups[axis] = max[axis].saturating_add(1);
        if groups[axis] > max[axis] {
            assert!(
                message(r.dispatch(&pipeline, &set, &grid, groups))
                    .contains("maxComputeWorkGroupCount"),
                "axis {axis}"
            );
        }
    }
    r.submit_and_wait().unwrap();
    p.assert_valid();
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn timestamps_need_their_reset_and_reading_them_never_waits() {
    let mut p = Probe::new(DeviceFeatures::default());
    let Some(pool) = TimestampPool::new(&p.ctx, 4).unwrap() else {
        eprintln!("the device has no timestamps");
        return;
    };
    let stage = vk::PipelineStageFlags::BOTTOM_OF_PIPE;
    let message = |r: paprsek::vk::Result<u32>| r.unwrap_err().to_string();
    p.recorder.begin().unwrap();
    assert!(message(p.recorder.timestamp(&pool, stage)).contains("not reset"));
    p.recorder.reset_timestamps(&pool).unwrap();
    p.recorder.timestamp(&pool, stage).unwrap();
    p.recorder.timestamp(&pool, stage).unwrap();
    // Recorded, not submitted: reading is an error, not a wait for ever.
    let e = pool.read().unwrap_err().to_string();
    assert!(e.contains("not written yet"), "{e}");
    p.recorder.submit_and_wait().unwrap();
    assert_eq!(pool.read().unwrap().len(), 2);
    // A reset belongs to its recording: the next one resets again.
    p.recorder.begin().unwrap();
    assert!(message(p.recorder.timestamp(&pool, stage)).contains("not reset"));
    p.recorder.submit_and_wait().unwrap();
    p.assert_valid();
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn synchronization_validation_reports_a_missing_barrier() {
    // What `paprsek view` turns on for its swapchain: a copy that reads what the copy
    // before it wrote, with no barrier between, is a read-after-write hazard.
    let ctx = Context::new(&ContextOptions {
        sync_validation: true,
        ..options(DeviceFeatures::default())
    })
    .expect("a device with the validation layer");
    let buffer = |name: &str| {
        Arc::new(
            Buffer::new(
                &ctx,
                &BufferDesc {
                    name,
                    size: 256,
                    usage: vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST,
                    location: MemoryLocation::GpuOnly,
                },
            )
            .unwrap(),
        )
    };
    let (a, b, c) = (buffer("a"), buffer("b"), buffer("c"));
    let mut recorder = Recorder::new(&ctx).unwrap();
    for with_barrier in [false, true] {
        recorder.begin().unwrap();
        recorder.fill(&a, 7).unwrap();
        recorder
            .barrier(Access::TRANSFER_WRITE, Access::TRANSFER_READ)
            .unwrap();
        recorder.copy(&a, 0, &b, 0, 256).unwrap();
        if with_barrier {
            recorder
                .barrier(Access::TRANSFER_WRITE, Access::TRANSFER_READ)
                .unwrap();
        }
        recorder.copy(&b, 0, &c, 0, 256).unwrap();
        recorder.submit_and_wait().unwrap();
        // The next round's first write must wait for this round's reads and writes.
        recorder.begin().unwrap();
        recorder
            .barrier(Access::TRANSFER_WRITE, Access::TRANSFER_WRITE)
            .unwrap();
        recorder.submit_and_wait().unwrap();
        let errors = ctx.take_validation_errors();
        if with_barrier {
            assert!(errors.is_empty(), "{errors:?}");
        } else {
            assert!(
                errors
                    .iter()
                    .any(|e| e.contains("SYNC-HAZARD-READ-AFTER-WRITE")),
                "no hazard reported: {errors:?}"
            );
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_forced_memory_budget_is_reported_and_enforced_and_freed_memory_returns_to_it() {
    let ctx = Context::new(&ContextOptions {
        memory_budget: Some(1 << 20),
        ..options(DeviceFeatures::default())
    })
    .unwrap();
    assert_eq!(ctx.info.memory_budget, Some(1 << 20));
    assert_eq!(ctx.info.usable_bytes(), 1 << 20);
    let desc = |name, size| BufferDesc {
        name,
        size,
        usage: vk::BufferUsageFlags::STORAGE_BUFFER,
        location: MemoryLocation::GpuOnly,
    };
    let first = Buffer::new(&ctx, &desc("first", 600 << 10)).unwrap();
    match Buffer::new(&ctx, &desc("second", 600 << 10)) {
        Err(paprsek::vk::Error::OutOfMemory { memory, doing }) => {
            assert_eq!(memory, paprsek::vk::Memory::Device);
            assert!(doing.contains("`second`"), "{doing}");
        }
        Err(other) => panic!("expected out of memory, got {other}"),
        Ok(_) => panic!("a buffer past the budget was made"),
    }
    drop(first);
    // What the first held is back in the budget.
    Buffer::new(&ctx, &desc("second", 600 << 10)).unwrap();
}

/// A device-local buffer of `bytes` that transfers can fill.
fn fillable(ctx: &Context, bytes: u64) -> Arc<Buffer> {
    Arc::new(
        Buffer::new(
            ctx,
            &BufferDesc {
                name: "filled",
                size: bytes,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuOnly,
            },
        )
        .unwrap(),
    )
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn no_work_is_started_past_the_deadline() {
    let ctx = Context::new(&ContextOptions {
        deadline: Some(paprsek::deadline::Deadline::after(
            std::time::Duration::ZERO,
        )),
        ..options(DeviceFeatures::default())
    })
    .unwrap();
    let mut recorder = Recorder::new(&ctx).unwrap();
    let buffer = fillable(&ctx, 1 << 20);
    recorder.begin().unwrap();
    recorder.fill(&buffer, 7).unwrap();
    match recorder.submit_and_wait() {
        Err(paprsek::vk::Error::Timeout { limit, doing }) => {
            assert!(
                matches!(limit, paprsek::vk::TimeLimit::Deadline { .. }),
                "{limit:?}"
            );
            assert_eq!(doing, "starting GPU work");
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    // Nothing was submitted: the recorder can record again.
    recorder.begin().unwrap();
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_submission_past_its_limit_is_abandoned_and_the_recorder_refuses_more() {
    // 128 MiB to fill takes milliseconds on any device; the limit is a nanosecond.
    let ctx = Context::new(&ContextOptions {
        submission_limit: Some(std::time::Duration::from_nanos(1)),
        ..options(DeviceFeatures::default())
    })
    .unwrap();
    let mut recorder = Recorder::new(&ctx).unwrap();
    let buffer = fillable(&ctx, 128 << 20);
    recorder.begin().unwrap();
    recorder.fill(&buffer, 7).unwrap();
    match recorder.submit_and_wait() {
        Err(paprsek::vk::Error::Timeout { limit, .. }) => {
            assert!(
                matches!(limit, paprsek::vk::TimeLimit::Submission { .. }),
                "{limit:?}"
            );
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    // Abandoned: it cannot be recorded again, and dropping everything neither waits nor
    // frees what the GPU may still use.
    assert!(recorder.begin().is_err());
    drop(buffer);
    drop(recorder);
    drop(ctx);
}

/// The `VmFlags` of the mapping in /proc/self/smaps that holds `address`.
fn mapping_flags(address: usize) -> Option<String> {
    let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
    let mut inside = false;
    for line in smaps.lines() {
        let range = line.split_whitespace().next().unwrap_or("");
        if let Some((lo, hi)) = range.split_once('-') {
            if let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
            {
                inside = (lo..hi).contains(&address);
                continue;
            }
        }
        if inside {
            if let Some(flags) = line.strip_prefix("VmFlags:") {
                return Some(flags.trim().to_owned());
            }
        }
    }
    None
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_cpu_devices_large_buffers_are_advised_for_huge_pages() {
    let ctx = context(DeviceFeatures::default());
    if !ctx.info.is_cpu() || !std::path::Path::new("/sys/kernel/mm/transparent_hugepage").exists() {
        eprintln!("skipped: not a CPU device on a kernel with transparent huge pages");
        return;
    }
    let buffer = Buffer::new(
        &ctx,
        &BufferDesc {
            name: "queues",
            size: 16 << 20,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuOnly,
        },
    )
    .unwrap();
    // A CPU device's memory is the host's, mapped: its middle lies in whole huge pages.
    let bytes = buffer.read().unwrap();
    let middle = bytes.as_ptr() as usize + bytes.len() / 2;
    let flags = mapping_flags(middle).expect("the buffer's memory is mapped");
    // `hg`: the mapping was advised with MADV_HUGEPAGE.
    assert!(
        flags.split_whitespace().any(|f| f == "hg"),
        "flags of the buffer's mapping: {flags}"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn large_readbacks_get_memory_of_their_own() {
    let ctx = context(DeviceFeatures::default());
    let readback = |name, size| {
        Buffer::new(
            &ctx,
            &BufferDesc {
                name,
                size,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            },
        )
        .unwrap()
    };
    // A small readback first, as the ray counters' is, takes the start of a shared block.
    let counters = readback("counters", 4096);
    let frame = readback("frame", DEDICATED_READBACK_FROM);
    assert_eq!(frame.placement(), (0, true), "the frame's readback");
    let (_, counters_own) = counters.placement();
    assert!(!counters_own, "a small readback shares a block");
    let second = readback("second small", 4096);
    assert!(!second.placement().1);
}
