//! The library's one error type.

use std::path::PathBuf;

use crate::scene::SceneError;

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
    #[error("stopped while {doing}: {limit}; nothing unfinished was written")]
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
            Error::Scene(_) | Error::Read { .. } | Error::Invalid(_) | Error::TooLarge(_)
        )
    }

    /// True for a failure that ends the whole command, not just the piece of work it came
    /// from: its time limit ran out, or the device is gone. Reports that record a failed
    /// setting as a row and go on (`paprsek accuracy`) stop on these instead.
    pub fn ends_the_run(&self) -> bool {
        matches!(self, Error::Timeout { .. } | Error::DeviceLost { .. })
    }
}

/// Which memory ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memory {
    /// The GPU's own memory (device-local heaps).
    Device,
    /// Memory the host and the device share (staging and readback buffers).
    HostVisible,
    /// The host's memory.
    Host,
}

impl std::fmt::Display for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Memory::Device => "device",
            Memory::HostVisible => "host-visible device",
            Memory::Host => "host",
        })
    }
}

/// The limit that stopped work that took too long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeLimit {
    /// The caller's limit on the whole command (`--timeout SECONDS`).
    Deadline { seconds: f64 },
    /// The longest one GPU submission may take (`PAPRSEK_SUBMISSION_LIMIT`, default
    /// [`crate::vk::DEFAULT_SUBMISSION_LIMIT`]): a driver that never finishes is reported
    /// instead of waited on forever.
    Submission { seconds: f64 },
}

impl std::fmt::Display for TimeLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimeLimit::Deadline { seconds } => {
                write!(f, "the time limit of {seconds} s (--timeout) ran out")
            }
            TimeLimit::Submission { seconds } => write!(
                f,
                "the GPU did not finish one submission in {seconds} s (a hung driver, or \
                 work too long for one submission: set PAPRSEK_SUBMISSION_LIMIT=SECONDS \
                 higher, or try a smaller frame or depth)"
            ),
        }
    }
}

/// The library's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
