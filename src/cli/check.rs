//! `paprsek check`: a scene validated, with what rendering it involves.

use std::path::Path;

use super::say::data_line;
use paprsek::scene::{thesis_stack_bytes, Features, RenderSettings, Screen};
use paprsek::Result;

use super::options::OverrideArgs;
use super::output::*;

pub(crate) fn check(path: &Path, overrides: &OverrideArgs, cutoff: f32) -> Result<()> {
    paprsek::scene::check_cutoff(cutoff)?;
    let scene = overrides.load(path)?;
    let settings = scene.settings_with(&overrides.get())?;
    data_line(format_args!(
        "{}: a valid scene file, version 1.0",
        scene_label(path)
    ));
    data_line(format_args!(
        "objects: {} ({}, {}); lights: {}; materials: {}",
        scene.object_count(),
        count(scene.spheres.len() as u64, "sphere", "spheres"),
        count(scene.triangles.len() as u64, "triangle", "triangles"),
        scene.lights.len(),
        scene.materials.len()
    ));
    if !scene.meshes.is_empty() {
        data_line(format_args!(
            "meshes: {}, {} triangles from their OBJ files ({} of the file's own)",
            scene.meshes.len(),
            scene.mesh_triangle_count(),
            scene.file_triangles().len()
        ));
    }
    let source = if scene.screen.is_some() {
        "the Screen block"
    } else {
        "no Screen block: defaults"
    };
    let Screen {
        width,
        height,
        depth,
    } = scene.screen();
    data_line(format_args!(
        "file asks for {width}x{height}, depth {depth} ({source})"
    ));
    print_render_plan(&scene, &settings, cutoff);
    Ok(())
}

pub(crate) fn print_render_plan(scene: &paprsek::Scene, settings: &RenderSettings, cutoff: f32) {
    data_line(format_args!(
        "rendering at {}x{}, depth {}",
        settings.width, settings.height, settings.depth
    ));
    match scene.bounds() {
        Some((lo, hi)) => data_line(format_args!(
            "bounds: ({}, {}, {}) to ({}, {}, {})",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        )),
        None => data_line("bounds: none (no objects)"),
    }
    let features = Features::of(scene, settings, cutoff);
    data_line(format_args!("{}", features.summary()));
    // The device `render` would use, opened once for both the estimate and the cost lines
    // (an instance is a fifth of a small render's process on lavapipe). Where there is no
    // Vulkan device at all, there is nothing to estimate on and nothing to say of it.
    let gpu = paprsek::gpu::GpuRenderer::new(&paprsek::gpu::context_options(None));
    let preferred = gpu.as_ref().ok().map(|r| r.device().clone());
    match gpu {
        Ok(renderer) => match estimate_on_gpu(renderer, scene, settings, cutoff) {
            Ok(line) => data_line(line),
            Err(e) => data_line(format_args!("GPU: not estimated: {e}")),
        },
        Err(paprsek::Error::NoVulkan(_)) => {}
        Err(e) => data_line(format_args!("GPU: not estimated: {e}")),
    }
    let depth = u64::from(settings.depth);
    let bytes = thesis_stack_bytes(settings);
    data_line(format_args!(
        "thesis GPU stacks: {} hit nodes x 56 B + {} colour entries x 16 B per pixel = {} B; {:.1} MiB in all",
        depth + 1,
        2 * depth + 1,
        (depth + 1) * 56 + (2 * depth + 1) * 16,
        bytes as f64 / (1024.0 * 1024.0)
    ));
    data_line(format_args!(
        "thesis ray tree: {} segments per pixel (full binary tree of depth {})",
        (2u128 << settings.depth) - 1,
        settings.depth
    ));
    if features.effective_depth > paprsek::gpu::thesis::MAX_THESIS_DEPTH {
        data_line(format_args!(
            "note: the thesis schedule traces depths up to {}; the megakernel and wavefront \
             schedules (and auto) go to 64",
            paprsek::gpu::thesis::MAX_THESIS_DEPTH
        ));
    }
    print_frame_cost(scene, settings, cutoff, preferred.as_ref());
}

/// The GPU's frame as `render` would run it on the preferred device: the schedule `auto`
/// picks there (with the device's own cap on loop turns), its tiles and buffers, and its
/// time, from a sample of a sixteenth of the pixels (at most the whole frame) rendered
/// twice, the second timed, scaled by the pixels.
fn estimate_on_gpu(
    renderer: paprsek::gpu::GpuRenderer,
    scene: &paprsek::Scene,
    settings: &RenderSettings,
    cutoff: f32,
) -> Result<String> {
    let mut renderer = renderer.with_cutoff(cutoff);
    let prepared = renderer.prepare(scene)?;
    let (schedule, plan) = renderer.plan_for(&prepared, settings)?;
    let name = schedule.name();
    let mut renderer = renderer.with_schedule(name)?;
    let (width, height) = scene
        .screen()
        .size_for(Some((settings.width / 4).max(1)), None);
    let sample = RenderSettings {
        width: width.min(settings.width),
        height: height.min(settings.height).max(1),
        depth: settings.depth,
    };
    renderer.render_prepared(&prepared, &sample)?;
    let (_, profile) = renderer.render_prepared(&prepared, &sample)?;
    let d = renderer.device();
    let scale = settings.pixel_count() as f64 / sample.pixel_count() as f64;
    let time = match profile.frame_ms {
        Some(ms) => format!(
            "about {:.1} ms a frame (a {}x{} sample took {ms:.2} ms of GPU time)",
            ms * scale,
            sample.width,
            sample.height
        ),
        None => "no estimate: this device's queue has no timestamps".into(),
    };
    Ok(format!(
        "GPU: auto picks the {name} schedule on {} ({}): {} of up to {} pixels, {:.1} MiB of \
         buffers per tile, {} launches; {time}",
        d.name,
        d.kind,
        count(plan.tiles, "tile", "tiles"),
        plan.tile_pixels,
        plan.tile_bytes() as f64 / (1024.0 * 1024.0),
        plan.launches
    ))
}

/// What a frame will cost: the CPU reference's time from a sample rendered now, the rays,
/// and the thesis schedule's launches, memory and tiles on this machine's preferred device.
pub(crate) fn print_frame_cost(
    scene: &paprsek::Scene,
    settings: &RenderSettings,
    cutoff: f32,
    preferred: Option<&paprsek::vk::DeviceInfo>,
) {
    use paprsek::gpu::layout::Binding;
    use paprsek::gpu::thesis::{bytes_per_pixel, launches_per_tile, plan_tiles, MAX_THESIS_DEPTH};
    let reference = paprsek::trace::CpuReference {
        cutoff,
        ..Default::default()
    };
    let e = paprsek::trace::estimate(scene, settings, reference);
    let r = e.rays;
    data_line(format_args!(
        "cost, CPU reference: about {:.2} s on {} threads here (a {}x{} sample of this frame \
         took {:.1} ms); {} rays ({} primary, {} shadow, {} reflected, {} refracted)",
        e.seconds,
        rayon::current_num_threads(),
        e.sample.width,
        e.sample.height,
        e.sample_seconds * 1e3,
        human(r.total() as f64),
        human(r.primary as f64),
        human(r.shadow as f64),
        human(r.reflected as f64),
        human(r.refracted as f64)
    ));
    if settings.depth > MAX_THESIS_DEPTH {
        return;
    }
    let pixels = settings.pixel_count() as u64;
    let per_pixel: u64 = bytes_per_pixel(settings.depth, paprsek::gpu::Precision::F32)
        .iter()
        .map(|(_, b)| b)
        .sum();
    let segments = ((2u128 << settings.depth) - 1) as f64 * pixels as f64;
    data_line(format_args!(
        "cost, thesis schedule (with --schedule thesis): {} kernel launches per tile; {per_pixel} B of stacks and frame \
         buffer per pixel, {:.1} MiB in all; on a GPU it launches every segment of the full \
         tree, {} segments and up to {} shadow rays ({}x the CPU reference's {} rays), on a \
         CPU device only the workgroups that hold rays",
        launches_per_tile(settings.depth),
        (pixels * per_pixel) as f64 / (1024.0 * 1024.0),
        human(segments),
        human(segments * scene.lights.len() as f64),
        format_args!(
            "{:.1}",
            (segments * (1 + scene.lights.len()) as f64) / (r.total().max(1) as f64)
        ),
        human(r.total() as f64)
    ));
    match preferred.map(|d| {
        (
            plan_tiles(
                d,
                pixels,
                settings.depth,
                paprsek::gpu::Precision::F32,
                None,
                d.is_cpu(),
                paprsek::gpu::KernelShape::of(d).launches_live_groups(),
            ),
            d,
        )
    }) {
        Some((Ok(plan), d)) => data_line(format_args!(
            "thesis schedule on {} ({}): {} of up to {} pixels, {} launches; hit stack {:.1} \
             MiB per tile",
            d.name,
            d.kind,
            count(plan.tiles, "tile", "tiles"),
            plan.tile_pixels,
            plan.launches,
            plan.bytes(Binding::HitStack) as f64 / (1024.0 * 1024.0)
        )),
        Some((Err(e), d)) => data_line(format_args!("on {}: {e}", d.name)),
        None => data_line("no Vulkan device here to plan the tiles on"),
    }
}
