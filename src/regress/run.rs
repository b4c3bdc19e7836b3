//! One run of a suite: every selected case rendered once (on one device opened for the
//! run, each scene prepared once), held to its golden, or blessed.

use std::path::PathBuf;
use std::time::Instant;

use super::goldens::{Goldens, Identity};
use super::manifest::{Backend, CaseSettings};
use super::suite::{Case, Suite};
use crate::compare::{compare, Check, Comparison};
use crate::gpu::{GpuRenderer, Precision};
use crate::image::{is_non_finite_bits, Image};
use crate::scene::{Overrides, RenderSettings};
use crate::trace::CpuReference;
use crate::vk::ContextOptions;
use crate::{Error, Renderer, Result};

/// What a run is asked to do besides the suite's own settings.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Record every case's render as its golden instead of checking it.
    pub bless: bool,
    /// The backend of every case, over the manifest's.
    pub backend: Option<Backend>,
    /// How the GPU is opened (its device, validation, limits).
    pub context: ContextOptions,
}

/// How a case came out.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Passed,
    /// The render differs from its golden: `why` says by which check.
    Failed {
        why: String,
    },
    /// Not run on this driver, for the manifest's reason.
    Skipped {
        reason: String,
    },
    /// Recorded as its golden (`--bless`).
    Blessed {
        path: PathBuf,
    },
    /// The case could not be run: the suite is broken (a bad scene, no golden).
    Broken {
        error: String,
    },
}

impl Outcome {
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Passed => "passed",
            Outcome::Failed { .. } => "failed",
            Outcome::Skipped { .. } => "skipped",
            Outcome::Blessed { .. } => "blessed",
            Outcome::Broken { .. } => "broken",
        }
    }
}

/// One case's result: how it came out, what it was rendered with and held to, and the
/// comparison with every number.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub name: String,
    pub scene: PathBuf,
    pub outcome: Outcome,
    pub backend: Backend,
    pub identity: Option<Identity>,
    pub settings: Option<RenderSettings>,
    /// "exact" on the identity the golden was blessed on, else "checks".
    pub expectation: Option<&'static str>,
    pub checks: Vec<Check>,
    pub comparison: Option<Comparison>,
    /// The render and its golden, for the report.
    pub images: Option<(Image, Image)>,
    pub golden: Option<PathBuf>,
    pub seconds: f64,
}

/// The checks a case is held to on a driver other than its golden's, unless its manifest
/// gives its own: calibrated on test.txt (docs/regression-testing.md) so that the f64 CPU
/// reference against lavapipe passes, and a sphere moved by one unit, a glass's index
/// changed from 1.5 to 1.45 and a light 5% dimmer each fail both.
pub const DEFAULT_CHECKS: [&str; 2] = ["over-tolerance=0.003", "flip-p99=0.03"];

/// The renderers of a run: the GPU opened at most once, on the first case that needs it.
struct Renderers<'a> {
    context: &'a ContextOptions,
    gpu: Option<GpuRenderer>,
}

impl Renderers<'_> {
    fn gpu(&mut self) -> Result<&mut GpuRenderer> {
        if self.gpu.is_none() {
            self.gpu = Some(GpuRenderer::new(self.context)?);
        }
        Ok(self.gpu.as_mut().expect("just opened"))
    }

    fn identity(&mut self, backend: Backend) -> Result<Identity> {
        Ok(match backend {
            Backend::Cpu => Identity::cpu_reference(),
            Backend::Vulkan => Identity::of_device(self.gpu()?.device()),
        })
    }
}

/// Runs every case of `suite`, telling `progress` (cases done, cases in all, the case) as it
/// goes. An error only where the run cannot go on (the device lost, its time limit out);
/// a case that cannot run is `Broken`.
pub fn run(
    suite: &Suite,
    options: &RunOptions,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Vec<CaseResult>> {
    let goldens = Goldens::of_suite(&suite.dir);
    let mut renderers = Renderers {
        context: &options.context,
        gpu: None,
    };
    let mut results = Vec::new();
    for (i, case) in suite.cases.iter().enumerate() {
        progress(i, suite.cases.len(), &case.name);
        let start = Instant::now();
        let mut result = match run_case(case, options, &goldens, &mut renderers) {
            Ok(result) => result,
            Err(e) if e.ends_the_run() => return Err(e),
            Err(e) => CaseResult::broken(case, options, e),
        };
        result.seconds = start.elapsed().as_secs_f64();
        results.push(result);
    }
    progress(suite.cases.len(), suite.cases.len(), "");
    Ok(results)
}

impl CaseResult {
    fn new(case: &Case, backend: Backend, outcome: Outcome) -> CaseResult {
        CaseResult {
            name: case.name.clone(),
            scene: case.scene.clone(),
            outcome,
            backend,
            identity: None,
            settings: None,
            expectation: None,
            checks: Vec::new(),
            comparison: None,
            images: None,
            golden: None,
            seconds: 0.0,
        }
    }

    fn broken(case: &Case, options: &RunOptions, error: Error) -> CaseResult {
        let outcome = Outcome::Broken {
            error: error.to_string(),
        };
        CaseResult::new(case, backend_of(&case.settings, options), outcome)
    }
}

fn backend_of(settings: &CaseSettings, options: &RunOptions) -> Backend {
    options
        .backend
        .or(settings.backend)
        .unwrap_or(Backend::Vulkan)
}

fn run_case(
    case: &Case,
    options: &RunOptions,
    goldens: &Goldens,
    renderers: &mut Renderers<'_>,
) -> Result<CaseResult> {
    let settings = &case.settings;
    let backend = backend_of(settings, options);
    let identity = renderers.identity(backend)?;
    let mut result = CaseResult::new(case, backend, Outcome::Passed);
    result.identity = Some(identity.clone());
    if let Some(skip) = settings.skip.iter().find(|s| identity.matches(&s.driver)) {
        result.outcome = Outcome::Skipped {
            reason: skip.reason.clone(),
        };
        return Ok(result);
    }
    let checks = settings
        .checks
        .clone()
        .unwrap_or_else(|| DEFAULT_CHECKS.map(str::to_owned).to_vec())
        .iter()
        .map(|c| Check::parse(c))
        .collect::<Result<Vec<_>>>()?;
    let golden = match options.bless {
        true => None,
        false => Some(goldens.golden(&case.name, &identity)?.ok_or_else(|| {
            Error::Invalid(format!(
                "no golden for {} on {} / {}; record one with --bless",
                case.name, identity.device, identity.driver
            ))
        })?),
    };
    let (image, render_settings) = render(case, backend, renderers)?;
    result.settings = Some(render_settings);
    result.checks = checks;
    let Some(golden) = golden else {
        let path = goldens.bless(&case.name, &identity, &image)?;
        result.outcome = Outcome::Blessed { path };
        return Ok(result);
    };
    let reference = Image::load(&golden.path)?;
    result.golden = Some(golden.path.clone());
    result.expectation = Some(if golden.exact { "exact" } else { "checks" });
    result.outcome = judge(
        &reference,
        &image,
        golden.exact,
        &result.checks,
        &mut result.comparison,
    )?;
    result.images = Some((image, reference));
    Ok(result)
}

/// Whether `image` meets `reference`: the same bits where `exact`, else every check. NaN
/// or Inf in the render always fails.
fn judge(
    reference: &Image,
    image: &Image,
    exact: bool,
    checks: &[Check],
    comparison: &mut Option<Comparison>,
) -> Result<Outcome> {
    if (reference.width, reference.height) != (image.width, image.height) {
        return Ok(Outcome::Failed {
            why: format!(
                "the render is {}x{}, its golden {}x{}",
                image.width, image.height, reference.width, reference.height
            ),
        });
    }
    let c = compare(reference, image, 2)?;
    let non_finite = image
        .pixels
        .iter()
        .flatten()
        .filter(|v| is_non_finite_bits(**v))
        .count();
    let outcome = if non_finite > 0 {
        Outcome::Failed {
            why: format!("{non_finite} NaN or infinite channel values"),
        }
    } else if exact {
        let differing = image
            .pixels
            .iter()
            .zip(&reference.pixels)
            .filter(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits))
            .count();
        match differing {
            0 => Outcome::Passed,
            n => Outcome::Failed {
                why: format!(
                    "{n} pixels differ from the golden blessed on this device and driver, \
                     where every bit must match (largest difference {:.6})",
                    c.max_difference
                ),
            },
        }
    } else {
        let failed: Vec<String> = checks
            .iter()
            .filter(|k| !c.passes(k.metric, k.threshold))
            .map(|k| {
                format!(
                    "{} {:.6}, threshold {} {}",
                    k.metric.name(),
                    c.value(k.metric),
                    k.relation(),
                    k.threshold
                )
            })
            .collect();
        match failed.is_empty() {
            true => Outcome::Passed,
            false => Outcome::Failed {
                why: failed.join("; "),
            },
        }
    };
    *comparison = Some(c);
    Ok(outcome)
}

/// The case's render at its settings (the scene's own where the manifest gives none).
fn render(
    case: &Case,
    backend: Backend,
    renderers: &mut Renderers<'_>,
) -> Result<(Image, RenderSettings)> {
    let s = &case.settings;
    let parsed = crate::scene::parse_file(&case.scene)?;
    let scene = parsed.scene;
    // One side alone keeps the scene's aspect (Screen::size_for).
    let settings = scene.settings_with(&Overrides {
        width: s.width,
        height: s.height,
        depth: s.depth,
    })?;
    let spp = s.spp.unwrap_or(1);
    let precision = match s.precision.as_deref() {
        None | Some("f32") => Precision::F32,
        Some("f64") => Precision::F64,
        Some(other) => {
            return Err(Error::Invalid(format!(
                "{}: precision `{other}`; expected f32 or f64",
                case.name
            )))
        }
    };
    let image = match backend {
        Backend::Cpu => {
            let mut reference = CpuReference {
                samples: spp,
                ..CpuReference::default()
            };
            reference.render(&scene, &settings)?.image
        }
        Backend::Vulkan => {
            let gpu = renderers.gpu()?;
            gpu.set_schedule(s.schedule.as_deref().unwrap_or("auto"))?;
            let frame = gpu.options_mut();
            frame.precision = precision;
            frame.samples = spp;
            let prepared = gpu.prepare(&scene)?;
            gpu.render_prepared(&prepared, &settings)?.0
        }
    };
    Ok((image, settings))
}
