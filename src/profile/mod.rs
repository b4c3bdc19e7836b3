//! Per-kernel profiles: frames measured on the GPU, aggregated over repeats into medians,
//! printed as a table, written as JSON (docs/profile.md) or as a Chrome trace.

mod trace;

use serde::Serialize;

use crate::gpu::layout::Binding;
use crate::gpu::FrameProfile;
use crate::render::{full_tree_rays, RayCounts, RayStats};
use crate::scene::RenderSettings;

pub use trace::chrome_trace;

/// Version of the JSON layout; raised whenever a field changes meaning or goes away.
pub const PROFILE_VERSION: u32 = 8;

/// One kernel over the repeats: medians of per-frame values.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct KernelStats {
    pub name: &'static str,
    /// Launches per frame (all tiles).
    pub launches: usize,
    /// Invocations per frame: the items its launches covered (pixels, for the thesis).
    pub invocations: u64,
    /// Median over repeats of the kernel's total GPU time in the frame, and the shortest
    /// and longest of those totals: the spread across frames.
    pub total_ms: f64,
    pub total_min_ms: f64,
    pub total_max_ms: f64,
    /// `total_ms` over the median frame time.
    pub share: f64,
    /// Medians over repeats of the mean, shortest and longest launch.
    pub mean_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct RaysJson {
    pub primary: u64,
    pub shadow: u64,
    pub reflected: u64,
    pub refracted: u64,
    pub total: u64,
}

impl From<RayCounts> for RaysJson {
    fn from(r: RayCounts) -> Self {
        RaysJson {
            primary: r.primary,
            shadow: r.shadow,
            reflected: r.reflected,
            refracted: r.refracted,
            total: r.total(),
        }
    }
}

/// The rays of one tree level.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct LevelRaysJson {
    pub level: u32,
    #[serde(flatten)]
    pub rays: RaysJson,
}

/// Rays by level, from the counts.
pub fn rays_by_level(rays: &RayStats) -> Vec<LevelRaysJson> {
    rays.levels
        .iter()
        .enumerate()
        .map(|(level, &r)| LevelRaysJson {
            level: level as u32,
            rays: r.into(),
        })
        .collect()
}

/// The effects the kernels were specialized for (`scene::Features`).
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct EffectsJson {
    pub reflection: bool,
    pub refraction: bool,
    pub shadows: bool,
    pub specular: bool,
}

/// The frame's device memory per tile.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct MemoryJson {
    pub tiles: u64,
    pub tile_pixels: u64,
    /// Every per-tile buffer together.
    pub tile_bytes: u64,
    pub hit_stack_bytes: u64,
    pub color_stack_bytes: u64,
    /// The wavefront's ray and shadow queues.
    pub queue_bytes: u64,
    /// Entries per pixel in each wavefront ray queue (0: no queues).
    pub queue_rays_per_pixel: u64,
}

/// The launches that worked on rays of one depth level.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LevelStats {
    pub level: u32,
    pub launches: usize,
    /// Median over repeats of the level's total GPU time, and its share of the frame.
    pub total_ms: f64,
    pub share: f64,
}

/// Everything `paprsek profile` reports; serialised as the JSON of docs/profile.md.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Profile {
    pub version: u32,
    pub scene: String,
    pub schedule: &'static str,
    /// False when the kernels ran with the ray counters specialized away.
    pub ray_counting: bool,
    /// The numerical methods (`--intersect`, `--offset`): "robust" or "thesis".
    pub intersect: &'static str,
    pub offset: &'static str,
    /// The kernels' arithmetic (`--precision`): "f32" or "f64".
    pub precision: crate::gpu::Precision,
    /// Samples per pixel (`--spp`).
    pub samples: u32,
    /// How rays found what they met (`--accel`): "bvh" or "none".
    pub accel: crate::bvh::Accel,
    /// Where the kernels read the scene's arrays: "storage" or "uniform" (docs/gpu.md).
    pub scene_memory: crate::gpu::SceneMemory,
    /// The shapes of loop and kernel the kernels took: "cpu" or "gpu" (docs/gpu.md,
    /// "Kernels shaped for the device").
    pub kernel_shape: crate::gpu::KernelShape,
    /// The scene's tree, built once on the host before the frames: its objects, nodes,
    /// depth, bytes, build time and SAH cost. Null with `--accel none`.
    pub bvh: Option<crate::bvh::BvhStats>,
    pub width: u32,
    pub height: u32,
    /// The depth asked for, and the deepest level a ray could reach under the cutoff and
    /// the scene's materials (what the kernels traced to).
    pub depth: u32,
    pub effective_depth: u32,
    pub cutoff: f32,
    pub effects: EffectsJson,
    /// The effects' names that were off, for the table (the JSON has `effects`).
    #[serde(skip)]
    pub switched_off: Vec<&'static str>,
    pub device: String,
    pub driver: String,
    pub repeats: usize,
    pub warmup: usize,
    /// False when the device has no timestamps: every GPU time is then null.
    pub timestamps: bool,
    pub kernels: Vec<KernelStats>,
    /// Median frame time: before the first kernel to the frame buffer on the host; and the
    /// shortest and longest frame.
    pub frame_ms: Option<f64>,
    pub frame_min_ms: Option<f64>,
    pub frame_max_ms: Option<f64>,
    /// GPU time by depth level of the rays worked on.
    pub levels: Vec<LevelStats>,
    /// Rays traced (primary, reflected, refracted) over the invocations of the schedule's
    /// ray kernel: the share of its launched work that was a ray. Null without ray counts,
    /// and for a schedule whose invocation traces a pixel's whole tree (the megakernel),
    /// where it is no share.
    pub useful_share: Option<f64>,
    /// Rays traced over the ray kernel's invocations, for every schedule. Null without ray
    /// counts.
    pub rays_per_invocation: Option<f64>,
    /// Sum of the kernels' median totals. Within each frame the launches fit in the frame
    /// (the rest is barriers and copies); this sum of medians can pass the median frame.
    pub kernels_ms: Option<f64>,
    /// Host wall time of uploading the scene, once for all the frames.
    pub scene_upload_ms: f64,
    /// Medians per frame: reading the frame back, and the host's wall time of the whole
    /// frame (recording, submission, wait, readback).
    pub download_ms: f64,
    pub host_ms: f64,
    /// Bytes of each frame read back to the host: 12 a pixel as floats, 3 with `--png`.
    pub readback_bytes: u64,
    pub rays: RaysJson,
    pub rays_by_level: Vec<LevelRaysJson>,
    /// Rays of the thesis's full ray tree at the depth asked for (every pixel's
    /// 2^(depth+1) - 1 segments, each with a shadow ray per light), and the share of them
    /// not traced. Null without ray counts.
    pub full_tree_rays: f64,
    pub rays_saved_share: Option<f64>,
    pub rays_per_second: Option<f64>,
    /// Times the frame was rendered again with larger queues (wavefront).
    pub regrown: u32,
    pub memory: MemoryJson,
}

/// Median of `values` (the mean of the middle two for an even count); 0 for none.
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

/// The invocations a frame recorded of `kernel`.
fn invocations_of(frame: &FrameProfile, kernel: &str) -> u64 {
    frame
        .invocations
        .iter()
        .find(|(k, _)| *k == kernel)
        .map_or(0, |(_, n)| *n)
}

/// Each kernel's launches and median times over `frames`, with its share of the frame
/// (`share_of` a time).
fn kernel_stats(frames: &[FrameProfile], share_of: &dyn Fn(f64) -> f64) -> Vec<KernelStats> {
    let last = frames.last().expect("at least one measured frame");
    last.launches
        .iter()
        .map(|&(name, launches)| {
            let per_frame: Vec<Vec<f64>> = frames
                .iter()
                .map(|f| {
                    f.dispatches
                        .iter()
                        .filter(|d| d.kernel == name)
                        .map(|d| d.ms)
                        .collect()
                })
                .collect();
            let of = |pick: fn(&[f64]) -> f64| {
                median(
                    per_frame
                        .iter()
                        .filter(|v| !v.is_empty())
                        .map(|v| pick(v))
                        .collect(),
                )
            };
            // Folded from +0: a kernel launched in no frame (shadow_sorted in the GPU kernel
            // shape) totals 0, not the -0 of an empty `sum`.
            let sum = |v: &[f64]| v.iter().fold(0.0, |a, b| a + b);
            let total_ms = of(sum);
            let totals: Vec<f64> = per_frame.iter().map(|v| sum(v)).collect();
            KernelStats {
                name,
                launches,
                invocations: invocations_of(last, name),
                total_ms,
                total_min_ms: totals.iter().copied().fold(f64::INFINITY, f64::min),
                total_max_ms: totals.iter().copied().fold(0.0, f64::max),
                share: share_of(total_ms),
                mean_ms: of(|v| v.iter().sum::<f64>() / v.len() as f64),
                min_ms: of(|v| v.iter().copied().fold(f64::INFINITY, f64::min)),
                max_ms: of(|v| v.iter().copied().fold(0.0, f64::max)),
            }
        })
        .collect()
}

/// Each depth level's launches and median time over `frames`.
fn level_stats(frames: &[FrameProfile], share_of: &dyn Fn(f64) -> f64) -> Vec<LevelStats> {
    let last = frames.last().expect("at least one measured frame");
    let mut level_numbers: Vec<u32> = last.dispatches.iter().map(|d| d.level).collect();
    level_numbers.sort_unstable();
    level_numbers.dedup();
    level_numbers
        .into_iter()
        .map(|level| {
            let total_ms = median(
                frames
                    .iter()
                    .map(|f| {
                        f.dispatches
                            .iter()
                            .filter(|d| d.level == level)
                            .map(|d| d.ms)
                            .sum()
                    })
                    .collect(),
            );
            LevelStats {
                level,
                launches: last.dispatches.iter().filter(|d| d.level == level).count(),
                total_ms,
                share: share_of(total_ms),
            }
        })
        .collect()
}

/// Aggregates the measured `frames` (warm-up frames already left out) of one prepared
/// scene, whose upload took `scene_upload_ms`.
pub fn aggregate(
    scene: &str,
    settings: &RenderSettings,
    frames: &[FrameProfile],
    warmup: usize,
    scene_upload_ms: f64,
) -> Profile {
    let last = frames.last().expect("at least one measured frame");
    let timestamps = frames.iter().all(|f| f.frame_ms.is_some());
    let frame_ms = timestamps.then(|| median(frames.iter().filter_map(|f| f.frame_ms).collect()));
    let frame_times: Vec<f64> = frames.iter().filter_map(|f| f.frame_ms).collect();
    let spread = |pick: fn(f64, f64) -> f64| {
        timestamps.then(|| frame_times.iter().copied().reduce(pick).unwrap_or(0.0))
    };
    let share_of = |ms: f64| frame_ms.map_or(0.0, |f| if f > 0.0 { ms / f } else { 0.0 });
    let kernels = kernel_stats(frames, &share_of);
    let kernels_ms = timestamps.then(|| kernels.iter().map(|k| k.total_ms).sum());
    let levels = level_stats(frames, &share_of);
    let totals = last.rays.total();
    let traced = totals.primary + totals.reflected + totals.refracted;
    let full_tree = full_tree_rays(
        settings.pixel_count() as u64,
        settings.depth,
        u64::from(last.lights),
    );
    let slots = last.ray_slots;
    let rays_per_invocation =
        (last.ray_counting && slots > 0).then(|| traced as f64 / slots as f64);
    let useful_share = rays_per_invocation.filter(|_| last.one_ray_per_invocation);
    Profile {
        version: PROFILE_VERSION,
        scene: scene.to_owned(),
        schedule: last.schedule,
        ray_counting: last.ray_counting,
        intersect: last.numerics.intersect.name(),
        offset: last.numerics.offset.name(),
        precision: last.precision,
        samples: last.samples,
        accel: last.accel,
        scene_memory: last.scene_memory,
        kernel_shape: last.kernel_shape,
        bvh: last.bvh,
        width: settings.width,
        height: settings.height,
        depth: settings.depth,
        effective_depth: last.features.effective_depth,
        cutoff: last.features.cutoff,
        effects: EffectsJson::of(&last.features),
        switched_off: last.features.switched_off(),
        device: last.device.clone(),
        driver: last.driver.clone(),
        repeats: frames.len(),
        warmup,
        timestamps,
        kernels,
        frame_ms,
        frame_min_ms: spread(f64::min),
        frame_max_ms: spread(f64::max),
        levels,
        useful_share,
        rays_per_invocation,
        kernels_ms,
        scene_upload_ms,
        download_ms: median(frames.iter().map(|f| f.download_ms).collect()),
        host_ms: median(frames.iter().map(|f| f.host_ms).collect()),
        readback_bytes: last.readback_bytes,
        rays: totals.into(),
        rays_by_level: rays_by_level(&last.rays),
        full_tree_rays: full_tree,
        rays_saved_share: (last.ray_counting && full_tree > 0.0)
            .then(|| 1.0 - totals.total() as f64 / full_tree),
        rays_per_second: frame_ms
            .filter(|&f| f > 0.0 && last.ray_counting)
            .map(|f| totals.total() as f64 / (f / 1e3)),
        regrown: last.regrown,
        memory: MemoryJson::of(&last.plan),
    }
}

impl EffectsJson {
    fn of(features: &crate::scene::Features) -> EffectsJson {
        EffectsJson {
            reflection: features.reflection,
            refraction: features.refraction,
            shadows: features.shadows,
            specular: features.specular,
        }
    }
}

impl MemoryJson {
    fn of(plan: &crate::gpu::FramePlan) -> MemoryJson {
        MemoryJson {
            tiles: plan.tiles,
            tile_pixels: plan.tile_pixels,
            tile_bytes: plan.tile_bytes(),
            hit_stack_bytes: plan.bytes(Binding::HitStack),
            color_stack_bytes: plan.bytes(Binding::ColorStack),
            queue_bytes: plan.bytes(Binding::RayQueues) + plan.bytes(Binding::ShadowQueue),
            queue_rays_per_pixel: plan.queue_rays_per_pixel,
        }
    }
}

/// One line per tree level: its rays by kind.
pub fn level_lines(levels: &[LevelRaysJson]) -> Vec<String> {
    levels
        .iter()
        .map(|l| {
            let r = &l.rays;
            format!(
                "level {:>2}: {} primary, {} reflected, {} refracted, {} shadow",
                l.level, r.primary, r.reflected, r.refracted, r.shadow
            )
        })
        .collect()
}

impl Profile {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a profile always serialises")
    }

    /// The human-readable report of `paprsek profile`.
    pub fn table(&self) -> String {
        let mut out = String::new();
        self.write_header(&mut out);
        self.write_kernels(&mut out);
        self.write_levels(&mut out);
        self.write_frame(&mut out);
        self.write_rays(&mut out);
        self.write_memory(&mut out);
        out
    }

    /// What was measured: device, scene, settings.
    fn write_header(&self, w: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(w, "device: {} / driver: {}", self.device, self.driver);
        let _ = writeln!(
            w,
            "{}: {}x{}, depth {}, {} schedule ({} kernel shape), {} intersection, {} offsets; \
             medians of {} frames after {} warm-up",
            self.scene,
            self.width,
            self.height,
            self.depth,
            self.schedule,
            self.kernel_shape.name(),
            self.intersect,
            self.offset,
            self.repeats,
            self.warmup
        );
        let _ = writeln!(
            w,
            "traced to depth {} of {} (cutoff {}), {}, {} per pixel; switched off: {}",
            self.effective_depth,
            self.depth,
            self.cutoff,
            self.precision,
            if self.samples == 1 {
                "1 sample".to_owned()
            } else {
                format!("{} samples", self.samples)
            },
            if self.switched_off.is_empty() {
                "nothing".to_owned()
            } else {
                self.switched_off.join(", ")
            }
        );
    }

    /// A row per kernel: launches, invocations and times.
    fn write_kernels(&self, w: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "{:<18} {:>9} {:>12} {:>11} {:>19} {:>7} {:>10} {:>10} {:>10}",
            "kernel",
            "launches",
            "invocations",
            "total ms",
            "frames min..max",
            "share",
            "mean ms",
            "min ms",
            "max ms"
        );
        for k in &self.kernels {
            if self.timestamps {
                let _ = writeln!(
                    w,
                    "{:<18} {:>9} {:>12} {:>11.3} {:>19} {:>6.1}% {:>10.4} {:>10.4} {:>10.4}",
                    k.name,
                    k.launches,
                    k.invocations,
                    k.total_ms,
                    format!("{:.3}..{:.3}", k.total_min_ms, k.total_max_ms),
                    100.0 * k.share,
                    k.mean_ms,
                    k.min_ms,
                    k.max_ms
                );
            } else {
                let _ = writeln!(
                    w,
                    "{:<18} {:>9} {:>12} {:>11}",
                    k.name, k.launches, k.invocations, "n/a"
                );
            }
        }
    }

    /// A row per depth level, where the launches were timed.
    fn write_levels(&self, w: &mut String) {
        use std::fmt::Write;
        if self.timestamps && !self.levels.is_empty() {
            let _ = writeln!(w);
            let _ = writeln!(
                w,
                "{:<18} {:>9} {:>11} {:>7}",
                "depth level", "launches", "total ms", "share"
            );
            for l in &self.levels {
                let _ = writeln!(
                    w,
                    "{:<18} {:>9} {:>11.3} {:>6.1}%",
                    l.level,
                    l.launches,
                    l.total_ms,
                    100.0 * l.share
                );
            }
        }
    }

    /// The frame's time, the tree, and the host's share.
    fn write_frame(&self, w: &mut String) {
        use std::fmt::Write;
        let _ = writeln!(w);
        match (self.frame_ms, self.kernels_ms) {
            (Some(frame), Some(kernels)) => {
                let _ = writeln!(
                    w,
                    "frame time {frame:.3} ms (first kernel to frame buffer on the host; frames \
                     {:.3} to {:.3} ms); kernels {kernels:.3} ms",
                    self.frame_min_ms.unwrap_or(frame),
                    self.frame_max_ms.unwrap_or(frame)
                );
            }
            _ => {
                let _ = writeln!(
                    w,
                    "frame time unavailable: the device's queue has no timestamps"
                );
            }
        }
        let _ = writeln!(w, "{}", crate::bvh::describe(self.bvh.as_ref()));
        let _ = writeln!(
            w,
            "scene upload {:.3} ms, once for all {} frames",
            self.scene_upload_ms,
            self.repeats + self.warmup
        );
        let _ = writeln!(
            w,
            "per frame: download {:.3} ms of {:.2} MB, host wall {:.3} ms",
            self.download_ms,
            self.readback_bytes as f64 / 1e6,
            self.host_ms
        );
    }

    /// The rays traced and what they say of the work.
    fn write_rays(&self, w: &mut String) {
        use std::fmt::Write;
        let r = &self.rays;
        if !self.ray_counting {
            let _ = writeln!(w, "rays: not counted (--no-ray-counts)");
        } else {
            let _ = writeln!(
                w,
                "rays: {} primary, {} shadow, {} reflected, {} refracted; {} in all",
                r.primary, r.shadow, r.reflected, r.refracted, r.total
            );
            for line in level_lines(&self.rays_by_level) {
                let _ = writeln!(w, "  {line}");
            }
            if let Some(saved) = self.rays_saved_share {
                let _ = writeln!(
                    w,
                    "rays saved: {:.2}% of the full tree's {} (depth {})",
                    100.0 * saved,
                    human(self.full_tree_rays),
                    self.depth
                );
            }
            match (self.useful_share, self.rays_per_invocation) {
                (Some(useful), _) => {
                    let _ = writeln!(
                        w,
                        "useful work: {:.1}% of the ray slots launched held a ray",
                        100.0 * useful
                    );
                }
                (None, Some(per)) => {
                    let _ = writeln!(
                        w,
                        "rays per invocation: {per:.2} (each invocation traces a pixel's tree)"
                    );
                }
                (None, None) => {}
            }
            if let Some(rps) = self.rays_per_second {
                let _ = writeln!(w, "rays per second: {:.2} M", rps / 1e6);
            }
        }
    }

    /// The tiles and their buffers.
    fn write_memory(&self, w: &mut String) {
        use std::fmt::Write;
        let s = &self.memory;
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let _ = writeln!(
            w,
            "memory: {} of {} pixels, {:.1} MiB per tile (hit stack {:.1} MiB, colour stack \
             {:.1} MiB, queues {:.1} MiB{})",
            if s.tiles == 1 {
                "1 tile".to_owned()
            } else {
                format!("{} tiles", s.tiles)
            },
            s.tile_pixels,
            mib(s.tile_bytes),
            mib(s.hit_stack_bytes),
            mib(s.color_stack_bytes),
            mib(s.queue_bytes),
            if self.regrown > 0 {
                format!("; grown {} times after overflows", self.regrown)
            } else {
                String::new()
            }
        );
    }
}

/// Millions, thousands or units, for counts a person reads.
pub fn human(n: f64) -> String {
    if n >= 1e12 {
        format!("{n:.3e}")
    } else if n >= 1e9 {
        format!("{:.2} G", n / 1e9)
    } else if n >= 1e6 {
        format!("{:.2} M", n / 1e6)
    } else if n >= 1e3 {
        format!("{:.1} k", n / 1e3)
    } else {
        format!("{n:.0}")
    }
}
