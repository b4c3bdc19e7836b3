//! The `paprsek` command line: parses the arguments, hands each command to its module in
//! `cli`, and maps errors to exit codes (0 success, 2 bad input, 1 runtime failure).

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::accuracy::{accuracy, AccuracyArgs};
use cli::bench::{bench_meshes, bench_plot, bench_thesis, BenchCommand};
use cli::check::check;
use cli::compare::{compare, CompareArgs};
use cli::devices::{devices, DevicesArgs};
use cli::options::OverrideArgs;
use cli::profile::{profile, ProfileArgs};
use cli::render::{render, RenderArgs};
use cli::scene::{export_scene, generate_scene, SceneCommand};
use cli::test::{test, TestArgs};
use cli::view::{view, ViewArgs};
use paprsek::Error;

#[derive(Parser)]
#[command(
    name = "paprsek",
    version,
    about = "A Whitted ray tracer: f64 CPU reference, Vulkan compute backend"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Only errors and warnings on stderr: no progress, no account of the run.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// The detail on stderr too: the rays by level, the kernels' times, the tree, the
    /// effects the scene calls for (and in `view`, a line per frame).
    #[arg(short, long, global = true)]
    verbose: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to an image.
    Render(RenderArgs),
    /// Time every GPU kernel of a scene's frame, over repeated frames.
    Profile(ProfileArgs),
    /// Compare two images (PNG, EXR or PFM); the exit code says whether they are within
    /// the threshold (0) or not (1).
    Compare(CompareArgs),
    /// Measure what each accuracy knob costs in GPU time and buys in error against a
    /// converged reference (docs/ACCURACY.md).
    Accuracy(AccuracyArgs),
    /// Redo the thesis's measurements on a device.
    Bench {
        #[command(subcommand)]
        suite: BenchCommand,
    },
    /// List the Vulkan devices with what paprsek needs to know of them.
    Devices(DevicesArgs),
    /// Validate a scene file and report what rendering it involves.
    Check {
        /// The scene file (- reads it from standard input).
        scene: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// The contribution cutoff the estimate assumes (see `render --cutoff`).
        #[arg(long, default_value_t = paprsek::scene::DEFAULT_CUTOFF, allow_negative_numbers = true)]
        cutoff: f32,
    },
    /// Make scene files.
    Scene {
        #[command(subcommand)]
        action: SceneCommand,
    },
    /// Hold a suite of scenes to their golden images: exit 0 all passed, 1 one changed, 2
    /// the suite is broken (docs/regression-testing.md).
    Test(TestArgs),
    /// Show a scene in a window, rendered again whenever the file is saved, the window
    /// resized, a key pressed or the camera dragged (docs/view.md; press H for the keys).
    View(ViewArgs),
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a reader that hangs up is an error on the next write to
    // stdout, which `cli::say::data` takes as the end of the data, not of the work.
    let cli = Cli::parse();
    cli::say::set_verbosity(if cli.quiet {
        cli::say::Verbosity::Quiet
    } else if cli.verbose {
        cli::say::Verbosity::Verbose
    } else {
        cli::say::Verbosity::Normal
    });
    let timeout = match &cli.command {
        Command::Render(a) => a.limit.timeout,
        Command::Profile(a) => a.limit.timeout,
        Command::Accuracy(a) => a.limit.timeout,
        Command::Test(a) => a.limit.timeout,
        Command::Bench {
            suite: BenchCommand::Thesis(a),
        } => a.limit.timeout,
        Command::Bench {
            suite: BenchCommand::Meshes(a),
        } => a.limit.timeout,
        _ => None,
    };
    if let Some(limit) = timeout {
        cli::start_the_clock(limit);
    }
    let result = match cli.command {
        Command::Render(args) => render(&args),
        Command::Devices(args) => devices(&args),
        Command::Compare(args) => return compare(&args),
        Command::Bench {
            suite: BenchCommand::Thesis(args),
        } => bench_thesis(&args),
        Command::Bench {
            suite: BenchCommand::Meshes(args),
        } => bench_meshes(&args),
        Command::Bench {
            suite: BenchCommand::Plot(args),
        } => bench_plot(&args),
        Command::Profile(args) => profile(&args),
        Command::Accuracy(args) => accuracy(&args),
        Command::Check {
            scene,
            overrides,
            cutoff,
        } => check(&scene, &overrides, cutoff),
        Command::Scene {
            action: SceneCommand::Generate(args),
        } => generate_scene(&args),
        Command::Scene {
            action: SceneCommand::Export(args),
        } => export_scene(&args),
        Command::View(args) => view(args),
        Command::Test(args) => match test(&args) {
            Ok(code) => return ExitCode::from(code),
            Err(error) => Err(error),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => failure(&error),
    }
}

/// Prints the error; exit code 2 for bad input, 1 for a failure while running.
fn failure(error: &Error) -> ExitCode {
    eprintln!("error: {error}");
    let code = if error.is_bad_input() { 2 } else { 1 };
    if matches!(error, Error::Timeout { .. }) {
        end_now(code);
    }
    ExitCode::from(code)
}

/// Ends the process at once with `code`, its output flushed. After a time limit the GPU
/// may still run the work given up on, in the driver's own threads (lavapipe's), and the
/// exit handlers of the driver and its compiler would free what those threads still use:
/// glibc then aborted on `free(): invalid pointer` now and then. Every output is whole or
/// absent by the time a command returns, so nothing is left to do.
fn end_now(code: u8) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit only ends the process.
    unsafe { libc::_exit(i32::from(code)) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every option and argument of every command, with the command's path.
    fn every_arg(cmd: &clap::Command, path: &str, out: &mut Vec<(String, clap::Arg)>) {
        let path = format!("{path} {}", cmd.get_name());
        for arg in cmd.get_arguments() {
            out.push((path.clone(), arg.clone()));
        }
        for sub in cmd.get_subcommands() {
            every_arg(sub, &path, out);
        }
    }

    #[test]
    fn every_option_of_every_command_says_what_it_does() {
        let mut all = Vec::new();
        every_arg(&Cli::command(), "", &mut all);
        assert!(all.len() > 100, "{}", all.len());
        let silent: Vec<String> = all
            .iter()
            .filter(|(_, a)| !matches!(a.get_id().as_str(), "help" | "version"))
            .filter(|(_, a)| a.get_help().is_none())
            .map(|(path, a)| format!("{path} {}", a.get_id()))
            .collect();
        assert!(silent.is_empty(), "options without help: {silent:?}");
    }

    #[test]
    fn numbers_given_wrong_are_said_in_words() {
        for (args, said) in [
            (
                vec!["paprsek", "render", "s.txt", "--spp", "-1"],
                "expected a whole number from 1 to 4096, found -1, which is negative",
            ),
            (
                vec!["paprsek", "view", "s.txt", "--frames", "0"],
                "expected a whole number 1 or more, found 0",
            ),
            (
                vec!["paprsek", "compare", "a.png", "b.png", "--tolerance", "0.5"],
                "expected a whole number from 0 to 255, found 0.5, which has a fraction",
            ),
            (
                vec!["paprsek", "render", "s.txt", "--width", "wide"],
                "found wide, which is not a number",
            ),
        ] {
            let error = Cli::try_parse_from(&args).err().expect("refused");
            assert_eq!(error.exit_code(), 2, "{args:?}");
            let text = error.to_string();
            assert!(text.contains(said), "{args:?}: {text}");
        }
    }
}
