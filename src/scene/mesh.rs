//! Meshes: the `<Mesh>` extension block (docs/scene-format.md) and the Wavefront OBJ files
//! it names. An OBJ is read here, line by line, so that every mistake in it is reported
//! with its file, line and column and the scene line that asked for it; its triangles are
//! placed by the block's transform and appended to the scene's, after the file's own.
//!
//! Shading stays flat: a mesh triangle is shaded with its geometric normal, like every
//! triangle of the thesis's model, and the OBJ's vertex normals (`vn`) are read past
//! (docs/scene-format.md says why).

use std::path::Path;

use glam::{DMat3, DVec3};

use super::error::{Diagnostic, SceneError};
use super::model::Triangle;
use super::parse::{Parsed, MAX_MAGNITUDE};
use crate::{Error, Result};

/// A `<Mesh>` item: the triangles of an OBJ file, scaled, rotated and moved, in one colour
/// and material or in one per OBJ group.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// The OBJ file as the scene spells it: relative to the scene file's folder.
    pub file: String,
    /// Applied first, per axis (default 1, 1, 1).
    pub scale: DVec3,
    /// Degrees about x, then about y, then about z (default 0, 0, 0).
    pub rotation: DVec3,
    /// Applied last (default 0, 0, 0).
    pub translation: DVec3,
    pub color: DVec3,
    /// Index into [`Scene::materials`] (0-based).
    pub material: usize,
    /// Another colour and material for the faces of named OBJ groups (`g` or `o`).
    pub groups: Vec<GroupLook>,
    /// How many of the scene's triangles this mesh made (they follow the file's own
    /// triangles, mesh after mesh); 0 until the OBJ is read.
    pub triangles: usize,
}

/// The look of one OBJ group in a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupLook {
    pub name: String,
    pub color: DVec3,
    /// Index into [`Scene::materials`] (0-based).
    pub material: usize,
}

impl Mesh {
    /// The transform from the OBJ's coordinates to the scene's: scale, then rotate about
    /// x, y, z in turn, then translate.
    pub fn place(&self, p: DVec3) -> DVec3 {
        self.rotation_matrix() * (self.scale * p) + self.translation
    }

    fn rotation_matrix(&self) -> DMat3 {
        let r = self.rotation;
        DMat3::from_rotation_z(r.z.to_radians())
            * DMat3::from_rotation_y(r.y.to_radians())
            * DMat3::from_rotation_x(r.x.to_radians())
    }

    /// True when the scale mirrors (an odd number of negative factors): the vertices of each
    /// face are then swapped, so that the winding, and with it the normal, still points out.
    pub fn mirrors(&self) -> bool {
        self.scale.x * self.scale.y * self.scale.z < 0.0
    }
}

/// Where a mesh's block stands in the scene file, for messages about its OBJ.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshSite {
    pub scene_file: String,
    /// The `file:` property's value.
    pub line: usize,
    pub column: usize,
    /// Each `group:` property's line and column, in the order of [`Mesh::groups`].
    pub groups: Vec<(usize, usize)>,
}

/// A face of an OBJ: its vertex positions (three or more) and its group.
struct Face {
    corners: Vec<usize>,
    group: usize,
    line: usize,
}

/// What an OBJ file holds that a mesh uses.
struct Obj {
    positions: Vec<DVec3>,
    faces: Vec<Face>,
    /// Group names in order of first use; faces before any `g`/`o` are in group 0, "".
    groups: Vec<String>,
}

/// A mistake in an OBJ file: where and what.
#[derive(Debug)]
struct ObjError {
    line: usize,
    column: usize,
    found: String,
    expected: String,
}

fn obj_error(line: usize, column: usize, found: impl Into<String>, expected: &str) -> ObjError {
    ObjError {
        line,
        column,
        found: found.into(),
        expected: expected.into(),
    }
}

/// Reads the statements of an OBJ that make geometry: `v`, `f`, `g`, `o`. Every other
/// statement (`vn`, `vt`, `usemtl`, `mtllib`, `s`, `l`, `p`, ...) is passed over; a face
/// of more than three corners is split into a fan from its first corner.
fn read_obj(text: &str) -> std::result::Result<Obj, ObjError> {
    let mut obj = Obj {
        positions: Vec::new(),
        faces: Vec::new(),
        groups: vec![String::new()],
    };
    let mut group = 0;
    for (i, raw) in text.split('\n').enumerate() {
        let line_no = i + 1;
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        let line = line.split('#').next().unwrap_or("");
        // Byte offset -> 1-based character column.
        let column = |byte: usize| line[..byte].chars().count() + 1;
        let mut words = line
            .split_whitespace()
            .map(|w| (w, w.as_ptr() as usize - line.as_ptr() as usize));
        let Some((keyword, _)) = words.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let mut p = [0.0; 3];
                for (k, slot) in p.iter_mut().enumerate() {
                    let Some((word, at)) = words.next() else {
                        return Err(obj_error(
                            line_no,
                            column(line.len()),
                            format!("{k} coordinates"),
                            "a vertex `v x y z`",
                        ));
                    };
                    *slot = obj_number(word).ok_or_else(|| {
                        obj_error(
                            line_no,
                            column(at),
                            format!("`{word}`"),
                            &format!("a finite coordinate of magnitude at most {MAX_MAGNITUDE:e}"),
                        )
                    })?;
                }
                obj.positions.push(DVec3::from_array(p));
            }
            "f" => {
                let mut corners = Vec::new();
                for (word, at) in words {
                    let index = word.split('/').next().unwrap_or("");
                    let count = obj.positions.len();
                    let resolved = index.parse::<i64>().ok().and_then(|n| {
                        if n > 0 && (n as u64) <= count as u64 {
                            Some(n as usize - 1)
                        } else if n < 0 && n.unsigned_abs() <= count as u64 {
                            Some(count - n.unsigned_abs() as usize)
                        } else {
                            None
                        }
                    });
                    let Some(corner) = resolved else {
                        return Err(obj_error(
                            line_no,
                            column(at),
                            format!("`{word}`"),
                            &format!(
                                "a vertex number from 1 to {count} (or -1 to -{count}) of the \
                                 vertices defined above"
                            ),
                        ));
                    };
                    corners.push(corner);
                }
                if corners.len() < 3 {
                    return Err(obj_error(
                        line_no,
                        column(0),
                        format!("a face of {} corner(s)", corners.len()),
                        "a face `f a b c ...` of at least 3 corners",
                    ));
                }
                obj.faces.push(Face {
                    corners,
                    group,
                    line: line_no,
                });
            }
            "g" | "o" => {
                let name = words.map(|(w, _)| w).collect::<Vec<_>>().join(" ");
                group = match obj.groups.iter().position(|g| *g == name) {
                    Some(g) => g,
                    None => {
                        obj.groups.push(name);
                        obj.groups.len() - 1
                    }
                };
            }
            _ => {}
        }
    }
    Ok(obj)
}

/// An OBJ coordinate: a decimal number, finite and within the scene format's range.
fn obj_number(word: &str) -> Option<f64> {
    let looks_numeric = word
        .chars()
        .all(|c| c.is_ascii_digit() || "+-.eE".contains(c))
        && word.chars().any(|c| c.is_ascii_digit());
    let v = looks_numeric.then(|| word.parse::<f64>().ok()).flatten()?;
    (v.is_finite() && v.abs() <= MAX_MAGNITUDE).then_some(v)
}

/// Reads every mesh's OBJ (relative to `folder`) and appends its placed triangles to the
/// scene's, mesh after mesh. Errors name the OBJ file, its line and column, and the scene
/// line of the mesh; a triangle that is placed outside the format's range is one too.
pub fn resolve_meshes(parsed: &mut Parsed, folder: &Path) -> Result<()> {
    resolve_meshes_with(parsed, folder, |path| std::fs::read(path))
}

/// As [`resolve_meshes`], with each OBJ's bytes from `read` (given the OBJ's path): how
/// the fuzzer and the tests hand over files that are not on disk.
pub fn resolve_meshes_with(
    parsed: &mut Parsed,
    folder: &Path,
    mut read: impl FnMut(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<()> {
    let Parsed {
        scene,
        mesh_sites,
        warnings,
    } = parsed;
    for (mesh, site) in scene.meshes.iter_mut().zip(mesh_sites.iter()) {
        let path = folder.join(&mesh.file);
        let label = path.display().to_string();
        let scene_error = |found: String, expected: String, hint: String| {
            Error::Scene(SceneError(Box::new(Diagnostic {
                file: site.scene_file.clone(),
                line: site.line,
                column: site.column,
                found,
                expected,
                hint,
            })))
        };
        let bytes = read(&path).map_err(|e| {
            scene_error(
                format!("`{}`, which cannot be read: {e}", mesh.file),
                "an OBJ file, relative to the scene's folder".into(),
                format!("looked for {label}"),
            )
        })?;
        let text = String::from_utf8_lossy(&bytes);
        let in_mesh = format!("in the mesh of {}:{}", site.scene_file, site.line);
        let obj = read_obj(&text).map_err(|e| {
            Error::Scene(SceneError(Box::new(Diagnostic {
                file: label.clone(),
                line: e.line,
                column: e.column,
                found: e.found,
                expected: e.expected,
                hint: in_mesh.clone(),
            })))
        })?;
        if obj.faces.is_empty() {
            return Err(scene_error(
                format!("`{}`, an OBJ without faces", mesh.file),
                "an OBJ file with at least one face (`f`)".into(),
                String::new(),
            ));
        }
        // Each group look must name a group the OBJ has.
        let mut looks = vec![(mesh.color, mesh.material); obj.groups.len()];
        for (look, &(line, column)) in mesh.groups.iter().zip(&site.groups) {
            let Some(g) = obj.groups.iter().position(|g| *g == look.name) else {
                let named: Vec<String> = obj
                    .groups
                    .iter()
                    .filter(|g| !g.is_empty())
                    .map(|g| format!("`{g}`"))
                    .collect();
                return Err(Error::Scene(SceneError(Box::new(Diagnostic {
                    file: site.scene_file.clone(),
                    line,
                    column,
                    found: format!("group `{}`", look.name),
                    expected: format!(
                        "a group of {}: {}",
                        mesh.file,
                        if named.is_empty() {
                            "it has none".to_owned()
                        } else {
                            named.join(", ")
                        }
                    ),
                    hint: String::new(),
                }))));
            };
            looks[g] = (look.color, look.material);
        }
        let placed: Vec<DVec3> = obj.positions.iter().map(|&p| mesh.place(p)).collect();
        if let Some(p) = placed
            .iter()
            .find(|p| !(p.abs().max_element() <= MAX_MAGNITUDE))
        {
            return Err(scene_error(
                format!("a vertex placed at {p}"),
                format!("a transform that keeps every vertex within {MAX_MAGNITUDE:e}"),
                String::new(),
            ));
        }
        let before = scene.triangles.len();
        let mut degenerate = 0usize;
        let mut first_degenerate = 0;
        for face in &obj.faces {
            let (color, material) = looks[face.group];
            for k in 1..face.corners.len() - 1 {
                let (mut b, mut c) = (face.corners[k], face.corners[k + 1]);
                if mesh.mirrors() {
                    std::mem::swap(&mut b, &mut c);
                }
                let triangle = Triangle {
                    vertices: [placed[face.corners[0]], placed[b], placed[c]],
                    color,
                    material,
                };
                if triangle.is_degenerate() {
                    if degenerate == 0 {
                        first_degenerate = face.line;
                    }
                    degenerate += 1;
                }
                scene.triangles.push(triangle);
            }
        }
        if degenerate > 0 {
            warnings.push(Diagnostic {
                file: label.clone(),
                line: first_degenerate,
                column: 1,
                found: format!("{degenerate} face triangle(s) of zero area, never hit"),
                expected: "faces that span a triangle".into(),
                hint: in_mesh.clone(),
            });
        }
        mesh.triangles = scene.triangles.len() - before;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_fan_and_negative_indices_resolve() {
        let obj = read_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf -4 -3 -2\n").unwrap();
        assert_eq!(obj.faces.len(), 2);
        assert_eq!(obj.faces[0].corners, vec![0, 1, 2, 3]);
        assert_eq!(obj.faces[1].corners, vec![0, 1, 2]);
    }

    #[test]
    fn mistakes_name_their_line_and_column() {
        let e = read_obj("v 0 0 0\nv 1 0 0\n\nf 1 2 7\n").err().unwrap();
        assert_eq!((e.line, e.column), (4, 7));
        let e = read_obj("v 0 nan 0\n").err().unwrap();
        assert_eq!((e.line, e.column), (1, 5));
        let e = read_obj("v 0 0\n").err().unwrap();
        assert_eq!(e.line, 1);
        let e = read_obj("v 0 0 0\nf 1 1\n").err().unwrap();
        assert!(e.found.contains("2 corner"));
    }

    #[test]
    fn the_transform_scales_rotates_then_moves() {
        let mesh = Mesh {
            file: String::new(),
            scale: DVec3::new(2.0, 1.0, 1.0),
            rotation: DVec3::new(0.0, 0.0, 90.0),
            translation: DVec3::new(0.0, 0.0, 5.0),
            color: DVec3::ONE,
            material: 0,
            groups: Vec::new(),
            triangles: 0,
        };
        let p = mesh.place(DVec3::X);
        assert!((p - DVec3::new(0.0, 2.0, 5.0)).length() < 1e-12, "{p}");
    }
}
