//! A suite's manifest, `paprsek-test.toml`: settings for every case (`[defaults]`) and for
//! one (`[cases."NAME"]`), the checks other drivers are held to, and cases to skip on a
//! driver, each with its reason.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::{Error, Result};

/// Which renderer a case runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The GPU renderer on Vulkan compute.
    Vulkan,
    /// The f64 CPU reference.
    Cpu,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Vulkan => "vulkan",
            Backend::Cpu => "cpu",
        }
    }
}

/// A case skipped on the drivers whose identity (device or driver string, as
/// `paprsek devices --json` gives it) contains `driver`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skip {
    pub driver: String,
    pub reason: String,
}

/// What a case is rendered with and held to; every field is optional, and a case's own
/// values replace the defaults'.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSettings {
    /// The width; with no height, the height follows the scene's own aspect.
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub depth: Option<u32>,
    pub spp: Option<u32>,
    pub schedule: Option<String>,
    pub backend: Option<Backend>,
    /// "f32" or "f64".
    pub precision: Option<String>,
    /// The checks a render on a driver other than its golden's must pass, as `compare
    /// --metric` takes them (`"flip-p99=0.03"`).
    pub checks: Option<Vec<String>>,
    #[serde(default)]
    pub skip: Vec<Skip>,
}

impl CaseSettings {
    /// These settings where given, else `base`'s; the skips of both.
    pub fn over(&self, base: &CaseSettings) -> CaseSettings {
        CaseSettings {
            width: self.width.or(base.width),
            height: self.height.or(base.height),
            depth: self.depth.or(base.depth),
            spp: self.spp.or(base.spp),
            schedule: self.schedule.clone().or_else(|| base.schedule.clone()),
            backend: self.backend.or(base.backend),
            precision: self.precision.clone().or_else(|| base.precision.clone()),
            checks: self.checks.clone().or_else(|| base.checks.clone()),
            skip: base.skip.iter().chain(&self.skip).cloned().collect(),
        }
    }
}

/// A suite's manifest.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The folder the cases' scene files are in, relative to the suite (by default the
    /// suite's own): a suite can hold the goldens of scenes kept elsewhere.
    pub scenes: Option<std::path::PathBuf>,
    #[serde(default)]
    pub defaults: CaseSettings,
    /// By case name: the scene's path under the suite, without `.txt`.
    #[serde(default)]
    pub cases: BTreeMap<String, CaseSettings>,
}

/// The manifest's file name in a suite's folder.
pub const MANIFEST: &str = "paprsek-test.toml";

impl Manifest {
    /// The manifest at `path`, or the empty one where there is no file; a mistake in it is
    /// an error that names the file, line and column.
    pub fn read(path: &Path) -> Result<Manifest> {
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Manifest::default()),
            Err(source) => {
                return Err(Error::Read {
                    path: path.to_owned(),
                    source,
                })
            }
        };
        Manifest::parse(&text, &path.display().to_string())
    }

    /// The manifest in `text`, from the file `label`.
    pub fn parse(text: &str, label: &str) -> Result<Manifest> {
        toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| {
                let line = text[..s.start].matches('\n').count() + 1;
                let column = text[..s.start]
                    .rsplit('\n')
                    .next()
                    .map_or(0, |l| l.chars().count())
                    + 1;
                format!(":{line}:{column}")
            });
            Error::Invalid(format!(
                "{label}{}: {}",
                at.unwrap_or_default(),
                e.message()
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_takes_its_own_values_over_the_defaults_and_the_skips_of_both() {
        let m = Manifest::parse(
            r#"
[defaults]
width = 64
height = 48
checks = ["flip-p99=0.03"]
skip = [{ driver = "NVIDIA", reason = "not yet blessed there" }]

[cases."glass/ball"]
width = 32
backend = "cpu"
skip = [{ driver = "llvmpipe", reason = "slow" }]
"#,
            "m.toml",
        )
        .unwrap();
        let case = m.cases["glass/ball"].over(&m.defaults);
        assert_eq!((case.width, case.height), (Some(32), Some(48)));
        assert_eq!(case.backend, Some(Backend::Cpu));
        assert_eq!(case.checks, Some(vec!["flip-p99=0.03".to_owned()]));
        assert_eq!(case.skip.len(), 2);
    }

    #[test]
    fn a_mistake_names_its_line_and_column() {
        let e = Manifest::parse("[defaults]\nwidht = 3\n", "suite/paprsek-test.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("suite/paprsek-test.toml:2:1: "), "{e}");
        assert!(e.contains("widht"), "{e}");
        let e = Manifest::parse("[defaults]\nbackend = \"metal\"\n", "m.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.toml:2:11: ") && e.contains("vulkan"),
            "{e}"
        );
    }
}
