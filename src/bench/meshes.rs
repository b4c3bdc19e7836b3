//! `paprsek bench meshes`: what the BVH buys. The procedural terrain from 10^2 to 10^6
//! triangles (it fills the view at every size, so only the triangle count changes), timed
//! on the GPU with the tree and, as far as it is bearable, by brute force; primary and
//! shadow rays per second; the tree's build time and memory. Then the thesis's time.txt
//! and the committed knot with and without the tree. Markdown, CSV and a log-log plot.

use std::path::{Path, PathBuf};

use super::plot::{write_chart, Chart, Line};
use super::Context;
use crate::bvh::{Accel, BvhStats};
use crate::gpu::{GpuRenderer, Precision};
use crate::profile::median;
use crate::scene::procedural::{generate_mesh, mesh_scene, MeshShape};
use crate::scene::{RenderSettings, Scene};
use crate::Result;

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshBenchConfig {
    /// Triangle counts of the terrain, smallest first.
    pub sizes: Vec<u32>,
    /// Brute force is timed up to this many triangles.
    pub brute_max: u32,
    /// The terrain's frames (depth 0: primary rays and one shadow ray per lit hit).
    pub settings: RenderSettings,
    /// Timed frames per point after the warm-up; the median counts.
    pub repeat: usize,
    /// Scene files timed with and without the tree at their own settings (time.txt, knot).
    pub scenes: Vec<(String, Scene)>,
}

impl MeshBenchConfig {
    /// Half-decades from 10^2 to `max` (10^6 by default).
    pub fn sizes_up_to(max: u32) -> Vec<u32> {
        (4..=12)
            .map(|k| 10f64.powf(f64::from(k) / 2.0).round() as u32)
            .filter(|&n| n <= max)
            .collect()
    }
}

/// One terrain size with one way of finding hits.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeshPoint {
    pub triangles: u64,
    pub accel: Accel,
    pub schedule: String,
    /// Median GPU frame time with the light: primary and shadow rays (the frame buffer's
    /// copy to the host included).
    pub lit_ms: f64,
    /// Median GPU frame time without lights: primary rays only.
    pub unlit_ms: f64,
    /// The kernels' own time in the same frames (no copy): what rays per second are of.
    pub lit_kernels_ms: f64,
    pub unlit_kernels_ms: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    /// Primary rays per second of the unlit frame's kernels.
    pub primary_per_s: f64,
    /// Shadow rays per second of the kernel time the light adds (lit minus unlit).
    pub shadow_per_s: Option<f64>,
    /// The tree's build (None for brute force).
    pub bvh: Option<BvhStats>,
    /// Bytes of the uploaded triangles (float32).
    pub triangle_bytes: u64,
}

/// A scene file with and without the tree.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScenePoint {
    pub name: String,
    pub objects: u64,
    pub bvh_ms: f64,
    pub none_ms: f64,
    pub build_ms: f64,
}

pub struct MeshBench {
    pub points: Vec<MeshPoint>,
    pub scenes: Vec<ScenePoint>,
}

/// A point's times: medians over the timed frames.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Timed {
    /// Before the first kernel to the frame buffer on the host (its copy included).
    frame_ms: f64,
    /// The kernels' own time, launch by launch: what the rays cost.
    kernels_ms: f64,
}

/// How long frames are rendered untimed before a point is timed, at least. The host's work
/// between points (making the mesh, building the tree: 1.5 s at 10^6 triangles) leaves the
/// GPU idle, and an idle H100 drops its clock to 345 MHz; one warm-up frame of a millisecond
/// does not bring it back to 1980 MHz, and half a second of frames read back did not
/// either, the GPU idle while the host read each (an H100 and an H200 were seen at 345 to
/// 435 MHz through whole points at 20% to 40% utilization).
const WARM_UP: std::time::Duration = std::time::Duration::from_millis(500);
/// The warm-up goes on past [`WARM_UP`] until the frames' times settle, up to this long.
const WARM_UP_MOST: std::time::Duration = std::time::Duration::from_secs(5);
/// Frames compared at a time: the warm-up has settled when the median of the last
/// `SETTLE_FRAMES` is no more than [`SETTLE_SHARE`] below the median of the ones before.
const SETTLE_FRAMES: usize = 8;
const SETTLE_SHARE: f64 = 0.02;

/// Median times of `repeat` frames after [`WARM_UP`] of untimed ones (at least one), or
/// longer until their times settle, without the ray counters.
fn time_frames(
    gpu: &mut GpuRenderer,
    prepared: &crate::gpu::PreparedScene,
    settings: &RenderSettings,
    repeat: usize,
) -> Result<Timed> {
    gpu.options_mut().count_rays = false;
    let start = std::time::Instant::now();
    let mut warm: Vec<f64> = Vec::new();
    loop {
        // Left on the device: a frame read back leaves the GPU idle while the host reads
        // it (at 10^6 triangles, most of the time), and a GPU busy a third of the time
        // lowers its clock even as frames run.
        let (_, profile) = gpu.render_on_device(prepared, settings)?;
        warm.push(profile.frame_ms.unwrap_or(f64::NAN));
        let elapsed = start.elapsed();
        if elapsed >= WARM_UP_MOST || (elapsed >= WARM_UP && settled(&warm)) {
            break;
        }
    }
    let (mut frames, mut kernels) = (Vec::with_capacity(repeat), Vec::with_capacity(repeat));
    for _ in 0..repeat {
        let (_, profile) = gpu.render_prepared(prepared, settings)?;
        frames.push(profile.frame_ms.unwrap_or(f64::NAN));
        kernels.push(profile.kernel_totals().iter().map(|k| k.1).sum());
    }
    Ok(Timed {
        frame_ms: median(frames),
        kernels_ms: median(kernels),
    })
}

/// Whether the last [`SETTLE_FRAMES`] of `times` are, by their median, no more than
/// [`SETTLE_SHARE`] faster than the ones before them: a clock still rising makes each
/// frame faster than the last. Frames without a time never settle (the cap ends them).
fn settled(times: &[f64]) -> bool {
    if times.len() < 2 * SETTLE_FRAMES {
        return false;
    }
    let n = times.len();
    let last = median(times[n - SETTLE_FRAMES..].to_vec());
    let before = median(times[n - 2 * SETTLE_FRAMES..n - SETTLE_FRAMES].to_vec());
    last >= before * (1.0 - SETTLE_SHARE)
}

/// Runs the benchmark on `gpu` (its schedule and numerics as set), telling `progress` the
/// name of each step as it starts.
pub fn run(
    gpu: &mut GpuRenderer,
    config: &MeshBenchConfig,
    mut progress: impl FnMut(&str),
) -> Result<MeshBench> {
    gpu.options_mut().precision = Precision::F32;
    gpu.options_mut().samples = 1;
    let mut points = Vec::new();
    for &size in &config.sizes {
        // A large terrain's BVH takes seconds to build, and it does not look at the clock.
        crate::error::check_deadline("the mesh benchmark")?;
        let mesh = generate_mesh(MeshShape::Terrain, size)?;
        let lit = mesh_scene(MeshShape::Terrain, &mesh, "terrain.obj", &config.settings)?;
        let mut unlit = lit.clone();
        unlit.lights.clear();
        for accel in [Accel::Bvh, Accel::None] {
            if accel == Accel::None && size > config.brute_max {
                continue;
            }
            progress(&format!("{} triangles, {accel}", mesh.faces.len()));
            gpu.options_mut().accel = accel;
            let prepared_lit = gpu.prepare(&lit)?;
            let schedule = gpu.schedule_for(&prepared_lit, &config.settings)?.name();
            gpu.options_mut().count_rays = true;
            let (_, counted) = gpu.render_prepared(&prepared_lit, &config.settings)?;
            let rays = counted.rays.total();
            let lit_ms = time_frames(gpu, &prepared_lit, &config.settings, config.repeat)?;
            drop(prepared_lit);
            let prepared_unlit = gpu.prepare(&unlit)?;
            let unlit_ms = time_frames(gpu, &prepared_unlit, &config.settings, config.repeat)?;
            let bvh = prepared_unlit.bvh;
            drop(prepared_unlit);
            let extra_s = (lit_ms.kernels_ms - unlit_ms.kernels_ms) / 1e3;
            points.push(MeshPoint {
                triangles: mesh.faces.len() as u64,
                accel,
                schedule: schedule.to_owned(),
                lit_ms: lit_ms.frame_ms,
                unlit_ms: unlit_ms.frame_ms,
                lit_kernels_ms: lit_ms.kernels_ms,
                unlit_kernels_ms: unlit_ms.kernels_ms,
                primary_rays: rays.primary,
                shadow_rays: rays.shadow,
                primary_per_s: rays.primary as f64 / (unlit_ms.kernels_ms / 1e3),
                shadow_per_s: (extra_s > 0.0).then(|| rays.shadow as f64 / extra_s),
                bvh,
                triangle_bytes: lit.triangles.len() as u64
                    * std::mem::size_of::<crate::gpu::layout::single::GpuTriangle>() as u64,
            });
            gpu.release_cached();
        }
    }
    let mut scenes = Vec::new();
    for (name, scene) in &config.scenes {
        progress(name);
        let settings = scene.settings();
        let mut ms = [0.0; 2];
        let mut build_ms = 0.0;
        for (k, accel) in [Accel::Bvh, Accel::None].into_iter().enumerate() {
            gpu.options_mut().accel = accel;
            let prepared = gpu.prepare(scene)?;
            if let Some(b) = prepared.bvh {
                build_ms = b.build_ms;
            }
            ms[k] = time_frames(gpu, &prepared, &settings, config.repeat)?.frame_ms;
        }
        scenes.push(ScenePoint {
            name: name.clone(),
            objects: scene.object_count() as u64,
            bvh_ms: ms[0],
            none_ms: ms[1],
            build_ms,
        });
        gpu.release_cached();
    }
    gpu.options_mut().accel = Accel::Bvh;
    Ok(MeshBench { points, scenes })
}

/// The exponent of a power law fitted (least squares, log-log) to the BVH's lit times past
/// 10^4 triangles: 1 is linear growth, 0 constant; log n growth shows as a small one.
pub fn growth_exponent(points: &[MeshPoint]) -> Option<f64> {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.accel == Accel::Bvh && p.triangles >= 10_000 && p.lit_kernels_ms > 0.0)
        .map(|p| ((p.triangles as f64).ln(), p.lit_kernels_ms.ln()))
        .collect();
    if xy.len() < 2 {
        return None;
    }
    let n = xy.len() as f64;
    let (mx, my) = xy
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxy, sxx) = xy.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx) * (p.0 - mx))
    });
    Some(sxy / sxx)
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

fn rate(r: f64) -> String {
    if r >= 1e9 {
        format!("{:.2} G", r / 1e9)
    } else if r >= 1e6 {
        format!("{:.1} M", r / 1e6)
    } else {
        format!("{:.0} k", r / 1e3)
    }
}

/// The table row of one point.
fn point_row(p: &MeshPoint) -> String {
    let (build, bytes, nodes, depth, sah) = match &p.bvh {
        Some(b) => (
            format!("{:.1}", b.build_ms),
            format!("{:.2}", mib(b.bytes)),
            b.nodes.to_string(),
            b.depth.to_string(),
            format!("{:.1}", b.sah_cost),
        ),
        None => Default::default(),
    };
    format!(
        "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {} | {} | {build} | {bytes} | {nodes} | {depth} | {sah} | {:.2} |",
        p.triangles,
        p.accel,
        p.schedule,
        p.lit_ms,
        p.lit_kernels_ms,
        p.unlit_kernels_ms,
        rate(p.primary_per_s),
        p.shadow_per_s.map_or("-".to_owned(), rate),
        mib(p.triangle_bytes),
    )
}

/// Brute force's kernel time over the BVH's, for each size measured both ways.
fn write_ratios(w: &mut String, points: &[MeshPoint]) {
    use std::fmt::Write;
    let pairs: Vec<String> = points
        .iter()
        .filter(|p| p.accel == Accel::None)
        .filter_map(|none| {
            let tree = points
                .iter()
                .find(|p| p.accel == Accel::Bvh && p.triangles == none.triangles)?;
            Some(format!(
                "{} triangles {:.1}x",
                none.triangles,
                none.lit_kernels_ms / tree.lit_kernels_ms
            ))
        })
        .collect();
    if !pairs.is_empty() {
        let _ = writeln!(
            w,
            "\nBrute force's lit kernel time over the BVH's: {}.",
            pairs.join(", ")
        );
    }
}

pub fn markdown(bench: &MeshBench, ctx: &Context<'_>, settings: RenderSettings) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let w = &mut out;
    let s = settings;
    let _ = writeln!(w, "# The BVH against brute force: {}\n", ctx.device);
    let _ = writeln!(
        w,
        "Driver {}, {}. Command: `{}`.\n\nThe procedural terrain (`paprsek scene generate --mesh \
         terrain`) at {}x{}, depth 0, one light: every primary ray meets the mesh, and every \
         lit hit sends one shadow ray. Times are GPU timestamps (medians, after half a \
         second of untimed frames that bring an idle GPU's clock back up), ray counters off; \
         the rays are counted in a separate frame. A frame's time runs from its first kernel \
         to the frame buffer on the host (the copy included); the kernels' time is theirs \
         alone. Primary rays/s is of the kernels of a frame without the light; shadow rays/s \
         of the kernel time the light adds.\n",
        ctx.driver, ctx.date, ctx.command, s.width, s.height
    );
    let _ = writeln!(
        w,
        "| triangles | accel | schedule | lit frame ms | lit kernels ms | unlit kernels ms | \
         primary rays/s | shadow rays/s | build ms | BVH MiB | nodes | depth | SAH cost | \
         triangles MiB |"
    );
    let _ = writeln!(
        w,
        "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for p in &bench.points {
        let _ = writeln!(w, "{}", point_row(p));
    }
    if let Some(e) = growth_exponent(&bench.points) {
        let _ = writeln!(
            w,
            "\nPast 10^4 triangles the BVH's lit kernel time grows as n^{e:.3} (least squares, \
             log-log): 1 would be linear, as brute force is."
        );
    }
    write_ratios(w, &bench.points);
    if !bench.scenes.is_empty() {
        let _ = writeln!(
            w,
            "\n## Scene files at their own settings\n\n| scene | objects | BVH ms | none ms | \
             none / BVH | build ms |\n|---|---:|---:|---:|---:|---:|"
        );
        for p in &bench.scenes {
            let _ = writeln!(
                w,
                "| {} | {} | {:.3} | {:.3} | {:.2} | {:.2} |",
                p.name,
                p.objects,
                p.bvh_ms,
                p.none_ms,
                p.none_ms / p.bvh_ms,
                p.build_ms
            );
        }
    }
    out
}

pub fn csv(bench: &MeshBench) -> String {
    let mut out = String::from(
        "triangles,accel,schedule,lit_ms,unlit_ms,lit_kernels_ms,unlit_kernels_ms,\
         primary_rays,shadow_rays,primary_per_s,shadow_per_s,build_ms,bvh_bytes,nodes,depth,\
         sah_cost,triangle_bytes\n",
    );
    for p in &bench.points {
        let b = p.bvh;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.triangles,
            p.accel,
            p.schedule,
            p.lit_ms,
            p.unlit_ms,
            p.lit_kernels_ms,
            p.unlit_kernels_ms,
            p.primary_rays,
            p.shadow_rays,
            p.primary_per_s,
            p.shadow_per_s.map_or(String::new(), |r| r.to_string()),
            b.map_or(String::new(), |b| b.build_ms.to_string()),
            b.map_or(String::new(), |b| b.bytes.to_string()),
            b.map_or(String::new(), |b| b.nodes.to_string()),
            b.map_or(String::new(), |b| b.depth.to_string()),
            b.map_or(String::new(), |b| b.sah_cost.to_string()),
            p.triangle_bytes
        ));
    }
    out
}

/// meshes.md, meshes.csv and meshes.svg/png in `dir`; returns the paths written.
pub fn write_report(
    dir: &Path,
    bench: &MeshBench,
    ctx: &Context<'_>,
    settings: RenderSettings,
) -> Result<Vec<PathBuf>> {
    let mut written = super::write_texts(
        dir,
        &[
            ("meshes.md", markdown(bench, ctx, settings)),
            ("meshes.csv", csv(bench)),
        ],
    )?;
    let line = |name: &str, accel: Accel, color: usize, pick: fn(&MeshPoint) -> f64| Line {
        name: name.to_owned(),
        points: bench
            .points
            .iter()
            .filter(|p| p.accel == accel)
            .map(|p| ((p.triangles as f64).log10(), pick(p)))
            .collect(),
        dashed: accel == Accel::None,
        color,
    };
    let chart = Chart {
        title: format!("Kernel time against triangles, {}", ctx.device),
        x_label: "triangles (log10)".into(),
        y_label: "GPU kernel time per frame, ms (log)".into(),
        lines: vec![
            line("BVH, lit", Accel::Bvh, 0, |p| p.lit_kernels_ms),
            line("BVH, primary only", Accel::Bvh, 1, |p| p.unlit_kernels_ms),
            line("none, lit", Accel::None, 0, |p| p.lit_kernels_ms),
            line("none, primary only", Accel::None, 1, |p| p.unlit_kernels_ms),
        ],
    };
    written.extend(write_chart(dir, "meshes", &chart)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::{settled, SETTLE_FRAMES};

    #[test]
    fn a_warm_up_settles_once_frames_stop_getting_faster() {
        let flat = vec![1.0; 2 * SETTLE_FRAMES];
        assert!(settled(&flat));
        assert!(!settled(&flat[1..]), "too few frames to tell");
        // A clock on its way up: each frame 1% faster than the last, 8% a window.
        let rising: Vec<f64> = (0..2 * SETTLE_FRAMES)
            .map(|i| 0.99f64.powi(i as i32))
            .collect();
        assert!(!settled(&rising));
        // Slower frames (a clock that dropped) count as settled: waiting would not help.
        let slower: Vec<f64> = (0..2 * SETTLE_FRAMES)
            .map(|i| 1.0 + i as f64 * 0.01)
            .collect();
        assert!(settled(&slower));
        assert!(
            !settled(&[f64::NAN; 2 * SETTLE_FRAMES]),
            "no times, no settling"
        );
    }
}
