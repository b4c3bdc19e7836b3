//! Image regression testing of a user's own scenes (`paprsek test`): a suite is a folder of
//! scene files with goldens beside them; a run renders every case once, holds it to its
//! golden (exactly on the device and driver it was blessed on, by calibrated checks
//! elsewhere), and reports it in words, JSON and JUnit XML (docs/regression-testing.md).

mod goldens;
mod html;
mod manifest;
mod report;
mod run;
mod suite;

pub use goldens::{Golden, Goldens, Identity};
pub use html::write_report;
pub use manifest::{Backend, CaseSettings, Manifest, Skip, MANIFEST};
pub use report::{json, junit, junit_of, merge, summary, summary_of, Summary};
pub use run::{run, CaseResult, Outcome, RunOptions, DEFAULT_CHECKS};
pub use suite::{Case, Shard, Suite, GOLDEN_DIR};
