//! Frames for a PNG, quantized on the GPU (glsl/output/to_rgb8.comp): the kernel against
//! the host's `image::quantize` on every kind of value (ties, neighbours of ties, values
//! out of [0, 1], NaN and infinities by bit pattern), and whole frames against the host's
//! quantization of the same frame's floats, under every schedule, tiled or not, at sizes
//! whose values do not fill the last word.

use std::sync::Arc;

use paprsek::gpu::kernels::kernel;
use paprsek::image::{is_non_finite_bits, quantize};
use paprsek::vk::{
    vk, Access, Buffer, BufferDesc, ComputePipeline, DescriptorKind, DescriptorSet, DeviceFeatures,
    KernelCode, MemoryLocation, PipelineCache, PipelineLayout, Recorder,
};
use paprsek::RenderSettings;

mod common;

/// Every float the kernel must quantize as the host does: each tie (k + 0.5) / 255 and its
/// float neighbours, 0 and -0, the ends of [0, 1] and beyond them, the smallest floats,
/// NaN (quiet and signalling) and both infinities, and a sweep of [0, 1.1].
fn hard_values() -> Vec<f32> {
    let mut values = Vec::new();
    for k in 0..256u32 {
        for v in [k as f32 / 255.0, (k as f32 + 0.5) / 255.0] {
            let bits = v.to_bits();
            values.extend([
                f32::from_bits(bits.saturating_sub(1)),
                v,
                f32::from_bits(bits + 1),
            ]);
        }
    }
    values.extend([
        0.0,
        -0.0,
        1.0,
        f32::from_bits(1.0f32.to_bits() + 1),
        -1e-30,
        1e30,
        f32::MIN_POSITIVE,
        f32::from_bits(1),
        f32::MAX,
        f32::MIN,
        f32::NAN,
        f32::from_bits(0x7f80_0001),
        f32::from_bits(0xffc0_0000),
        f32::INFINITY,
        f32::NEG_INFINITY,
    ]);
    values.extend((0..20_000).map(|i| i as f32 * 1.1 / 20_000.0));
    // Not a multiple of 4: the last word is part-filled.
    values.push(0.25);
    values.truncate(values.len() - values.len() % 4 + 3);
    values
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_kernel_quantizes_every_value_as_the_host_and_counts_the_non_finite() {
    let ctx = common::context(DeviceFeatures::default());
    let values = hard_values();
    let layout = PipelineLayout::new(&ctx, &[DescriptorKind::StorageBuffer; 3], 4).unwrap();
    let cache = PipelineCache::new(&ctx).unwrap();
    let compiled = kernel("output/to_rgb8", "").unwrap();
    let pipeline = ComputePipeline::new(
        &ctx,
        &layout,
        &cache,
        KernelCode {
            name: compiled.name,
            spirv: compiled.spirv,
        },
        &[],
    )
    .unwrap();
    let buffer = |name, size, usage| {
        Arc::new(
            Buffer::new(
                &ctx,
                &BufferDesc {
                    name,
                    size,
                    usage: vk::BufferUsageFlags::STORAGE_BUFFER | usage,
                    location: MemoryLocation::CpuToGpu,
                },
            )
            .unwrap(),
        )
    };
    let mut floats = buffer(
        "floats",
        4 * values.len() as u64,
        vk::BufferUsageFlags::empty(),
    );
    Arc::get_mut(&mut floats).unwrap().write(&values).unwrap();
    let words = values.len().div_ceil(4) as u64;
    let bytes = buffer("bytes", 4 * words, vk::BufferUsageFlags::empty());
    let count = buffer("count", 4, vk::BufferUsageFlags::TRANSFER_DST);
    let set = DescriptorSet::new(&ctx, &layout, &[(0, &floats), (1, &bytes), (2, &count)]).unwrap();
    let mut recorder = Recorder::new(&ctx).unwrap();
    recorder.begin().unwrap();
    recorder.fill(&count, 0).unwrap();
    recorder
        .barrier(Access::TRANSFER_WRITE, Access::COMPUTE_READ_WRITE)
        .unwrap();
    // Two rows of workgroups, as a frame of more than 8 million values takes.
    let groups = words.div_ceil(64) as u32;
    recorder
        .dispatch(
            &pipeline,
            &set,
            &(values.len() as u32).to_ne_bytes(),
            [groups.div_ceil(2), 2, 1],
        )
        .unwrap();
    recorder
        .barrier(Access::COMPUTE_READ_WRITE, Access::HOST_READ)
        .unwrap();
    recorder.submit_and_wait().unwrap();
    let got = bytes.read().unwrap();
    for (i, &v) in values.iter().enumerate() {
        assert_eq!(
            got[i],
            quantize(v),
            "value {i}, {v:e} (bits {:#010x})",
            v.to_bits()
        );
    }
    // The part-filled last word's spare byte is 0.
    assert!(got[values.len()..].iter().all(|&b| b == 0));
    let non_finite = values.iter().filter(|v| is_non_finite_bits(**v)).count();
    assert_eq!(non_finite, 5, "the NaNs and infinities listed");
    assert_eq!(
        u32::from_ne_bytes(count.read().unwrap()[..4].try_into().unwrap()),
        non_finite as u32
    );
    let errors = ctx.take_validation_errors();
    assert!(
        errors.is_empty(),
        "validation errors:\n{}",
        errors.join("\n")
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn frames_quantized_on_the_gpu_are_the_host_quantization_of_their_floats() {
    let mut renderer = common::renderer();
    let mut passes_one = false;
    // time's highlights pass 1; test's glass and mirrors reach every kind of ray.
    for file in ["time", "test"] {
        let path = format!("scenes/thesis/{file}.txt");
        let scene = paprsek::scene::parse_file(path.as_ref()).unwrap().scene;
        let prepared = renderer.prepare(&scene).unwrap();
        let depth = scene.settings().depth;
        // 37x23 has 2 553 values: the last word is part-filled.
        let sizes = [(37, 23), (96, 54)].map(|(width, height)| RenderSettings {
            width,
            height,
            depth,
        });
        for schedule in ["megakernel", "wavefront", "thesis"] {
            renderer.set_schedule(schedule).unwrap();
            for settings in sizes {
                // Whole, then in tiles: the megakernel keeps 12 bytes a pixel, the others
                // their queues or stacks.
                let small = if schedule == "megakernel" {
                    1 << 15
                } else {
                    1 << 18
                };
                for budget in [None, Some(small)] {
                    renderer.options_mut().tile_budget = budget;
                    let (float, _) = renderer.render_prepared(&prepared, &settings).unwrap();
                    let (bytes, profile) = renderer.render_rgb8(&prepared, &settings).unwrap();
                    let case = format!(
                        "{file}, {schedule}, {}x{}, {} tiles",
                        settings.width, settings.height, profile.plan.tiles
                    );
                    passes_one |= float.pixels.iter().flatten().any(|&v| v > 1.0);
                    assert_eq!((bytes.width, bytes.height), (float.width, float.height));
                    assert!(bytes.bytes == float.to_rgb8(), "{case}: the bytes differ");
                    if budget.is_some() && settings.width == 96 {
                        assert!(profile.plan.tiles > 1, "{case}: not tiled");
                    }
                }
            }
        }
    }
    assert!(passes_one, "no value passed 1");
    assert!(renderer.validation_enabled());
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_frame_whose_floats_no_buffer_could_bind_is_quantized_tile_by_tile() {
    let mut renderer = common::renderer();
    // The smallest square whose floats pass what one storage buffer may bind: the tiles
    // are bounded by it, and the frame's bytes are never bound.
    let range = u64::from(renderer.device().max_storage_buffer_range);
    let side = ((range / 12) as f64).sqrt() as u32 + 1;
    if u64::from(side) * u64::from(side) > paprsek::scene::MAX_PIXELS {
        eprintln!("skipped: this device binds any frame's floats");
        return;
    }
    let scene = paprsek::scene::parse_file("scenes/thesis/example.txt".as_ref())
        .unwrap()
        .scene;
    let settings = RenderSettings {
        width: side,
        height: side,
        depth: 0,
    };
    let prepared = renderer.prepare(&scene).unwrap();
    let (bytes, profile) = renderer.render_rgb8(&prepared, &settings).unwrap();
    assert_eq!(
        profile.readback_bytes,
        3 * u64::from(side) * u64::from(side)
    );
    assert!(profile.plan.tiles > 1, "{} tiles", profile.plan.tiles);
    let (float, _) = renderer.render_prepared(&prepared, &settings).unwrap();
    assert!(bytes.bytes == float.to_rgb8(), "the bytes differ");
}
