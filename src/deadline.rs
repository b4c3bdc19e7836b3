//! A time limit on a whole command (`--timeout SECONDS`): the moment its work must be
//! done by. The GPU's waits give up at it (through `ContextOptions::deadline`), and the
//! CPU's loops look at the process's deadline between rows and frames, so that a command
//! past its limit stops with [`Error::Timeout`] instead of running on.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::{Error, Result, TimeLimit};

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

    /// The limit, for an error's message.
    pub fn time_limit(&self) -> TimeLimit {
        TimeLimit::Deadline {
            seconds: self.limit.as_secs_f64(),
        }
    }

    /// The error of work stopped at this deadline while `doing`.
    pub fn error(&self, doing: &str) -> Error {
        Error::Timeout {
            doing: doing.to_owned(),
            limit: self.time_limit(),
        }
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

/// An error once the process's deadline has passed, naming what was being done.
pub fn check(doing: &str) -> Result<()> {
    match PROCESS.get() {
        Some(d) if d.passed() => Err(d.error(doing)),
        _ => Ok(()),
    }
}
