//! The command line, one module per command (its arguments, its run, its output), and
//! what the commands share: argument groups (`options`), input and output (`output`), and
//! the time limit.

pub(crate) mod accuracy;
pub(crate) mod bench;
pub(crate) mod check;
pub(crate) mod compare;
pub(crate) mod devices;
pub(crate) mod options;
pub(crate) mod output;
pub(crate) mod profile;
pub(crate) mod render;
pub(crate) mod say;
pub(crate) mod scene;
pub(crate) mod test;
pub(crate) mod view;

/// How long past its `--timeout` a command may take to stop on its own (the GPU's waits
/// and the CPU's loops notice the deadline) before the watchdog ends the process.
pub(crate) const TIMEOUT_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// Sets the process's deadline `limit` from now, which every GPU context made from then on
/// and the CPU's loops obey; and a watchdog for work that does not look at it (a BVH
/// build, say), which ends the process with exit 1 once the grace period is over too.
pub(crate) fn start_the_clock(limit: std::time::Duration) {
    let deadline = paprsek::deadline::Deadline::after(limit);
    paprsek::deadline::set_for_process(deadline);
    let _ = std::thread::Builder::new()
        .name("timeout watchdog".into())
        .spawn(move || {
            let end = deadline.at() + TIMEOUT_GRACE;
            while std::time::Instant::now() < end {
                std::thread::sleep(end.saturating_duration_since(std::time::Instant::now()));
            }
            paprsek::image::forbid_writes();
            eprintln!(
                "error: {} (the work in progress did not stop by itself within {} s of the \
                 limit, so the process was ended)",
                paprsek::Error::past(&deadline, "working"),
                TIMEOUT_GRACE.as_secs()
            );
            std::process::exit(1);
        });
}
