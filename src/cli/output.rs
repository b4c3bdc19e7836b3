//! What the commands share for input and output: reading scenes, progress bars, counts and numbers in words, output files and folders.

use std::path::{Path, PathBuf};

use paprsek::image::check_output_path;
use paprsek::scene::{self};
use paprsek::{Error, Result};

/// `n` with the noun in the number it needs: "1 launch", "31 launches".
pub(crate) fn count(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// How messages name a scene argument: `<stdin>` for `-`.
pub(crate) fn scene_label(path: &Path) -> String {
    if path == Path::new("-") {
        "<stdin>".to_owned()
    } else {
        path.display().to_string()
    }
}

/// Reads a scene (`-`: standard input, named `<stdin>` in messages) and prints its
/// warnings.
pub(crate) fn load(path: &Path) -> Result<paprsek::Scene> {
    load_with_normals(path, None)
}

/// As [`load`], every mesh shaded as `normals` says where it is given, whatever its block
/// says: the modes are set before the OBJ files are read.
pub(crate) fn load_with_normals(
    path: &Path,
    normals: Option<scene::Normals>,
) -> Result<paprsek::Scene> {
    let parsed = if path == Path::new("-") {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text).map_err(|source| {
            Error::Read {
                path: PathBuf::from("<stdin>"),
                source,
            }
        })?;
        // A mesh's OBJ is then found relative to the current folder.
        let mut parsed = scene::parse_str(&text, "<stdin>")?;
        parsed.shade_meshes(normals);
        scene::resolve_meshes(&mut parsed, Path::new(""))?;
        parsed
    } else {
        scene::parse_file_shaded(path, normals)?
    };
    for warning in &parsed.warnings {
        super::say::warn(warning);
    }
    Ok(parsed.scene)
}

/// How often a progress bar on a stderr that is not a terminal (a CI log) says where it is.
const PROGRESS_LINE_EVERY: std::time::Duration = std::time::Duration::from_secs(10);

/// A progress bar on stderr with the time left, counting `unit`s, never with `-q`: drawn on
/// a terminal, and elsewhere (a CI log) a line every [`PROGRESS_LINE_EVERY`], so that a
/// long run is not silent for minutes.
pub(crate) fn progress_bar(len: u64, unit: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget};
    use std::io::IsTerminal;
    let shown = super::say::shows_progress();
    let terminal = std::io::stderr().is_terminal();
    let target = if shown && terminal {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    with_eta(&bar, unit);
    if shown && !terminal {
        progress_lines(&bar, unit);
    }
    bar
}

/// `bar` without a time left until its first step is done: a driver that makes the
/// GPU's timestamps visible only when the whole submission ends (lavapipe) would show "0s
/// left" for all of a long frame. Until then it says only the time gone.
pub(crate) fn no_eta_until_started(bar: &indicatif::ProgressBar, unit: &str) {
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} {{elapsed}} gone; {{pos}}/{{len}} {unit} seen done so far {{msg}}"
        ))
        .expect("a valid template"),
    );
}

/// The style of [`progress_bar`], for a bar whose time left can now be told.
pub(crate) fn with_eta(bar: &indicatif::ProgressBar, unit: &str) {
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} gone, {{eta}} left {{msg}}"
        ))
        .expect("a valid template"),
    );
}

/// Says where `bar` is every [`PROGRESS_LINE_EVERY`] until it is finished or dropped.
fn progress_lines(bar: &indicatif::ProgressBar, unit: &str) {
    let weak = bar.downgrade();
    let unit = unit.to_owned();
    let _ = std::thread::Builder::new()
        .name("progress lines".into())
        .spawn(move || loop {
            std::thread::sleep(PROGRESS_LINE_EVERY);
            let Some(bar) = weak.upgrade() else { return };
            if bar.is_finished() {
                return;
            }
            let message = bar.message();
            super::say::note(format_args!(
                "progress: {}/{} {unit}, {} s gone{}{}",
                bar.position(),
                bar.length().unwrap_or(0),
                bar.elapsed().as_secs(),
                if message.is_empty() { "" } else { ", " },
                message
            ));
        });
}

/// Checks, before the work, that the files of a run can be written into `dir`: an existing
/// folder that takes new files, or a folder that can be made.
pub(crate) fn check_output_folder(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        check_output_path(&dir.join("results.md"))
    } else {
        check_output_path(dir)
    }
}

/// Whether an output named `path` is standard output (`-`).
pub(crate) fn is_stdout(path: &Path) -> bool {
    path == Path::new("-")
}

/// Checks, before the work, that a text output can be written (`-`, standard output,
/// always can).
pub(crate) fn check_output(path: &Path) -> Result<()> {
    if is_stdout(path) {
        Ok(())
    } else {
        check_output_path(path)
    }
}

/// Checks a command's text outputs, each named by its flag, before the work; whether one of
/// them is standard output (`-`), which then takes the command's data from stdout. Two on
/// `-` are refused: their texts would run together.
pub(crate) fn check_text_outputs(outputs: &[(&str, &Option<PathBuf>)]) -> Result<bool> {
    let given = outputs
        .iter()
        .filter_map(|(flag, path)| path.as_deref().map(|p| (*flag, p)));
    let mut on_stdout = Vec::new();
    for (flag, path) in given {
        check_output(path)?;
        if is_stdout(path) {
            on_stdout.push(flag);
        }
    }
    match on_stdout[..] {
        [] => Ok(false),
        [_] => Ok(true),
        [first, second, ..] => Err(Error::Invalid(format!(
            "{first} - and {second} - would both write to standard output: give one a file"
        ))),
    }
}

/// Writes `text` to `path` whole or not at all, and says so; `-` writes it to standard
/// output.
pub(crate) fn write_text(path: &Path, text: &str) -> Result<()> {
    if is_stdout(path) {
        super::say::data(text);
        return Ok(());
    }
    paprsek::image::write_atomically(path, |out| {
        out.write_all(text.as_bytes()).map_err(|e| e.to_string())
    })?;
    super::say::note(format_args!("wrote {}", path.display()));
    Ok(())
}

pub(crate) fn default_output(scene: &Path) -> PathBuf {
    let stem = match scene.file_stem() {
        Some(stem) if scene != Path::new("-") => stem,
        _ => "render".as_ref(),
    };
    let mut name = PathBuf::from(stem);
    name.set_extension("png");
    name
}

/// Millions, thousands or units, for counts a person reads: one notation for every
/// report (`paprsek::profile::human`).
pub(crate) use paprsek::profile::human;
