//! The scene's arrays in storage buffers or in uniform blocks (`SceneMemory`, the kernels'
//! `uniform` variants): the same picture and the same ray counts, bit for bit, with the
//! validation layer on; and each scene goes where `SceneMemory::choose` says.

mod common;

use common::generated::random_scene;
use common::{bits, committed_scenes, renderer, small};
use paprsek::bvh::Accel;
use paprsek::gpu::{Precision, SceneMemory};
use paprsek::scene::Scene;

/// Renders `scene` `width` pixels wide with its arrays in each memory; returns the
/// memories the frames used.
fn both_memories(
    gpu: &mut paprsek::gpu::GpuRenderer,
    label: &str,
    scene: &Scene,
    width: u32,
    precision: Precision,
) -> [SceneMemory; 2] {
    let mut settings = small(scene, width);
    // The thesis's schedule walks the full tree: it stops at depth 12.
    settings.depth = settings.depth.min(6);
    let mut render = |memory| {
        let options = gpu.options_mut();
        options.scene_memory = Some(memory);
        options.precision = precision;
        gpu.render_profiled(scene, &settings).unwrap()
    };
    let (storage, storage_profile) = render(SceneMemory::Storage);
    let (uniform, uniform_profile) = render(SceneMemory::Uniform);
    assert!(
        bits(&storage) == bits(&uniform),
        "{label}: the pictures differ between storage buffers and uniform blocks"
    );
    assert_eq!(
        storage_profile.rays, uniform_profile.rays,
        "{label}: the ray counts differ"
    );
    [storage_profile.scene_memory, uniform_profile.scene_memory]
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn both_memories_give_the_same_bits_on_every_committed_scene() {
    let mut gpu = renderer();
    let mut uniform = 0;
    for (name, scene) in committed_scenes() {
        let used = both_memories(&mut gpu, &name, &scene, 40, Precision::F32);
        assert_eq!(
            used[0],
            SceneMemory::Storage,
            "{name}: storage was asked for"
        );
        // The spheres, triangles and normals are texels, unbounded by a block: every
        // committed scene's materials and lights fit one, the knot's 4 355 objects too.
        assert_eq!(
            used[1],
            SceneMemory::Uniform,
            "{name}: where the arrays went"
        );
        uniform += usize::from(used[1] == SceneMemory::Uniform);
    }
    assert!(
        uniform >= 30,
        "only {uniform} scenes were rendered from the uniform variant"
    );
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn both_memories_give_the_same_bits_in_every_schedule_and_precision() {
    let scenes = committed_scenes();
    let test = &scenes.iter().find(|(n, _)| n == "test.txt").unwrap().1;
    for schedule in ["megakernel", "wavefront", "thesis"] {
        let mut gpu = renderer().with_schedule(schedule).unwrap();
        let float64 = gpu.device().features.float64;
        for precision in Precision::ALL {
            if precision == Precision::F64 && !float64 {
                continue;
            }
            let used = both_memories(
                &mut gpu,
                &format!("test.txt {schedule} {precision}"),
                test,
                40,
                precision,
            );
            assert_eq!(used, [SceneMemory::Storage, SceneMemory::Uniform]);
        }
    }
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_scene_for_the_frugal_searches_gives_the_same_bits_in_both_memories() {
    // FRUGAL_FROM_OBJECTS objects: on a driver that caps loops (llvmpipe) the kernels are
    // the `frugal` and `uniform_frugal` variants, whose searches are unrolled apart from the
    // others'. Through the tree in every schedule and precision, and by brute force (16
    // pixels wide, which holds it to about 5 s on lavapipe) in the megakernel.
    let objects = paprsek::gpu::FRUGAL_FROM_OBJECTS as usize;
    let scene = random_scene(27, 64, objects - 64);
    for (schedule, accel, width, precisions) in [
        ("megakernel", Accel::Bvh, 40, &Precision::ALL[..]),
        ("wavefront", Accel::Bvh, 40, &Precision::ALL[..]),
        ("thesis", Accel::Bvh, 40, &Precision::ALL[..]),
        ("megakernel", Accel::None, 16, &[Precision::F32][..]),
    ] {
        let mut gpu = renderer()
            .with_schedule(schedule)
            .unwrap()
            .with_accel(accel);
        let float64 = gpu.device().features.float64;
        for &precision in precisions {
            if precision == Precision::F64 && !float64 {
                continue;
            }
            let label = format!("{objects} objects, {schedule}, {accel:?}, {precision}");
            let used = both_memories(&mut gpu, &label, &scene, width, precision);
            assert_eq!(
                used,
                [SceneMemory::Storage, SceneMemory::Uniform],
                "{label}"
            );
        }
    }
}

#[test]
fn a_scene_goes_to_uniform_blocks_only_where_it_fits_and_the_device_gains() {
    let block = u64::from(paprsek::constants::UNIFORM_BLOCK_BYTES);
    // A scene whose largest block (materials or lights) takes `largest`.
    let choose = SceneMemory::choose;
    // A CPU device (llvmpipe) prefers the uniform variant; a GPU storage buffers.
    assert_eq!(choose(None, true, block, block), SceneMemory::Uniform);
    assert_eq!(choose(None, false, block, block), SceneMemory::Storage);
    // Asked for, either is taken where the scene fits...
    assert_eq!(
        choose(Some(SceneMemory::Uniform), false, 100, block),
        SceneMemory::Uniform
    );
    assert_eq!(
        choose(Some(SceneMemory::Storage), true, 100, block),
        SceneMemory::Storage
    );
    // ...and never uniform blocks where it does not, or where the device binds less.
    assert_eq!(
        choose(Some(SceneMemory::Uniform), true, block + 1, block),
        SceneMemory::Storage
    );
    assert_eq!(choose(None, true, 100, 16_384), SceneMemory::Storage);
}
