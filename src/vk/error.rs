//! What can go wrong in this layer, in its own terms: the layers above turn these into
//! their errors and add the advice their users need (`crate::gpu` does for the ray
//! tracer).

use ash::vk;

/// A failure of the Vulkan layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// No Vulkan loader, driver or device, or the validation layer is missing: the message
    /// names the fix.
    #[error("{0}")]
    Unavailable(String),

    /// A device the caller asked for does not exist or lacks a feature the work needs.
    #[error("{0}")]
    Unsupported(String),

    /// A Vulkan call failed.
    #[error("Vulkan error while {doing}: {result}")]
    Call { doing: String, result: vk::Result },

    /// The device stopped working: nothing it was doing can be finished.
    #[error("the device was lost while {doing}")]
    DeviceLost { doing: String },

    /// An allocation failed for want of memory, on the device or on the host.
    #[error("out of {memory} memory while {doing}")]
    OutOfMemory { memory: Memory, doing: String },

    /// A wait for the GPU ran past its limit; the submission was abandoned.
    #[error("stopped while {doing}: {limit}")]
    Timeout { doing: String, limit: TimeLimit },

    /// A request this layer refuses rather than pass on to the driver as undefined
    /// behaviour: a misuse (a dispatch outside a recording, a resource of another
    /// device), or a size past the device's limits.
    #[error("{0}")]
    Refused(String),
}

/// The layer's result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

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

/// The limit that stopped a wait for the GPU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeLimit {
    /// The caller's deadline for the whole work (`ContextOptions::deadline`).
    Deadline { seconds: f64 },
    /// The longest one submission may take (`ContextOptions::submission_limit`, default
    /// [`super::DEFAULT_SUBMISSION_LIMIT`]): a driver that never finishes is reported
    /// instead of waited on forever.
    Submission { seconds: f64 },
}

impl std::fmt::Display for TimeLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimeLimit::Deadline { seconds } => write!(f, "the deadline of {seconds} s passed"),
            TimeLimit::Submission { seconds } => {
                write!(f, "the GPU did not finish one submission in {seconds} s")
            }
        }
    }
}

/// Wraps a failed Vulkan call with what was being done.
pub(super) fn check<T>(result: Result<T, vk::Result>, doing: &str) -> Result<T> {
    result.map_err(|result| failure(result, doing))
}

/// The error for a failed call: the failures a caller can act on (a lost device, no
/// memory) get their own kinds; the rest name the call's result.
pub(super) fn failure(result: vk::Result, doing: &str) -> Error {
    let doing = doing.to_owned();
    match result {
        vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { doing },
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => Error::OutOfMemory {
            memory: Memory::Device,
            doing,
        },
        vk::Result::ERROR_OUT_OF_HOST_MEMORY => Error::OutOfMemory {
            memory: Memory::Host,
            doing,
        },
        result => Error::Call { doing, result },
    }
}
