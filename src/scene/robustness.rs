//! What every input to the scene reader must give, whatever its bytes: a scene that
//! round-trips through the writer, or an error that points at a real line and column; never
//! a panic. One source of truth for the fuzz targets (`fuzz/`), which run these checks on
//! millions of generated inputs, and for `tests/robustness.rs`, which runs them on the seed
//! corpus and on every input the fuzzer ever failed on.

use std::path::Path;

use super::parse::{parse_bytes, parse_str, Parsed, MAX_MAGNITUDE};
use super::write::write_scene;
use super::{resolve_meshes_with, SceneError};
use crate::diagnostic::Diagnostic;
use crate::Error;

/// The name the checked scene text goes by in its diagnostics.
pub const SCENE_LABEL: &str = "fuzz.txt";
/// The OBJ name that [`MESH_SCENE`] refers to and [`check_obj_bytes`] answers with.
pub const OBJ_NAME: &str = "fuzz.obj";

/// The scene whose one mesh reads the OBJ under test: placed with a transform that
/// mirrors it (so the corner order is swapped too), one plain look.
pub const MESH_SCENE: &str = "scene file version 1.0
Number of lights: 1
Number of objects: 0
Number of materials: 1
<Camera>
  position: 0, 0, 5
  look at: 0, 0, 0
  up: 0, 1, 0
  field of view: 40
<end>
<Material>
  shininess: 1
  specular: 0
  reflection: 0
  refraction: 1
  transparency: 0
<end>
<Light>
  position: 0, 5, 5
  color: 1, 1, 1
<end>
<Mesh>
  file: fuzz.obj
  scale: -2, 1, 1
  rotation: 10, 20, 30
  translation: 0, 0, -1
  color: 0.5, 0.5, 0.5
  material: 1
<end>
";

/// The OBJ every mesh of a checked scene gets: one triangle in group `a`.
const SMALL_OBJ: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng a\nf 1 2 3\n";

/// Checks `bytes` as a scene file: it parses and round-trips through the writer (every
/// mesh then reading a one-triangle OBJ), or it is refused with a diagnostic at a place
/// inside `bytes`. The error says which promise was broken.
pub fn check_scene_bytes(bytes: &[u8]) -> Result<(), String> {
    let parsed = match parse_bytes(bytes, SCENE_LABEL) {
        Ok(parsed) => parsed,
        Err(e) => {
            // Every mistake named, not only the first, points inside the file.
            for d in e.all() {
                check_diagnostic(d, SCENE_LABEL, bytes, Lines::Scene)?;
            }
            return Ok(());
        }
    };
    check_warnings(&parsed, bytes)?;
    check_round_trip(&parsed)?;
    let mut resolved = parsed;
    match resolve_meshes_with(&mut resolved, Path::new(""), |_| Ok(SMALL_OBJ.to_vec())) {
        Ok(()) => check_resolved(&resolved),
        Err(Error::Scene(e)) => check_diagnostic(&e.0, SCENE_LABEL, bytes, Lines::Scene),
        Err(other) => Err(format!("a mesh failed with a non-scene error: {other}")),
    }
}

/// Checks `bytes` as the OBJ file of [`MESH_SCENE`]'s mesh: its triangles are placed,
/// finite and within range, or it is refused with a diagnostic inside the OBJ (or at the
/// scene's `<Mesh>` block, for a mistake of the whole file such as no faces).
pub fn check_obj_bytes(bytes: &[u8]) -> Result<(), String> {
    let mut parsed = parse_str(MESH_SCENE, SCENE_LABEL)
        .map_err(|e| format!("the mesh scene does not parse: {e}"))?;
    let before = parsed.scene.triangles.len();
    // Every file the mesh reads (the OBJ, and the material files it names) is `bytes`.
    let mut read = vec![OBJ_NAME.to_owned()];
    let resolved = resolve_meshes_with(&mut parsed, Path::new(""), |path| {
        read.push(path.display().to_string());
        Ok(bytes.to_vec())
    });
    match resolved {
        Ok(()) => {
            let added = parsed.scene.triangles.len() - before;
            if added == 0 || added != parsed.scene.meshes[0].triangles {
                return Err(format!(
                    "the mesh added {added} triangles but counts {}",
                    parsed.scene.meshes[0].triangles
                ));
            }
            for file in &read {
                check_warnings_in(&parsed.warnings, file, bytes, Lines::Obj)?;
            }
            check_resolved(&parsed)
        }
        Err(Error::Scene(SceneError(d, _))) if read.contains(&d.file) => {
            check_diagnostic(&d, &d.file, bytes, Lines::Obj)
        }
        Err(Error::Scene(SceneError(d, _))) => {
            check_diagnostic(&d, SCENE_LABEL, MESH_SCENE.as_bytes(), Lines::Scene)
        }
        Err(other) => Err(format!("the OBJ failed with a non-scene error: {other}")),
    }
}

/// `parse(write(scene)) == scene`, and writing that again gives the same text.
fn check_round_trip(parsed: &Parsed) -> Result<(), String> {
    let written = write_scene(&parsed.scene);
    let reread = parse_str(&written, "written.txt")
        .map_err(|e| format!("the written scene does not parse: {e}\n{written}"))?;
    if reread.scene != parsed.scene {
        return Err(format!(
            "the written scene reads back differently:\n{:?}\nagainst\n{:?}",
            reread.scene, parsed.scene
        ));
    }
    if write_scene(&reread.scene) != written {
        return Err("writing the scene again changes the text".into());
    }
    Ok(())
}

/// Every triangle of a resolved scene is finite and within the format's range.
fn check_resolved(parsed: &Parsed) -> Result<(), String> {
    for t in &parsed.scene.triangles {
        if !t
            .vertices
            .iter()
            .all(|v| v.abs().max_element() <= MAX_MAGNITUDE)
        {
            return Err(format!("a triangle out of range: {:?}", t.vertices));
        }
    }
    Ok(())
}

fn check_warnings(parsed: &Parsed, bytes: &[u8]) -> Result<(), String> {
    check_warnings_in(&parsed.warnings, SCENE_LABEL, bytes, Lines::Scene)
}

/// How a reader counts lines: a scene file's end at `\n` (a `\r` before it dropped); an
/// OBJ's and a material file's at `\n`, `\r\n` or a lone `\r`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Lines {
    Scene,
    Obj,
}

/// Each warning about `file` points inside `bytes`.
fn check_warnings_in(
    warnings: &[Diagnostic],
    file: &str,
    bytes: &[u8],
    lines: Lines,
) -> Result<(), String> {
    warnings
        .iter()
        .filter(|w| w.file == file)
        .try_for_each(|w| check_diagnostic(w, file, bytes, lines))
}

/// A diagnostic names `file`, says what it expected and found, and points at a line of
/// `bytes` (or the line just after the last, for "the file ended") and a column of that
/// line or just after its end.
fn check_diagnostic(d: &Diagnostic, file: &str, bytes: &[u8], kind: Lines) -> Result<(), String> {
    let fail = |why: &str| Err(format!("{why}: {d}"));
    if d.file != file {
        return fail(&format!(
            "the diagnostic names {} instead of {file}",
            d.file
        ));
    }
    if d.expected.is_empty() || d.found.is_empty() {
        return fail("the diagnostic does not say what was expected and found");
    }
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = match kind {
        Lines::Scene => text.split('\n').collect(),
        Lines::Obj => text
            .split("\r\n")
            .flat_map(|l| l.split(['\n', '\r']))
            .collect(),
    };
    if d.line == 0 || d.line > lines.len() + 1 {
        return fail(&format!(
            "line {} is not in the file of {} lines",
            d.line,
            lines.len()
        ));
    }
    let length = lines.get(d.line - 1).map_or(0, |l| l.chars().count());
    if d.column == 0 || d.column > length + 1 {
        return fail(&format!(
            "column {} is not in line {} of {length} characters",
            d.column, d.line
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diagnostic(file: &str, line: usize, column: usize) -> Diagnostic {
        Diagnostic {
            file: file.into(),
            line,
            column,
            found: "`x`".into(),
            expected: "a number".into(),
            hint: String::new(),
        }
    }

    #[test]
    fn a_diagnostic_outside_the_input_breaks_the_promise() {
        let text = b"ab\ncdef\n";
        // Inside: any column of a line, just past its end, and the line after the last.
        for (line, column) in [(1, 1), (1, 3), (2, 5), (3, 1)] {
            check_diagnostic(&diagnostic("f", line, column), "f", text, Lines::Scene).unwrap();
        }
        // Outside: line or column 0, past a line's end, past the file, another file, and
        // a diagnostic that does not say what it expected.
        for (line, column) in [(0, 1), (1, 0), (1, 4), (2, 6), (5, 1)] {
            assert!(
                check_diagnostic(&diagnostic("f", line, column), "f", text, Lines::Scene).is_err()
            );
        }
        assert!(check_diagnostic(&diagnostic("g", 1, 1), "f", text, Lines::Scene).is_err());
        let mut vague = diagnostic("f", 1, 1);
        vague.expected.clear();
        assert!(check_diagnostic(&vague, "f", text, Lines::Scene).is_err());
    }

    #[test]
    fn an_obj_counts_its_lines_as_the_obj_reader_does() {
        // Old-Mac line ends: three lines for the OBJ reader, one for a scene file.
        let text = b"v 0 0 0\rv 1 0 0\r\nf 1 2 9";
        check_diagnostic(&diagnostic("f", 3, 7), "f", text, Lines::Obj).unwrap();
        assert!(check_diagnostic(&diagnostic("f", 3, 7), "f", text, Lines::Scene).is_err());
        // The property holds for an OBJ whose material file (the same bytes, as the
        // fuzzer hands over every file) has a mistake of its own.
        check_obj_bytes(b"mtllib fuzz.mtl\nKd 1 1 1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
            .unwrap();
        check_obj_bytes(b"\xef\xbb\xbfv 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 \\\r 3 9\r").unwrap();
    }

    #[test]
    fn the_mesh_scene_parses_with_its_one_mesh() {
        let parsed = parse_str(MESH_SCENE, SCENE_LABEL).unwrap();
        assert_eq!(parsed.scene.meshes.len(), 1);
        assert_eq!(parsed.scene.meshes[0].file, OBJ_NAME);
    }
}
