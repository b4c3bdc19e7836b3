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
            Error::Scene(_) | Error::Read { .. } | Error::Invalid(_)
        )
    }
}

/// The library's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
