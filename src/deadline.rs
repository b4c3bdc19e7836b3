//! A time limit on a whole command (`--timeout SECONDS`): the moment its work must be
//! done by. The GPU's waits give up at it (through `ContextOptions::deadline`), and the
//! CPU's loops look at the process's deadline between rows and frames, so that a command
//! past its limit stops with `Error::Timeout` instead of running on
//! ([`crate::error::check_deadline`]).

use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A moment, and the limit it was set from (for the message).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deadline {
    at: Instant,
    limit: Duration,
}

impl Deadline {
    /// `limit` from now.
    pub fn after(limit: Duration) -> Deadline {
        let now = Instant::now();
        Deadline {
            // A limit too far away to represent is no limit in practice: a century.
            at: now
                .checked_add(limit)
                .unwrap_or_else(|| now + Duration::from_secs(100 * 365 * 24 * 3600)),
            limit,
        }
    }

    pub fn at(&self) -> Instant {
        self.at
    }

    pub fn passed(&self) -> bool {
        Instant::now() >= self.at
    }

    /// The limit it was set from.
    pub fn limit(&self) -> Duration {
        self.limit
    }
}

static PROCESS: OnceLock<Deadline> = OnceLock::new();

/// Sets the deadline of this process's work; only the first call counts (a command sets
/// it once, at its start).
pub fn set_for_process(deadline: Deadline) {
    let _ = PROCESS.set(deadline);
}

/// The process's deadline, if one was set.
pub fn for_process() -> Option<Deadline> {
    PROCESS.get().copied()
}

/// True once the process's deadline has passed: long CPU loops stop early on it.
pub fn process_deadline_passed() -> bool {
    PROCESS.get().is_some_and(Deadline::passed)
}
