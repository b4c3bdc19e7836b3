//! Where the commands' words go: what a command exists to print (a table, a list, a
//! scene's text) is data, on stdout; everything else is a message, on stderr, as much of it
//! as `-q` and `-v` ask for. A command that renders an image prints no data, so
//! `paprsek render S -o X 2>/dev/null` prints nothing, and a reader of stdout that hangs up
//! (`| head -1`) ends the data but not the work: its files are still written.

use std::fmt::Display;
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// How much a command says on stderr besides its errors and warnings.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
pub(crate) enum Verbosity {
    /// Errors and warnings only (`-q`).
    Quiet = 0,
    /// What ran and what was written.
    Normal = 1,
    /// The detail: rays, kernels, trees, features (`-v`).
    Verbose = 2,
}

static VERBOSITY: AtomicU8 = AtomicU8::new(Verbosity::Normal as u8);
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Sets how much every command says from now on.
pub(crate) fn set_verbosity(v: Verbosity) {
    VERBOSITY.store(v as u8, Ordering::Relaxed);
}

pub(crate) fn verbosity() -> Verbosity {
    match VERBOSITY.load(Ordering::Relaxed) {
        0 => Verbosity::Quiet,
        1 => Verbosity::Normal,
        _ => Verbosity::Verbose,
    }
}

/// Whether progress is shown at all (not with `-q`).
pub(crate) fn shows_progress() -> bool {
    verbosity() > Verbosity::Quiet
}

/// A line on stderr unless stderr is gone: a message must never end the work.
fn to_stderr(text: &dyn Display) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// What ran and what was written: shown unless `-q`.
pub(crate) fn note(text: impl Display) {
    if verbosity() >= Verbosity::Normal {
        to_stderr(&text);
    }
}

/// The detail of a run: shown with `-v`.
pub(crate) fn detail(text: impl Display) {
    if verbosity() >= Verbosity::Verbose {
        to_stderr(&text);
    }
}

/// A warning: always shown.
pub(crate) fn warn(text: impl Display) {
    to_stderr(&format_args!("warning: {text}"));
}

/// Data, on stdout, as given (add the newline). Once the reader has hung up the rest is
/// dropped, and the command goes on to finish its work and write its files.
pub(crate) fn data(text: impl Display) {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if write!(out, "{text}").and_then(|()| out.flush()).is_err() {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
}

/// A line of data on stdout (see [`data`]).
pub(crate) fn data_line(text: impl Display) {
    data(format_args!("{text}\n"));
}
