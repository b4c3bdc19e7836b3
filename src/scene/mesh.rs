//! Meshes: the `<Mesh>` extension block (docs/scene-format.md) and the Wavefront OBJ files
//! it names. An OBJ is read here, line by line, so that every mistake in it is reported
//! with its file, line and column and the scene line that asked for it; its triangles are
//! placed by the block's transform and appended to the scene's, after the file's own.
//!
//! A mesh is shaded flat, with each triangle's geometric normal, like every triangle of
//! the thesis's model, unless its block says `normals: smooth`: then the OBJ's vertex
//! normals (`vn`), placed by the block's transform, go with each triangle that has one at
//! every corner (docs/shading.md, "Smooth shading").

use std::path::Path;

use glam::{DMat3, DVec3};

use super::model::{Material, Triangle};
use super::parse::{Parsed, MAX_MAGNITUDE, MAX_SHININESS};
use crate::diagnostic::{Diagnostic, SceneError};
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
    /// How many of the scene's materials this mesh made from its OBJ's `.mtl` files (they
    /// follow the file's own materials, mesh after mesh); 0 until the OBJ is read.
    pub materials: usize,
    /// Flat (the default) or smooth shading.
    pub normals: Normals,
    /// Smooth shading's crease angle in degrees (0 to 180): a corner without a `vn` takes
    /// the normal of the faces around its vertex that meet its own face at less than this
    /// angle ([`DEFAULT_CREASE_DEGREES`] unless the block says `crease:`).
    pub crease: f64,
}

/// The crease angle a smooth mesh's block need not give: a cube's edges (90 degrees) stay
/// sharp, and a curved surface cut in as few as 8 facets a turn (45) is smoothed.
pub const DEFAULT_CREASE_DEGREES: f64 = 45.0;

/// How a mesh's triangles are shaded: with their geometric normals, or with the OBJ's
/// vertex normals interpolated across each triangle (docs/shading.md, "Smooth shading").
/// Flat is the default, so that a scene renders as it did before the property existed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Normals {
    #[default]
    Flat,
    Smooth,
}

impl Normals {
    /// The spelling in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Normals::Flat => "flat",
            Normals::Smooth => "smooth",
        }
    }

    pub fn from_name(name: &str) -> Option<Normals> {
        [Normals::Flat, Normals::Smooth]
            .into_iter()
            .find(|n| n.name() == name)
    }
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

    /// A vertex normal placed by the transform: normals go by the inverse transpose of the
    /// linear part (rotate after dividing by the scale), so that they stay perpendicular
    /// to the placed surface; unit length, or `None` for a normal of no direction.
    pub fn place_normal(&self, n: DVec3) -> Option<DVec3> {
        let placed = self.rotation_matrix() * (n / self.scale);
        let unit = placed.normalize_or_zero();
        (unit != DVec3::ZERO && unit.is_finite()).then_some(unit)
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

/// A face of an OBJ: its vertex positions (three or more), the normal of each corner
/// where the face names one, its group and its material.
struct Face {
    corners: Vec<usize>,
    normals: Vec<Option<usize>>,
    group: usize,
    material: usize,
    line: usize,
}

/// What an OBJ file holds that a mesh uses.
struct Obj {
    positions: Vec<DVec3>,
    /// The `vn` statements, as written (unit length is not required).
    normals: Vec<DVec3>,
    faces: Vec<Face>,
    /// Group names in order of first use; faces before any `g`/`o` are in group 0, "".
    groups: Vec<String>,
    /// Material names (`usemtl`) in order of first use; faces before any are in 0, "".
    materials: Vec<String>,
    /// The material files the OBJ names (`mtllib`), with the line naming each.
    libraries: Vec<(String, usize)>,
    /// Statements that are no OBJ statement (`vx 1 2`, a typing slip): each keyword once,
    /// with its first line, and how many statements in all.
    unknown: Vec<(String, usize)>,
    unknown_count: usize,
}

/// The OBJ statements read for nothing but their place: texture coordinates,
/// smoothing, lines, points, free-form geometry and render attributes (the OBJ
/// specification's keywords).
const OBJ_STATEMENTS_PASSED_OVER: [&str; 33] = [
    "vt",
    "vp",
    "s",
    "l",
    "p",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "mg",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "usemap",
    "maplib",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "call",
    "csh",
    "res",
];

/// At most this many unknown statements are named in warnings; the rest are counted.
const UNKNOWN_STATEMENTS_NAMED: usize = 5;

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

/// One statement of an OBJ: a line, or several joined where a line ends in `\` (the
/// format's continuation), without comments; each piece remembers the file line it came
/// from (it starts that line), so that a column in the statement is a column in the file.
struct Statement {
    text: String,
    /// (byte offset in `text`, file line number) of each line joined.
    pieces: Vec<(usize, usize)>,
}

impl Statement {
    /// The file line and 1-based character column of byte `at` of the statement.
    fn position(&self, at: usize) -> (usize, usize) {
        let &(start, line) = self
            .pieces
            .iter()
            .rev()
            .find(|(start, _)| *start <= at)
            .unwrap_or(&self.pieces[0]);
        (line, self.text[start..at].chars().count() + 1)
    }

    /// The statement's words, each with its byte offset in `text`.
    fn words(&self) -> impl Iterator<Item = (&str, usize)> {
        let text = self.text.as_str();
        text.split_whitespace()
            .map(move |w| (w, w.as_ptr() as usize - text.as_ptr() as usize))
    }

    /// A mistake at byte `at` of the statement.
    fn error(&self, at: usize, found: String, expected: &str) -> ObjError {
        let (line, column) = self.position(at);
        obj_error(line, column, found, expected)
    }
}

/// The statements of an OBJ text. Lines end at `\n`, `\r\n` or a lone `\r` (old Mac
/// files); a leading byte-order mark is not part of the first line; `#` starts a comment.
fn statements(text: &str) -> Vec<Statement> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    let mut current: Option<Statement> = None;
    let mut rest = text;
    let mut number = 0;
    while !rest.is_empty() || number == 0 {
        number += 1;
        let end = rest.find(['\n', '\r']).unwrap_or(rest.len());
        let line = &rest[..end];
        rest = &rest[end..];
        rest = rest
            .strip_prefix("\r\n")
            .or_else(|| rest.strip_prefix('\n'))
            .or_else(|| rest.strip_prefix('\r'))
            .unwrap_or(rest);
        let content = line.split('#').next().unwrap_or("");
        let trimmed = content.trim_end();
        let (content, continues) = match trimmed.strip_suffix('\\') {
            Some(before) => (before, true),
            None => (content, false),
        };
        let mut statement = current.take().unwrap_or(Statement {
            text: String::new(),
            pieces: Vec::new(),
        });
        if !statement.text.is_empty() {
            statement.text.push(' ');
        }
        statement.pieces.push((statement.text.len(), number));
        statement.text.push_str(content);
        if continues && !rest.is_empty() {
            current = Some(statement);
        } else {
            out.push(statement);
        }
    }
    out
}

/// Reads the statements of an OBJ that make geometry and looks: `v`, `vn`, `f`, `g`, `o`,
/// `usemtl` and `mtllib`. Every other OBJ statement (`vt`, `s`, `l`, `p`, ...) is
/// passed over, and a word that is no OBJ statement is kept for a warning.
fn read_obj(text: &str) -> std::result::Result<Obj, ObjError> {
    let mut obj = Obj {
        positions: Vec::new(),
        normals: Vec::new(),
        faces: Vec::new(),
        groups: vec![String::new()],
        materials: vec![String::new()],
        libraries: Vec::new(),
        unknown: Vec::new(),
        unknown_count: 0,
    };
    let statements = statements(text);
    // For the message of a face that names a vertex defined only below it.
    let all_vertices = statements
        .iter()
        .filter(|s| s.text.split_whitespace().next() == Some("v"))
        .count();
    let (mut group, mut material) = (0, 0);
    for statement in &statements {
        let mut words = statement.words();
        let Some((keyword, keyword_at)) = words.next() else {
            continue;
        };
        match keyword {
            "v" => obj
                .positions
                .push(vertex(statement, words, "a vertex `v x y z`")?),
            "vn" => obj
                .normals
                .push(vertex(statement, words, "a vertex normal `vn x y z`")?),
            "f" => {
                let counts = (obj.positions.len(), all_vertices, obj.normals.len());
                let (corners, normals) = face_corners(statement, words, counts)?;
                if corners.len() < 3 {
                    return Err(statement.error(
                        keyword_at,
                        format!("a face of {} corner(s)", corners.len()),
                        "a face `f a b c ...` of at least 3 corners",
                    ));
                }
                obj.faces.push(Face {
                    corners,
                    normals,
                    group,
                    material,
                    line: statement.position(keyword_at).0,
                });
            }
            "mtllib" => {
                let line = statement.position(keyword_at).0;
                obj.libraries
                    .extend(words.map(|(w, _)| (w.to_owned(), line)));
            }
            "g" | "o" | "usemtl" => {
                let name = words.map(|(w, _)| w).collect::<Vec<_>>().join(" ");
                if keyword == "usemtl" {
                    material = index_of(&mut obj.materials, name);
                } else {
                    group = index_of(&mut obj.groups, name);
                }
            }
            other if OBJ_STATEMENTS_PASSED_OVER.contains(&other) => {}
            other => {
                obj.unknown_count += 1;
                if obj.unknown.len() < UNKNOWN_STATEMENTS_NAMED
                    && !obj.unknown.iter().any(|(k, _)| k == other)
                {
                    obj.unknown
                        .push((other.to_owned(), statement.position(keyword_at).0));
                }
            }
        }
    }
    Ok(obj)
}

/// The index of `name` in `names`, added at the end if it is not there yet.
fn index_of(names: &mut Vec<String>, name: String) -> usize {
    match names.iter().position(|g| *g == name) {
        Some(g) => g,
        None => {
            names.push(name);
            names.len() - 1
        }
    }
}

/// The three coordinates of a `v` or `vn` statement (`what` it is, for messages), from its
/// `words` after the keyword.
fn vertex<'s>(
    statement: &Statement,
    mut words: impl Iterator<Item = (&'s str, usize)>,
    what: &str,
) -> std::result::Result<DVec3, ObjError> {
    let mut p = [0.0; 3];
    for (k, slot) in p.iter_mut().enumerate() {
        let Some((word, word_at)) = words.next() else {
            return Err(statement.error(statement.text.len(), format!("{k} coordinates"), what));
        };
        *slot = obj_number(word).ok_or_else(|| {
            statement.error(
                word_at,
                format!("`{word}`"),
                &format!("a finite coordinate of magnitude at most {MAX_MAGNITUDE:e}"),
            )
        })?;
    }
    Ok(DVec3::from_array(p))
}

/// The corners of an `f` statement, from its `words` after the keyword, as indices of the
/// `vertices` above it (of `all_vertices` in the file), and each corner's normal as an index
/// of the `normals` (`vn`) above it where the corner names one (`v//n` or `v/t/n`): `n`
/// from 1, or `-n` back from the last. A texture index is passed over.
fn face_corners<'s>(
    statement: &Statement,
    words: impl Iterator<Item = (&'s str, usize)>,
    (vertices, all_vertices, normals): (usize, usize, usize),
) -> std::result::Result<(Vec<usize>, Vec<Option<usize>>), ObjError> {
    let mut corners = Vec::new();
    let mut corner_normals = Vec::new();
    for (word, word_at) in words {
        let mut parts = word.split('/');
        let index = parts.next().unwrap_or("");
        let number = index.parse::<i64>().ok();
        let Some(corner) = number.and_then(|n| resolve_index(n, vertices)) else {
            let later = number.is_some_and(|n| n > 0 && (n as u64) <= all_vertices as u64);
            let expected = match (vertices, later) {
                (0, _) => "a vertex defined above the face: OBJ faces refer only to vertices \
                           before them, and none comes before this one"
                    .to_owned(),
                (_, true) => format!(
                    "a vertex number from 1 to {vertices} (or -1 to -{vertices}): vertex {index} \
                     is defined only below this face, and OBJ faces refer only to vertices \
                     before them"
                ),
                _ => format!(
                    "a vertex number from 1 to {vertices} (or -1 to -{vertices}) of the \
                     vertices defined above"
                ),
            };
            return Err(statement.error(word_at, format!("`{word}`"), &expected));
        };
        corners.push(corner);
        let normal = match parts.nth(1).filter(|n| !n.is_empty()) {
            None => None,
            Some(text) => {
                let resolved = text
                    .parse::<i64>()
                    .ok()
                    .and_then(|n| resolve_index(n, normals));
                if resolved.is_none() {
                    let expected = if normals == 0 {
                        "a vertex normal defined above the face (`vn x y z`): none comes \
                         before this one"
                            .to_owned()
                    } else {
                        format!(
                            "a vertex normal number from 1 to {normals} (or -1 to -{normals}) \
                             of the `vn` statements above"
                        )
                    };
                    return Err(statement.error(word_at, format!("`{word}`"), &expected));
                }
                resolved
            }
        };
        corner_normals.push(normal);
    }
    Ok((corners, corner_normals))
}

/// An OBJ index `n` of `count` items above it: from 1, or back from the last for `-n`.
fn resolve_index(n: i64, count: usize) -> Option<usize> {
    if n > 0 && (n as u64) <= count as u64 {
        Some(n as usize - 1)
    } else if n < 0 && n.unsigned_abs() <= count as u64 {
        Some(count - n.unsigned_abs() as usize)
    } else {
        None
    }
}

/// A material of a `.mtl` file, as far as the file gives it.
#[derive(Debug, Clone, Default, PartialEq)]
struct MtlMaterial {
    /// Diffuse colour (`Kd`).
    kd: Option<DVec3>,
    /// Specular colour (`Ks`).
    ks: Option<DVec3>,
    /// Specular exponent (`Ns`).
    ns: Option<f64>,
    /// Refractive index (`Ni`).
    ni: Option<f64>,
    /// Transparency: `1 - d`, or `Tr` where there is no `d`.
    transparency: Option<f64>,
    /// The file gave `d`, which comes before `Tr`.
    dissolve: bool,
    /// Illumination model (`illum`).
    illum: Option<u32>,
}

impl MtlMaterial {
    /// The colour and material of paprsek's model that this material maps onto, with what
    /// the file does not say taken from the mesh's own `color` and `material`
    /// (docs/scene-format.md has the table):
    /// - `Kd` is the colour;
    /// - `Ns` the shininess, and the mean of `Ks` the highlight's strength (times 100)
    ///   where `illum` is 2 or more, no highlight for `illum` 0 and 1;
    /// - the mean of `Ks` is the reflection where `illum` asks for reflections (3 to 8);
    /// - `1 - d` (or `Tr`) the transparency, and `Ni` the refractive index (where above 0).
    fn look(&self, color: DVec3, base: &Material) -> (DVec3, Material) {
        let mean = |v: DVec3| (v.x + v.y + v.z) / 3.0;
        let unit = |v: f64| v.clamp(0.0, 1.0);
        let illum = self.illum.unwrap_or(2);
        let ks = self.ks.map(|k| unit(mean(k)));
        let specular = if illum < 2 {
            0
        } else {
            ks.map_or(base.specular, |k| (100.0 * k).round() as u32)
        };
        let reflects = (3..=8).contains(&illum);
        let material = Material {
            shininess: self.ns.map_or(base.shininess, |n| {
                n.clamp(0.0, MAX_SHININESS as f64).round() as u32
            }),
            specular,
            reflection: if reflects {
                ks.unwrap_or(base.reflection)
            } else {
                0.0
            },
            // Exporters write `Ni 0` for "no index"; an index must be above 0.
            refraction: self
                .ni
                .filter(|&n| n > 0.0)
                .map_or(base.refraction, |n| n.min(MAX_MAGNITUDE)),
            transparency: self.transparency.map_or(base.transparency, unit),
        };
        let color = self.kd.map_or(color, |c| c.max(DVec3::ZERO));
        (color, material)
    }
}

/// The materials of a `.mtl` file by name, in the order it defines them (a name defined
/// twice keeps its first definition). Statements other than `newmtl`, `Kd`, `Ks`, `Ns`,
/// `Ni`, `d`, `Tr` and `illum` (ambient colours, texture maps, ...) are passed over.
fn read_mtl(text: &str) -> std::result::Result<Vec<(String, MtlMaterial)>, ObjError> {
    let mut materials: Vec<(String, MtlMaterial)> = Vec::new();
    let mut current: Option<usize> = None;
    for statement in statements(text) {
        let mut words = statement.words();
        let Some((keyword, keyword_at)) = words.next() else {
            continue;
        };
        if keyword == "newmtl" {
            let name = words.map(|(w, _)| w).collect::<Vec<_>>().join(" ");
            current = match materials.iter().position(|(n, _)| *n == name) {
                Some(_) => None,
                None => {
                    materials.push((name, MtlMaterial::default()));
                    Some(materials.len() - 1)
                }
            };
            continue;
        }
        let known = ["Kd", "Ks", "Ns", "Ni", "d", "Tr", "illum"];
        if !known.contains(&keyword) {
            continue;
        }
        let numbers = mtl_numbers(&statement, keyword, words)?;
        let Some(m) = current.map(|i| &mut materials[i].1) else {
            if materials.is_empty() {
                return Err(statement.error(
                    keyword_at,
                    format!("`{keyword}` before any `newmtl`"),
                    "`newmtl NAME` before the material's properties",
                ));
            }
            continue; // a repeated name's second definition
        };
        m.set(keyword, &numbers)
            .map_err(|(found, expected)| statement.error(keyword_at, found, expected))?;
    }
    Ok(materials)
}

/// The numbers of a material property `keyword`, from its `words` after the keyword:
/// three for a colour (or one, a grey, as the format allows; `Kd spectral ...` and
/// `Kd xyz ...` are not read), one for the others.
fn mtl_numbers<'s>(
    statement: &Statement,
    keyword: &str,
    words: impl Iterator<Item = (&'s str, usize)>,
) -> std::result::Result<Vec<f64>, ObjError> {
    let mut numbers = Vec::new();
    for (word, at) in words.take(3) {
        numbers.push(obj_number(word).ok_or_else(|| {
            statement.error(
                at,
                format!("`{word}`"),
                &format!("a number after `{keyword}`"),
            )
        })?);
    }
    let wanted = if keyword == "Kd" || keyword == "Ks" {
        3
    } else {
        1
    };
    if numbers.is_empty() || (numbers.len() != wanted && !(wanted == 3 && numbers.len() == 1)) {
        return Err(statement.error(
            statement.text.len(),
            format!("{} number(s)", numbers.len()),
            &format!("`{keyword}` with {wanted} number(s)"),
        ));
    }
    Ok(numbers)
}

impl MtlMaterial {
    /// Sets property `keyword` (one `read_mtl` knows) to `numbers`; an error is what was
    /// found and what was expected.
    fn set(
        &mut self,
        keyword: &str,
        numbers: &[f64],
    ) -> std::result::Result<(), (String, &'static str)> {
        let colour = || {
            if numbers.len() == 3 {
                DVec3::new(numbers[0], numbers[1], numbers[2])
            } else {
                DVec3::splat(numbers[0])
            }
        };
        match keyword {
            "Kd" => self.kd = Some(colour()),
            "Ks" => self.ks = Some(colour()),
            "Ns" => self.ns = Some(numbers[0]),
            "Ni" => self.ni = Some(numbers[0]),
            "d" => {
                self.transparency = Some(1.0 - numbers[0]);
                self.dissolve = true;
            }
            "Tr" if !self.dissolve => self.transparency = Some(numbers[0]),
            "Tr" => {}
            _ => {
                let n = numbers[0];
                if !((0.0..=10.0).contains(&n) && n.fract() == 0.0) {
                    return Err((format!("`illum {n}`"), "an illumination model from 0 to 10"));
                }
                self.illum = Some(n as u32);
            }
        }
        Ok(())
    }
}

/// Material files an OBJ may name (`mtllib`); later ones are read past with a warning.
pub const MAX_MATERIAL_FILES: usize = 16;

/// Corners past which a concave face is refused rather than split (ear clipping takes
/// time that grows with the cube of the corners at worst).
pub const MAX_CONCAVE_CORNERS: usize = 256;

/// Newell's normal of the polygon through `corners` in order: its orientation whatever its
/// shape, twice its area long.
fn newell_normal(corners: impl Iterator<Item = DVec3> + Clone) -> DVec3 {
    let next = corners.clone().cycle().skip(1);
    corners.zip(next).fold(DVec3::ZERO, |sum, (a, b)| {
        sum + DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        )
    })
}

/// The triangles of a face, as corner numbers in the face's winding: the fan from its first
/// corner where the face is convex (every corner turns the same way and every fan triangle
/// faces the same way), else by ear clipping in the plane the face lies in most. An error
/// says why a face cannot be split: it crosses itself, or it is concave with more than
/// [`MAX_CONCAVE_CORNERS`] corners.
fn triangulate(points: &[DVec3]) -> std::result::Result<Vec<[usize; 3]>, String> {
    let n = points.len();
    if n == 3 {
        return Ok(vec![[0, 1, 2]]);
    }
    let normal = newell_normal(points.iter().copied());
    let turns = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - b).dot(normal);
    let convex = (0..n)
        .all(|i| turns(points[(i + n - 1) % n], points[i], points[(i + 1) % n]) >= 0.0)
        && (1..n - 1).all(|k| {
            (points[k] - points[0])
                .cross(points[k + 1] - points[0])
                .dot(normal)
                >= 0.0
        });
    if convex {
        return Ok((1..n - 1).map(|k| [0, k, k + 1]).collect());
    }
    if n > MAX_CONCAVE_CORNERS {
        return Err(format!(
            "a concave face of {n} corners (paprsek splits concave faces of up to \
             {MAX_CONCAVE_CORNERS})"
        ));
    }
    let flat = flatten(points, normal);
    if edges_cross(&flat) {
        return Err(format!(
            "a face of {n} corners whose edges cross: it has no single outline to split"
        ));
    }
    clip_ears(&flat)
}

/// `a`, `b`, `c` turning counter-clockwise (positive), clockwise (negative) or in a line.
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// `points` in the plane across `normal`'s largest axis, turning counter-clockwise.
fn flatten(points: &[DVec3], normal: DVec3) -> Vec<[f64; 2]> {
    let axis = normal.abs().max_position();
    let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
    if normal[axis] < 0.0 {
        std::mem::swap(&mut u, &mut v);
    }
    points.iter().map(|p| [p[u], p[v]]).collect()
}

/// Whether two edges of the outline `flat` that are not neighbours cross: ear clipping
/// needs one outline.
fn edges_cross(flat: &[[f64; 2]]) -> bool {
    let n = flat.len();
    (0..n).any(|i| {
        let (a, b) = (flat[i], flat[(i + 1) % n]);
        (i + 2..n).any(|j| {
            if (j + 1) % n == i {
                return false; // the edge before i, a neighbour
            }
            let (c, d) = (flat[j], flat[(j + 1) % n]);
            let sides = |p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]| {
                (cross(p, q, r) > 0.0 && cross(p, q, s) < 0.0)
                    || (cross(p, q, r) < 0.0 && cross(p, q, s) > 0.0)
            };
            sides(a, b, c, d) && sides(c, d, a, b)
        })
    })
}

/// The triangles of the counter-clockwise outline `flat`, cut off one ear at a time.
fn clip_ears(flat: &[[f64; 2]]) -> std::result::Result<Vec<[usize; 3]>, String> {
    let n = flat.len();
    let mut left: Vec<usize> = (0..n).collect();
    let mut triangles = Vec::with_capacity(n - 2);
    while left.len() > 3 {
        let m = left.len();
        // An ear with area first; one of three corners in a line only where there is no
        // other (its triangle has no area, and the face loses nothing by it).
        let is_ear = |i: usize, flat_allowed: bool| {
            let (a, b, c) = (left[(i + m - 1) % m], left[i], left[(i + 1) % m]);
            let (pa, pb, pc) = (flat[a], flat[b], flat[c]);
            let turn = cross(pa, pb, pc);
            if turn < 0.0 || (turn == 0.0 && !flat_allowed) {
                return false; // a reflex corner
            }
            // No other corner inside the ear or on its edges.
            left.iter().all(|&k| {
                k == a
                    || k == b
                    || k == c
                    || flat[k] == pa
                    || flat[k] == pb
                    || flat[k] == pc
                    || !(cross(pa, pb, flat[k]) >= 0.0
                        && cross(pb, pc, flat[k]) >= 0.0
                        && cross(pc, pa, flat[k]) >= 0.0)
            })
        };
        let ear = (0..m)
            .find(|&i| is_ear(i, false))
            .or_else(|| (0..m).find(|&i| is_ear(i, true)));
        let Some(i) = ear else {
            return Err(format!(
                "a face of {n} corners that folds onto itself: it has no outline to split"
            ));
        };
        triangles.push([left[(i + m - 1) % m], left[i], left[(i + 1) % m]]);
        left.remove(i);
    }
    triangles.push([left[0], left[1], left[2]]);
    Ok(triangles)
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
        let source = MeshSource::new(folder, mesh, site);
        let obj = source.read_obj(&mut read)?;
        source.warn_of_unknown_statements(&obj, warnings);
        let library = source.read_libraries(&obj, &mut read, warnings)?;
        let looks = source.looks(mesh, &obj)?;
        let made_before = scene.materials.len();
        let from_library =
            source.library_looks(mesh, &obj, &library, &looks, &mut scene.materials, warnings);
        mesh.materials = scene.materials.len() - made_before;
        source.warn_of_idle_looks(mesh, &obj, &looks, warnings);
        let before = scene.triangles.len();
        let faces = Faces {
            obj: &obj,
            looks: &looks,
            from_library: &from_library,
        };
        source.place_faces(mesh, faces, &mut scene.triangles, warnings)?;
        mesh.triangles = scene.triangles.len() - before;
    }
    Ok(())
}

/// Which of a mesh's looks (`group:` properties) each group and each material of its OBJ
/// takes.
struct Looks {
    by_group: Vec<Option<usize>>,
    by_material: Vec<Option<usize>>,
}

impl Looks {
    /// The look of `face`: its material's where one names it, else its group's.
    fn of(&self, face: &Face) -> Option<usize> {
        self.by_material[face.material].or(self.by_group[face.group])
    }
}

/// An OBJ's faces with what gives each its colour and material: a look of the mesh, else
/// a material of its material files (colour and scene material), else the mesh's own.
#[derive(Clone, Copy)]
struct Faces<'a> {
    obj: &'a Obj,
    looks: &'a Looks,
    from_library: &'a [Option<(DVec3, usize)>],
}

/// A mesh being resolved: where the scene names it and where its OBJ is, for messages.
struct MeshSource<'a> {
    site: &'a MeshSite,
    /// The OBJ as the scene names it.
    file: String,
    path: std::path::PathBuf,
    /// The OBJ's path as messages give it.
    label: String,
    /// The hint of messages about the OBJ and its material files: the scene's mesh.
    in_mesh: String,
}

impl<'a> MeshSource<'a> {
    fn new(folder: &Path, mesh: &Mesh, site: &'a MeshSite) -> Self {
        let path = folder.join(&mesh.file);
        MeshSource {
            site,
            file: mesh.file.clone(),
            label: path.display().to_string(),
            path,
            in_mesh: format!("in the mesh of {}:{}", site.scene_file, site.line),
        }
    }

    /// An error at the mesh's `file:` property in the scene.
    fn scene_error(&self, found: String, expected: String, hint: String) -> Error {
        Error::Scene(SceneError::new(Diagnostic {
            file: self.site.scene_file.clone(),
            line: self.site.line,
            column: self.site.column,
            found,
            expected,
            hint,
        }))
    }

    /// A diagnostic at `line` of `file` (the OBJ or one of its material files), hinting at
    /// the mesh.
    fn at_line(&self, file: &str, line: usize, found: String, expected: String) -> Diagnostic {
        Diagnostic {
            file: file.to_owned(),
            line,
            column: 1,
            found,
            expected,
            hint: self.in_mesh.clone(),
        }
    }

    /// The error of a mistake `e` in `file`.
    fn obj_error(&self, file: &str, e: ObjError) -> Error {
        let mut d = self.at_line(file, e.line, e.found, e.expected);
        d.column = e.column;
        Error::Scene(SceneError::new(d))
    }

    /// A warning for each statement of the OBJ that is no OBJ statement (up to
    /// UNKNOWN_STATEMENTS_NAMED of them; the last says how many there were in all).
    fn warn_of_unknown_statements(&self, obj: &Obj, warnings: &mut Vec<Diagnostic>) {
        let named = obj.unknown.len();
        for (k, (keyword, line)) in obj.unknown.iter().enumerate() {
            let more = if k + 1 == named && obj.unknown_count > named {
                format!(" ({} such statements in all)", obj.unknown_count)
            } else {
                String::new()
            };
            warnings.push(
                self.at_line(
                    &self.label,
                    *line,
                    format!("`{keyword}`, which is no OBJ statement{more}"),
                    "an OBJ statement such as `v`, `f`, `g`, `o`, `usemtl` or `vn` (this one is \
                 passed over)"
                        .into(),
                ),
            );
        }
    }

    /// The mesh's OBJ, read and parsed; one without faces is an error.
    fn read_obj(&self, read: &mut impl FnMut(&Path) -> std::io::Result<Vec<u8>>) -> Result<Obj> {
        let bytes = read(&self.path).map_err(|e| {
            self.scene_error(
                format!("`{}`, which cannot be read: {e}", self.file),
                "an OBJ file, relative to the scene's folder".into(),
                format!("looked for {}", self.label),
            )
        })?;
        let obj = read_obj(&String::from_utf8_lossy(&bytes))
            .map_err(|e| self.obj_error(&self.label, e))?;
        if obj.faces.is_empty() {
            return Err(self.scene_error(
                format!("`{}`, an OBJ without faces", self.file),
                "an OBJ file with at least one face (`f`)".into(),
                String::new(),
            ));
        }
        Ok(obj)
    }

    /// The materials of the OBJ's material files, beside it, the first definition of each
    /// name: a file that cannot be read is a warning (the faces keep the mesh's look), a
    /// mistake in one an error at its line. Each file is read once, and no more than
    /// [`MAX_MATERIAL_FILES`] of them.
    fn read_libraries(
        &self,
        obj: &Obj,
        read: &mut impl FnMut(&Path) -> std::io::Result<Vec<u8>>,
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<Vec<(String, MtlMaterial)>> {
        let obj_folder = self.path.parent().unwrap_or(Path::new(""));
        let mut library: Vec<(String, MtlMaterial)> = Vec::new();
        let mut libraries_read: Vec<&str> = Vec::new();
        for (name, line) in &obj.libraries {
            if libraries_read.contains(&name.as_str()) {
                continue;
            }
            if libraries_read.len() == MAX_MATERIAL_FILES {
                warnings.push(self.at_line(
                    &self.label,
                    *line,
                    format!("`mtllib {name}`, past {MAX_MATERIAL_FILES} material files"),
                    format!("at most {MAX_MATERIAL_FILES} material files (the rest are read past)"),
                ));
                break;
            }
            libraries_read.push(name);
            let mtl_path = obj_folder.join(name);
            let bytes = match read(&mtl_path) {
                Ok(bytes) => bytes,
                Err(e) => {
                    warnings.push(self.at_line(
                        &self.label,
                        *line,
                        format!("`mtllib {name}`, which cannot be read: {e}"),
                        "a material file beside the OBJ (its faces keep the mesh's look)".into(),
                    ));
                    continue;
                }
            };
            let materials = read_mtl(&String::from_utf8_lossy(&bytes))
                .map_err(|e| self.obj_error(&mtl_path.display().to_string(), e))?;
            for (n, m) in materials {
                if !library.iter().any(|(known, _)| *known == n) {
                    library.push((n, m));
                }
            }
        }
        Ok(library)
    }

    /// Which look each group and material of the OBJ takes. Each look names a group (`g`,
    /// `o`) or a material (`usemtl`) of the OBJ; a face takes its material's look where
    /// one names it, else its group's: exporters put `usemtl` where a surface's look
    /// changes, and some put `g` after the faces it seems to name (McGuire's Cornell box).
    /// A look that names neither is an error.
    fn looks(&self, mesh: &Mesh, obj: &Obj) -> Result<Looks> {
        let mut looks = Looks {
            by_group: vec![None; obj.groups.len()],
            by_material: vec![None; obj.materials.len()],
        };
        for (k, (look, &(line, column))) in mesh.groups.iter().zip(&self.site.groups).enumerate() {
            let group = obj.groups.iter().position(|g| *g == look.name);
            let material = obj.materials.iter().skip(1).position(|m| *m == look.name);
            if group.is_none() && material.is_none() {
                return Err(Error::Scene(SceneError::new(Diagnostic {
                    file: self.site.scene_file.clone(),
                    line,
                    column,
                    found: format!("group `{}`", look.name),
                    expected: format!(
                        "a group (`g`, `o`) or material (`usemtl`) of {}; {}; {}",
                        mesh.file,
                        listed(&obj.groups, "groups"),
                        listed(&obj.materials, "materials")
                    ),
                    hint: String::new(),
                })));
            }
            if let Some(g) = group {
                looks.by_group[g] = Some(k);
            }
            if let Some(m) = material {
                looks.by_material[m + 1] = Some(k);
            }
        }
        Ok(looks)
    }

    /// The material files' looks that faces take (where no look of the mesh comes
    /// first): one scene material each, appended to `materials` after the scene's own, in
    /// the order the OBJ first uses them; by OBJ material, its colour and scene material.
    /// Faces of a material no file defines keep the mesh's look, with a warning where the
    /// OBJ names material files at all.
    fn library_looks(
        &self,
        mesh: &Mesh,
        obj: &Obj,
        library: &[(String, MtlMaterial)],
        looks: &Looks,
        materials: &mut Vec<Material>,
        warnings: &mut Vec<Diagnostic>,
    ) -> Vec<Option<(DVec3, usize)>> {
        let mut from_library: Vec<Option<(DVec3, usize)>> = vec![None; obj.materials.len()];
        let mut undefined: Vec<usize> = Vec::new();
        for face in &obj.faces {
            let m = face.material;
            if m == 0 || looks.by_material[m].is_some() || looks.by_group[face.group].is_some() {
                continue;
            }
            if from_library[m].is_some() || undefined.contains(&m) {
                continue;
            }
            let defined = library.iter().find(|(n, _)| *n == obj.materials[m]);
            match (defined, materials.get(mesh.material)) {
                (Some((_, mtl)), Some(base)) => {
                    let (color, material) = mtl.look(mesh.color, base);
                    materials.push(material);
                    from_library[m] = Some((color, materials.len() - 1));
                }
                _ => undefined.push(m),
            }
        }
        if !obj.libraries.is_empty() {
            for &m in &undefined {
                let line = obj
                    .faces
                    .iter()
                    .find(|f| f.material == m)
                    .map_or(1, |f| f.line);
                warnings.push(self.at_line(
                    &self.label,
                    line,
                    format!(
                        "faces of material `{}`, which no material file of the OBJ defines",
                        obj.materials[m]
                    ),
                    "a `newmtl` of that name in a `mtllib` file (the faces keep the mesh's look)"
                        .into(),
                ));
            }
        }
        from_library
    }

    /// A warning for each look of the mesh that no face takes.
    fn warn_of_idle_looks(
        &self,
        mesh: &Mesh,
        obj: &Obj,
        looks: &Looks,
        warnings: &mut Vec<Diagnostic>,
    ) {
        let mut faces_per_look = vec![0usize; mesh.groups.len()];
        for face in &obj.faces {
            if let Some(k) = looks.of(face) {
                faces_per_look[k] += 1;
            }
        }
        let sites = mesh.groups.iter().zip(&self.site.groups);
        for ((look, &(line, column)), &faces) in sites.zip(&faces_per_look) {
            if faces == 0 {
                warnings.push(Diagnostic {
                    file: self.site.scene_file.clone(),
                    line,
                    column,
                    found: format!("group `{}`, which gives its look to no face", look.name),
                    expected: format!(
                        "a group or material of {} with faces of its own (a material's look \
                         comes before its group's)",
                        mesh.file
                    ),
                    hint: String::new(),
                });
            }
        }
    }

    /// The OBJ's faces placed by the mesh's transform, triangulated and appended to
    /// `triangles`: an error for a vertex placed outside the format's range or a face
    /// that does not outline itself once, a warning for triangles of zero area.
    fn place_faces(
        &self,
        mesh: &Mesh,
        faces: Faces<'_>,
        triangles: &mut Vec<Triangle>,
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<()> {
        let placed: Vec<DVec3> = faces.obj.positions.iter().map(|&p| mesh.place(p)).collect();
        if let Some(p) = placed
            .iter()
            .find(|p| !(p.abs().max_element() <= MAX_MAGNITUDE))
        {
            return Err(self.scene_error(
                format!("a vertex placed at {p}"),
                format!("a transform that keeps every vertex within {MAX_MAGNITUDE:e}"),
                String::new(),
            ));
        }
        let mut degenerate = 0usize;
        let mut first_degenerate = 0;
        let from_topology = match mesh.normals {
            Normals::Smooth => TopologyNormals::new(faces.obj, &placed, mesh.crease),
            Normals::Flat => TopologyNormals::default(),
        };
        for (f, face) in faces.obj.faces.iter().enumerate() {
            let (color, material) = match faces.looks.of(face) {
                Some(k) => (mesh.groups[k].color, mesh.groups[k].material),
                None => faces.from_library[face.material].unwrap_or((mesh.color, mesh.material)),
            };
            let corners: Vec<DVec3> = face.corners.iter().map(|&c| placed[c]).collect();
            let normals = from_topology.corner_normals(mesh, faces.obj, f);
            let cut = triangulate(&corners).map_err(|why| {
                let expected = "a face whose corners outline it once, in order".into();
                Error::Scene(SceneError::new(self.at_line(
                    &self.label,
                    face.line,
                    why,
                    expected,
                )))
            })?;
            for [a, mut b, mut c] in cut {
                if mesh.mirrors() {
                    std::mem::swap(&mut b, &mut c);
                }
                let triangle = Triangle {
                    vertices: [corners[a], corners[b], corners[c]],
                    color,
                    material,
                    normals: match (normals[a], normals[b], normals[c]) {
                        (Some(na), Some(nb), Some(nc)) => Some([na, nb, nc]),
                        _ => None,
                    },
                };
                if triangle.is_degenerate() {
                    if degenerate == 0 {
                        first_degenerate = face.line;
                    }
                    degenerate += 1;
                }
                triangles.push(triangle);
            }
        }
        if degenerate > 0 {
            warnings.push(self.at_line(
                &self.label,
                first_degenerate,
                format!("{degenerate} face triangle(s) of zero area, never hit"),
                "faces that span a triangle".into(),
            ));
        }
        Ok(())
    }
}

/// Vertex normals from a mesh's own faces, for the corners of a smooth mesh whose OBJ gives
/// none: each face's placed normal (Newell's, whose length is twice its area), and the faces
/// around each vertex.
#[derive(Default)]
struct TopologyNormals {
    /// Newell's normal of each face, placed.
    faces: Vec<DVec3>,
    /// The faces at each vertex.
    around: Vec<Vec<u32>>,
    /// The cosine of the crease angle.
    crease_cosine: f64,
}

impl TopologyNormals {
    fn new(obj: &Obj, placed: &[DVec3], crease_degrees: f64) -> TopologyNormals {
        let mut around = vec![Vec::new(); placed.len()];
        let faces = obj
            .faces
            .iter()
            .enumerate()
            .map(|(f, face)| {
                for &c in &face.corners {
                    around[c].push(f as u32);
                }
                newell_normal(face.corners.iter().map(|&c| placed[c]))
            })
            .collect();
        TopologyNormals {
            faces,
            around,
            crease_cosine: crease_degrees.to_radians().cos(),
        }
    }

    /// Each corner's placed unit normal of face `f` where `mesh` is smooth: the OBJ's,
    /// else the one its neighbouring faces give; all `None` where it is flat.
    fn corner_normals(&self, mesh: &Mesh, obj: &Obj, f: usize) -> Vec<Option<DVec3>> {
        obj.faces[f]
            .normals
            .iter()
            .enumerate()
            .map(|(k, n)| match mesh.normals {
                Normals::Smooth => n
                    .and_then(|n| mesh.place_normal(obj.normals[n]))
                    .or_else(|| self.at(obj, f, k)),
                Normals::Flat => None,
            })
            .collect()
    }

    /// The normal of corner `k` of face `f`: the faces at its vertex that meet face `f` at
    /// less than the crease angle (face `f` among them), weighted by their areas; `None`
    /// for a face of no direction, or where the mesh is flat.
    fn at(&self, obj: &Obj, f: usize, k: usize) -> Option<DVec3> {
        let own = self.faces.get(f)?.normalize_or_zero();
        if own == DVec3::ZERO {
            return None;
        }
        let vertex = obj.faces[f].corners[k];
        let sum = self.around[vertex]
            .iter()
            .map(|&g| self.faces[g as usize])
            .filter(|n| n.normalize_or_zero().dot(own) >= self.crease_cosine)
            .fold(DVec3::ZERO, |sum, n| sum + n);
        let unit = sum.normalize_or_zero();
        (unit != DVec3::ZERO && unit.is_finite()).then_some(unit)
    }
}

/// The non-empty names of `names` for a message: "its groups: `a`, `b`", or "it has no
/// groups".
fn listed(names: &[String], what: &str) -> String {
    let named: Vec<String> = names
        .iter()
        .filter(|g| !g.is_empty())
        .map(|g| format!("`{g}`"))
        .collect();
    if named.is_empty() {
        format!("it has no {what}")
    } else {
        format!("its {what}: {}", named.join(", "))
    }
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
    fn statements_that_are_no_obj_statement_are_kept_for_a_warning() {
        let text = "v 0 0 0\nvx 1 2\nv 1 0 0\nvn 0 0 1\nv 0 1 0\nvx 3 4\nf 1 2 3\nfoo\ns off\n";
        let obj = read_obj(text).unwrap();
        assert_eq!(obj.faces.len(), 1);
        // Each keyword once, at its first line; `vn` and `s` are OBJ statements.
        assert_eq!(obj.unknown, [("vx".to_owned(), 2), ("foo".to_owned(), 8)]);
        assert_eq!(obj.unknown_count, 3);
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
    fn a_byte_order_mark_cr_line_ends_and_continuations_are_read_as_the_format_says() {
        // A BOM before the first vertex is not part of it: three vertices, not two.
        let obj = read_obj("\u{feff}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(
            (obj.positions.len(), obj.faces[0].corners.clone()),
            (3, vec![0, 1, 2])
        );
        // Old-Mac line ends, and a mix of all three.
        let obj = read_obj("v 0 0 0\rv 1 0 0\r\nv 0 1 0\nf 1 2 3\r").unwrap();
        assert_eq!((obj.positions.len(), obj.faces.len()), (3, 1));
        assert_eq!(obj.faces[0].line, 4);
        // A line that ends in `\` goes on in the next; a mistake after the join is placed
        // on the line it is on.
        let obj = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 \\\n  2 3\n").unwrap();
        assert_eq!(obj.faces[0].corners, vec![0, 1, 2]);
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 \\\n  2 9\n")
            .err()
            .unwrap();
        assert_eq!((e.line, e.column), (5, 5), "{e:?}");
        let e = read_obj("v 0 0 \\\r\n nan\n").err().unwrap();
        assert_eq!((e.line, e.column), (2, 2), "{e:?}");
    }

    #[test]
    fn a_face_before_its_vertices_says_so() {
        let e = read_obj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n")
            .err()
            .unwrap();
        assert!(e.expected.contains("none comes before this one"), "{e:?}");
        let e = read_obj("v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n")
            .err()
            .unwrap();
        assert!(
            e.expected
                .contains("vertex 2 is defined only below this face"),
            "{e:?}"
        );
        assert_eq!((e.line, e.column), (2, 5));
    }

    /// Twice the area of the triangles, in the plane z = 0.
    fn doubled_area(points: &[DVec3], triangles: &[[usize; 3]]) -> f64 {
        triangles
            .iter()
            .map(|&[a, b, c]| (points[b] - points[a]).cross(points[c] - points[a]).z)
            .sum()
    }

    #[test]
    fn a_concave_face_is_split_by_its_ears_and_a_convex_one_fanned() {
        // An L-shaped hexagon of area 3, listed from a corner beside the reflex corner
        // (1, 1): its fan would cover the missing square [1, 2] x [1, 2].
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let l = [
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
            p(0.0, 0.0),
            p(2.0, 0.0),
        ];
        let triangles = triangulate(&l).unwrap();
        assert_eq!(triangles.len(), 4);
        assert_eq!(doubled_area(&l, &triangles), 6.0, "{triangles:?}");
        // Every triangle keeps the face's winding, and none covers the missing square.
        for &[a, b, c] in &triangles {
            assert!((l[b] - l[a]).cross(l[c] - l[a]).z > 0.0, "{a} {b} {c}");
            let centre = (l[a] + l[b] + l[c]) / 3.0;
            assert!(!(centre.x > 1.0 && centre.y > 1.0), "{centre}");
        }
        // Wound the other way, the same shape.
        let mut reversed = l;
        reversed.reverse();
        assert_eq!(
            doubled_area(&reversed, &triangulate(&reversed).unwrap()),
            -6.0
        );
        // A convex face keeps the fan from its first corner.
        let square = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
        assert_eq!(triangulate(&square).unwrap(), vec![[0, 1, 2], [0, 2, 3]]);
        // A face whose edges cross (a bow tie) cannot be split and says so.
        let bow = [
            p(0.0, 0.0),
            p(1.0, 1.0),
            p(1.0, 0.0),
            p(0.0, 1.0),
            p(0.5, 2.0),
        ];
        assert!(triangulate(&bow).unwrap_err().contains("cross"));
        // A concave face past the limit is refused, not split slowly.
        let mut comb: Vec<DVec3> = (0..MAX_CONCAVE_CORNERS)
            .map(|i| p(i as f64, if i % 2 == 0 { 0.0 } else { 1.0 }))
            .collect();
        comb.push(p(MAX_CONCAVE_CORNERS as f64, -5.0));
        comb.push(p(0.0, -5.0));
        assert!(triangulate(&comb).unwrap_err().contains("up to 256"));
    }

    #[test]
    fn an_mtl_files_materials_map_onto_the_model_as_documented() {
        let text = "# exported\nnewmtl mirror\nKd 0.2 0.3 0.4\nKs 0.9 0.9 0.6\nNs 250\n\
                    illum 3\n\nnewmtl glass\nKd 1 1 1\nKs 0.1\nNi 1.45\nd 0.25\nillum 7\n\
                    newmtl matte\nKd 0.5\nillum 1\nTr 0.2\nnewmtl mirror\nKd 1 0 0\n\
                    newmtl plain\nNi 0\n";
        let m = read_mtl(text).unwrap();
        let names: Vec<&str> = m.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["mirror", "glass", "matte", "plain"],
            "a name twice keeps the first"
        );
        let base = Material {
            shininess: 7,
            specular: 11,
            reflection: 0.05,
            refraction: 1.0,
            transparency: 0.0,
        };
        let grey = DVec3::splat(0.6);
        let look = |i: usize| m[i].1.look(grey, &base);
        // illum 3: Kd, Ns, the highlight and the reflection from the mean of Ks.
        let (color, mirror) = look(0);
        assert_eq!(color, DVec3::new(0.2, 0.3, 0.4));
        assert_eq!((mirror.shininess, mirror.specular), (250, 80));
        assert!((mirror.reflection - 0.8).abs() < 1e-12);
        assert_eq!((mirror.refraction, mirror.transparency), (1.0, 0.0));
        // illum 7: glass, 1 - d transparent, Ni its index; Ks alone as a grey.
        let (_, glass) = look(1);
        assert_eq!((glass.refraction, glass.transparency), (1.45, 0.75));
        assert!((glass.reflection - 0.1).abs() < 1e-12 && glass.specular == 10);
        // illum 1: no highlight and no reflection; Tr is the transparency; Kd one number.
        let (color, matte) = look(2);
        assert_eq!(color, DVec3::splat(0.5));
        assert_eq!(
            (matte.specular, matte.reflection, matte.transparency),
            (0, 0.0, 0.2)
        );
        assert_eq!(matte.shininess, 7, "Ns absent: the mesh's");
        // What the file does not say is the mesh's; `Ni 0` means no index.
        let (color, plain) = look(3);
        assert_eq!(
            (color, plain),
            (
                grey,
                Material {
                    reflection: 0.0,
                    ..base
                }
            )
        );
        // Mistakes name their line and column.
        let e = read_mtl("newmtl a\nKd 1 x 1\n").unwrap_err();
        assert_eq!((e.line, e.column, e.found.as_str()), (2, 6, "`x`"));
        let e = read_mtl("Kd 1 1 1\n").unwrap_err();
        assert!(e.found.contains("before any `newmtl`"), "{e:?}");
        let e = read_mtl("newmtl a\nillum 2.5\n").unwrap_err();
        assert!(e.expected.contains("from 0 to 10"), "{e:?}");
        let e = read_mtl("newmtl a\nKs 1 1\n").unwrap_err();
        assert!(e.expected.contains("3 number"), "{e:?}");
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
            materials: 0,
            normals: Normals::Flat,
            crease: DEFAULT_CREASE_DEGREES,
        };
        let p = mesh.place(DVec3::X);
        assert!((p - DVec3::new(0.0, 2.0, 5.0)).length() < 1e-12, "{p}");
    }
}
