//! `paprsek bench thesis`: the measurements of the thesis's chapter 6 redone on today's
//! hardware, from generated scenes, with the thesis's numbers beside ours.

pub mod csv;
pub mod meshes;
pub(crate) mod plot;
mod report;
pub mod thesis_numbers;

use std::path::Path;
use std::time::Instant;

use crate::gpu::GpuRenderer;
use crate::scene::builtin::thesis_scene;
use crate::scene::generate::{generate, GenerateOptions};
use crate::scene::{parse_file, parse_str, RenderSettings, Scene};
use crate::{profile::median, trace, Error, Result};

pub use report::{write_figures, write_report, Context};

/// Which measurement a number belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Series {
    /// Table 6.2 and Figure 6.1: time against objects, 1 light.
    Objects,
    /// Figure 6.3: time against lights at 111 objects.
    Lights,
    /// Table 6.3 and Figure 6.5: CPU against GPU, spheres only, 3 lights.
    CpuGpuObjects,
    /// Figure 6.4: CPU against GPU, 50 spheres, 1..8 lights.
    CpuGpuLights,
    /// Appendix A's renders.
    Appendix,
}

impl Series {
    pub fn name(self) -> &'static str {
        match self {
            Series::Objects => "objects",
            Series::Lights => "lights",
            Series::CpuGpuObjects => "cpu-gpu-objects",
            Series::CpuGpuLights => "cpu-gpu-lights",
            Series::Appendix => "appendix",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    Gpu,
    Cpu,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
        }
    }
}

/// Today's date (UTC) as YYYY-MM-DD, for report headers.
/// Writes each `(name, text)` into `dir` (made if missing), each file whole or not at all;
/// returns the paths written.
pub fn write_texts(dir: &Path, files: &[(&str, String)]) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_owned(),
        reason: e.to_string(),
    })?;
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        crate::image::write_atomically(&path, |out| {
            out.write_all(text.as_bytes()).map_err(|e| e.to_string())
        })?;
        written.push(path);
    }
    Ok(written)
}

pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The proleptic Gregorian date of a count of days since 1970-01-01 (H. Hinnant's
/// algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// One measured point: the median of the repeats.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    pub series: Series,
    /// Scene name (appendix) or a description of the generated scene.
    pub scene: String,
    pub objects: u32,
    pub lights: u32,
    pub settings: RenderSettings,
    pub backend: Backend,
    /// GPU: frame time from timestamps (host wall time where the device has none).
    /// CPU: wall time of the reference tracer.
    pub ms: f64,
}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BenchConfig {
    /// The reduced series: fewer points at a quarter of the resolution.
    pub quick: bool,
    /// Frames per point; the median counts.
    pub repeat: usize,
    /// The numerical methods of both the CPU reference and the GPU.
    pub numerics: crate::scene::Numerics,
    /// How the CPU reference finds hits (the GPU renderer is given its own).
    pub accel: crate::bvh::Accel,
}

/// One point to measure, before it is measured.
struct Plan {
    series: Series,
    objects: u32,
    lights: u32,
    spheres_only: bool,
    depth: u32,
    backend: Backend,
}

/// The thesis's resolution for the generated series.
const SIDE: u32 = 700;

fn plans(quick: bool) -> Vec<Plan> {
    let depths: Vec<u32> = if quick { vec![0, 2] } else { (0..=4).collect() };
    let objects: Vec<u32> = if quick {
        vec![20, 111]
    } else {
        thesis_numbers::TABLE_6_2_OBJECTS.to_vec()
    };
    let lights: Vec<u32> = if quick { vec![1, 4] } else { (1..=8).collect() };
    let spheres: Vec<u32> = if quick {
        vec![20, 50]
    } else {
        thesis_numbers::TABLE_6_3_OBJECTS.to_vec()
    };
    let mut out = Vec::new();
    let plan = |series, objects, lights, spheres_only, depth, backend| Plan {
        series,
        objects,
        lights,
        spheres_only,
        depth,
        backend,
    };
    for &d in &depths {
        for &o in &objects {
            out.push(plan(Series::Objects, o, 1, false, d, Backend::Gpu));
        }
        for &l in &lights {
            out.push(plan(Series::Lights, 111, l, false, d, Backend::Gpu));
        }
        for &o in &spheres {
            for backend in [Backend::Cpu, Backend::Gpu] {
                out.push(plan(Series::CpuGpuObjects, o, 3, true, d, backend));
            }
        }
    }
    // Figure 6.4 does not say its depth; 3 is the middle of the thesis's range.
    for &l in &lights {
        for backend in [Backend::Cpu, Backend::Gpu] {
            out.push(plan(Series::CpuGpuLights, 50, l, true, 3, backend));
        }
    }
    out
}

/// How many points `run` will measure (for a progress bar).
pub fn point_count(config: &BenchConfig) -> usize {
    plans(config.quick).len() + thesis_numbers::APPENDIX.len()
}

fn time_gpu(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    settings: &RenderSettings,
    repeat: usize,
) -> Result<f64> {
    // One upload, then one unmeasured frame: pipelines and caches warm up.
    let prepared = gpu.prepare(scene)?;
    gpu.render_prepared(&prepared, settings)?;
    let mut times = Vec::new();
    for _ in 0..repeat {
        let start = Instant::now();
        let (image, profile) = gpu.render_prepared(&prepared, settings)?;
        if image.non_finite_count() > 0 {
            return Err(Error::NonFinite {
                count: image.non_finite_count(),
            });
        }
        times.push(
            profile
                .frame_ms
                .unwrap_or_else(|| start.elapsed().as_secs_f64() * 1e3),
        );
    }
    Ok(median(times))
}

fn time_cpu(
    scene: &Scene,
    settings: &RenderSettings,
    repeat: usize,
    numerics: crate::scene::Numerics,
    accel: crate::bvh::Accel,
) -> f64 {
    median(
        (0..repeat)
            .map(|_| {
                let start = Instant::now();
                let reference = trace::CpuReference {
                    numerics,
                    accel,
                    ..trace::CpuReference::default()
                };
                let _ = trace::render_with(scene, settings, reference, &|| {});
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    )
}

/// Appendix scene `name`: from `folder` when one is given, else the copy built into the
/// binary.
fn appendix_scene(name: &str, folder: Option<&Path>) -> Result<Scene> {
    match folder {
        Some(dir) => Ok(parse_file(&dir.join(format!("{name}.txt")))?.scene),
        None => {
            let text = thesis_scene(name)
                .ok_or_else(|| Error::Invalid(format!("no built-in scene `{name}`")))?;
            Ok(parse_str(text, &format!("scenes/thesis/{name}.txt (built in)"))?.scene)
        }
    }
}

/// Runs every point; `progress` hears about each one as it finishes. The appendix scenes
/// come from `scenes_dir` when given, else from the binary.
pub fn run(
    gpu: &mut GpuRenderer,
    config: &BenchConfig,
    scenes_dir: Option<&Path>,
    mut progress: impl FnMut(&Measurement),
) -> Result<Vec<Measurement>> {
    let side = if config.quick { SIDE / 4 } else { SIDE };
    let repeat = config.repeat.max(1);
    let mut out = Vec::new();
    for p in plans(config.quick) {
        let settings = RenderSettings {
            width: side,
            height: side,
            depth: p.depth,
        };
        let scene = generate(&GenerateOptions {
            objects: p.objects,
            lights: p.lights,
            spheres_only: p.spheres_only,
            settings,
            seed: 1,
        })?;
        let ms = match p.backend {
            Backend::Gpu => time_gpu(gpu, &scene, &settings, repeat)?,
            Backend::Cpu => {
                let ms = time_cpu(&scene, &settings, repeat, config.numerics, config.accel);
                crate::error::check_deadline("timing the CPU reference")?;
                ms
            }
        };
        let m = Measurement {
            series: p.series,
            // No commas: the CSV quotes this field, but simple readers need not care.
            scene: format!(
                "generated {} {} {} light(s)",
                p.objects,
                if p.spheres_only { "spheres" } else { "objects" },
                p.lights
            ),
            objects: p.objects,
            lights: p.lights,
            settings,
            backend: p.backend,
            ms,
        };
        progress(&m);
        out.push(m);
    }
    for (name, _) in thesis_numbers::APPENDIX {
        let scene = appendix_scene(name, scenes_dir)?;
        let file = scene.settings();
        let settings = if config.quick {
            RenderSettings {
                width: file.width / 4,
                height: file.height / 4,
                depth: file.depth,
            }
        } else {
            file
        };
        let m = Measurement {
            series: Series::Appendix,
            scene: name.to_owned(),
            objects: scene.object_count() as u32,
            lights: scene.lights.len() as u32,
            settings,
            backend: Backend::Gpu,
            ms: time_gpu(gpu, &scene, &settings, repeat)?,
        };
        progress(&m);
        out.push(m);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_from_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(10_957), (2000, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }

    #[test]
    fn the_quick_series_is_small_and_the_full_one_complete() {
        let full = plans(false);
        assert_eq!(
            full.iter().filter(|p| p.series == Series::Objects).count(),
            7 * 5
        );
        assert_eq!(
            full.iter().filter(|p| p.series == Series::Lights).count(),
            8 * 5
        );
        assert_eq!(
            full.iter()
                .filter(|p| p.series == Series::CpuGpuObjects)
                .count(),
            4 * 5 * 2
        );
        assert_eq!(
            full.iter()
                .filter(|p| p.series == Series::CpuGpuLights)
                .count(),
            8 * 2
        );
        assert!(plans(true).len() < 30);
    }
}
