//! The library's one error type: every layer above `vk` fails with it, and `vk`'s own
//! errors become it (with the advice a user of the CLI needs) where they cross.

use std::path::PathBuf;

use crate::deadline::Deadline;
use crate::diagnostic::SceneError;
pub use crate::vk::{Memory, TimeLimit};

/// Everything the library can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene text is malformed; carries file, line, column, found and expected.
    #[error(transparent)]
    Scene(#[from] SceneError),

    /// An input file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// An output file could not be written; nothing was left at `path`.
    #[error("cannot write {}: {reason}", path.display())]
    Write { path: PathBuf, reason: String },

    /// An output names a place that cannot take it (its folder is missing, is a file or
    /// takes no new files, or the output is a folder itself): found before any work, so
    /// it is the caller's input, like a bad option.
    #[error("cannot write {}: {reason}", path.display())]
    Unwritable { path: PathBuf, reason: String },

    /// A render produced NaN or infinite values; such an image is never written.
    #[error("the image has {count} NaN or infinite channel values; nothing was written")]
    NonFinite { count: usize },

    /// No Vulkan loader, driver or device, or the validation layer is missing: the message
    /// names the fix.
    #[error("{0}")]
    NoVulkan(String),

    /// A Vulkan call failed.
    #[error("Vulkan error while {doing}: {result}")]
    Vulkan {
        doing: String,
        result: ash::vk::Result,
    },

    /// The device stopped working (a driver reset after a hang, a removed or crashed GPU):
    /// nothing it was doing can be finished.
    #[error(
        "the GPU device was lost while {doing} (a driver reset, a hang, or a removed device); \
         nothing unfinished was written. Run it again; if it happens again, try a smaller \
         frame or depth, or another device (--device, `paprsek devices`)"
    )]
    DeviceLost { doing: String },

    /// An allocation failed for want of memory, on the device or on the host.
    #[error(
        "out of {memory} memory while {doing}; nothing unfinished was written. Try smaller \
         tiles (--tile-budget MIB), a smaller frame, or another device (--device)"
    )]
    OutOfMemory { memory: Memory, doing: String },

    /// The work ran past its time limit and was stopped.
    #[error(
        "stopped while {doing}: {}; nothing unfinished was written",
        explain(limit)
    )]
    Timeout { doing: String, limit: TimeLimit },

    /// The frame asks for more memory than the device has or may use, even in the smallest
    /// tile: refused before any work, with the numbers.
    #[error("{0}")]
    TooLarge(String),

    /// The driver cut a kernel's loops short (llvmpipe's cap on loop turns) and no schedule
    /// could render the frame within it: the frame is refused, never returned incomplete.
    #[error("{0}")]
    LoopsCut(String),

    /// The GPU work could not be done (memory, limits, an internal inconsistency).
    #[error("GPU: {0}")]
    Gpu(String),

    /// The Vulkan validation layer reported errors (with PAPRSEK_VALIDATION=1).
    #[error("the Vulkan validation layer reported {} error(s):\n{}", .0.len(), .0.join("\n"))]
    Validation(Vec<String>),

    /// A window cannot be opened: no display, or one that cannot be reached. The message
    /// says what to do instead.
    #[error("{0}")]
    NoDisplay(String),

    /// A request the caller made that cannot be honoured (a bad option value, an output
    /// format that does not exist, a backend that is not available).
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// True when the failure is the caller's input (scene, arguments, unreadable input file)
    /// rather than something that went wrong while running. The CLI maps this to exit code 2.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Scene(_)
                | Error::Read { .. }
                | Error::Unwritable { .. }
                | Error::Invalid(_)
                | Error::TooLarge(_)
        )
    }

    /// True for a failure that ends the whole command, not just the piece of work it came
    /// from: its time limit ran out, or the device is gone. Reports that record a failed
    /// setting as a row and go on (`paprsek accuracy`) stop on these instead.
    pub fn ends_the_run(&self) -> bool {
        matches!(self, Error::Timeout { .. } | Error::DeviceLost { .. })
    }

    /// The error of work stopped at `deadline` while `doing`.
    pub fn past(deadline: &Deadline, doing: &str) -> Error {
        Error::Timeout {
            doing: doing.to_owned(),
            limit: TimeLimit::Deadline {
                seconds: deadline.limit().as_secs_f64(),
            },
        }
    }
}

/// An error once the process's deadline has passed, naming what was being done: the
/// CPU's long loops call it between rows and frames.
pub fn check_deadline(doing: &str) -> Result<()> {
    match crate::deadline::for_process() {
        Some(d) if d.passed() => Err(Error::past(&d, doing)),
        _ => Ok(()),
    }
}

/// A time limit as the user set it, and what to change.
fn explain(limit: &TimeLimit) -> String {
    match limit {
        TimeLimit::Deadline { seconds } => {
            format!("the time limit of {seconds} s (--timeout) ran out")
        }
        TimeLimit::Submission { seconds } => format!(
            "the GPU did not finish one submission in {seconds} s (a hung driver, or work \
             too long for one submission: set PAPRSEK_SUBMISSION_LIMIT=SECONDS higher, or \
             try a smaller frame or depth)"
        ),
    }
}

/// Vulkan's failures as the ray tracer reports them: the ones a user can act on keep
/// their kinds and gain advice in this type's messages.
impl From<crate::vk::Error> for Error {
    fn from(e: crate::vk::Error) -> Error {
        use crate::vk::Error as Vk;
        match e {
            Vk::Unavailable(message) => Error::NoVulkan(message),
            Vk::Unsupported(message) => Error::Invalid(message),
            Vk::Call { doing, result } => Error::Vulkan { doing, result },
            Vk::DeviceLost { doing } => Error::DeviceLost { doing },
            Vk::OutOfMemory { memory, doing } => Error::OutOfMemory { memory, doing },
            Vk::Timeout { doing, limit } => Error::Timeout { doing, limit },
            Vk::Refused(message) => Error::Gpu(message),
        }
    }
}

/// The library's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
