//! The thesis scene format, version 1.0 (docs/scene-format.md): lenient about spaces and
//! blank lines, strict about structure. Every error names file, line and column, what was
//! found and what was expected. Nothing is allocated from a header count: counts are only
//! compared with what the file really defines, after the whole file has been read.

use std::path::Path;

use glam::DVec3;

use super::mesh::{resolve_meshes, GroupLook, Mesh, MeshSite, Normals, DEFAULT_CREASE_DEGREES};
use super::model::{Camera, Light, Material, Scene, Screen, Sphere, Triangle};
use super::settings::{MAX_DEPTH, MAX_PIXELS, MAX_SIDE};
use crate::diagnostic::{Diagnostic, SceneError, MAX_SCENE_ERRORS};
use crate::{Error, Result};

/// Largest magnitude accepted for any number: keeps every product the tracers form finite.
pub const MAX_MAGNITUDE: f64 = 1e30;
/// Largest accepted Phong exponent.
pub const MAX_SHININESS: u64 = 100_000;
/// How far from perpendicular (in cosine) the camera's vectors may be.
pub const CAMERA_COSINE_TOLERANCE: f64 = 1e-3;

/// A parsed scene and the warnings found on the way (each also a file:line:column).
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    pub scene: Scene,
    pub warnings: Vec<Diagnostic>,
    /// Where each of the scene's meshes stands in the file, for messages about its OBJ.
    pub mesh_sites: Vec<MeshSite>,
}

/// Reads and parses a scene file; the file name in diagnostics is `path` as given.
pub fn parse_file(path: &Path) -> Result<Parsed> {
    parse_file_shaded(path, None)
}

/// As [`parse_file`], every mesh shaded as `normals` says where it is given, whatever its
/// block says (`--normals`): the modes are set before the OBJ files are read.
pub fn parse_file_shaded(path: &Path, normals: Option<Normals>) -> Result<Parsed> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_file_bytes_shaded(path, &bytes, normals)
}

impl Parsed {
    /// Sets every mesh's shading to `normals` where it is given, before its OBJ is read.
    pub fn shade_meshes(&mut self, normals: Option<Normals>) {
        if let Some(normals) = normals {
            for mesh in &mut self.scene.meshes {
                mesh.normals = normals;
            }
        }
    }
}

/// As [`parse_file`], for the file's contents already read (by a caller that keeps them,
/// such as the view, which compares them with the next save's).
pub fn parse_file_bytes(path: &Path, bytes: &[u8]) -> Result<Parsed> {
    parse_file_bytes_shaded(path, bytes, None)
}

fn parse_file_bytes_shaded(path: &Path, bytes: &[u8], normals: Option<Normals>) -> Result<Parsed> {
    let mut parsed = parse_bytes(bytes, &path.display().to_string())?;
    parsed.shade_meshes(normals);
    let folder = path.parent().unwrap_or(Path::new(""));
    resolve_meshes(&mut parsed, folder)?;
    Ok(parsed)
}

/// As [`parse_str`], for bytes that may not be UTF-8: the first byte that is not is an
/// error at its line and column. The meshes' OBJ files are not read.
pub fn parse_bytes(bytes: &[u8], file: &str) -> Result<Parsed, SceneError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let text = String::from_utf8_lossy(valid);
        let line = text.matches('\n').count() + 1;
        let column = text.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        SceneError::new(Diagnostic {
            file: file.to_owned(),
            line,
            column,
            found: "a byte that is not UTF-8".into(),
            expected: "text encoded as UTF-8".into(),
            hint: String::new(),
        })
    })?;
    parse_str(text, file)
}

/// Parses scene text; `file` names it in diagnostics. The meshes' OBJ files are not read
/// (their `triangles` are 0): [`resolve_meshes`] does that, as [`parse_file`] does.
pub fn parse_str(text: &str, file: &str) -> Result<Parsed, SceneError> {
    // A byte-order mark, which some editors write before UTF-8 text, is not part of the
    // first line: columns count from the first visible character.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    Parser::new(text, file).parse()
}

/// A position in the file: 1-based line and character column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pos {
    line: usize,
    column: usize,
}

/// One line of the file, without its line ending.
#[derive(Debug, Clone, Copy)]
struct Line<'a> {
    number: usize,
    text: &'a str,
}

impl<'a> Line<'a> {
    /// Position of byte offset `at` in this line.
    fn pos(&self, at: usize) -> Pos {
        Pos {
            line: self.number,
            column: self.text[..at].chars().count() + 1,
        }
    }

    /// Position of the first non-blank character.
    fn start(&self) -> Pos {
        self.pos(self.text.len() - self.text.trim_start().len())
    }

    fn shown(&self) -> String {
        quote(self.text.trim())
    }
}

/// Quotes a piece of the file for a message, shortened if long.
fn quote(text: &str) -> String {
    const MAX: usize = 48;
    if text.chars().count() > MAX {
        let head: String = text.chars().take(MAX).collect();
        format!("`{head}...`")
    } else {
        format!("`{text}`")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BlockKind {
    Light,
    Sphere,
    Triangle,
    Material,
    Screen,
    Camera,
    Mesh,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ValueKind {
    /// The rest of the line, e.g. a file name.
    Text,
    /// `name; r, g, b; material`
    Group,
    /// `x, y, z`
    Vector,
    /// `x, y, z; x, y, z; x, y, z`
    Vertices,
    /// `x`
    Number,
    /// `i`
    Integer,
}

const ALL_BLOCKS: [BlockKind; 7] = [
    BlockKind::Light,
    BlockKind::Sphere,
    BlockKind::Triangle,
    BlockKind::Material,
    BlockKind::Screen,
    BlockKind::Camera,
    BlockKind::Mesh,
];

impl BlockKind {
    fn name(self) -> &'static str {
        match self {
            BlockKind::Light => "Light",
            BlockKind::Sphere => "Sphere",
            BlockKind::Triangle => "Triangle",
            BlockKind::Material => "Material",
            BlockKind::Screen => "Screen",
            BlockKind::Camera => "Camera",
            BlockKind::Mesh => "Mesh",
        }
    }

    fn noun(self) -> &'static str {
        match self {
            BlockKind::Light => "light",
            BlockKind::Sphere => "sphere",
            BlockKind::Triangle => "triangle",
            BlockKind::Material => "material",
            BlockKind::Screen => "screen",
            BlockKind::Camera => "camera",
            BlockKind::Mesh => "mesh",
        }
    }

    fn from_tag(tag: &str) -> Option<BlockKind> {
        ALL_BLOCKS.into_iter().find(|k| k.name() == tag)
    }

    /// Camera and Screen describe the one view; the others list items separated by `<next>`.
    fn is_list(self) -> bool {
        !matches!(self, BlockKind::Camera | BlockKind::Screen)
    }

    /// The block's properties, all of them required, in the order the writer uses.
    fn properties(self) -> &'static [(&'static str, ValueKind)] {
        use ValueKind::*;
        match self {
            BlockKind::Light => &[("position", Vector), ("color", Vector)],
            BlockKind::Sphere => &[
                ("position", Vector),
                ("radius", Number),
                ("color", Vector),
                ("material", Integer),
            ],
            BlockKind::Triangle => &[
                ("vertices", Vertices),
                ("color", Vector),
                ("material", Integer),
            ],
            BlockKind::Material => &[
                ("shininess", Integer),
                ("specular", Integer),
                ("reflection", Number),
                ("refraction", Number),
                ("transparency", Number),
            ],
            BlockKind::Screen => &[("width", Integer), ("height", Integer), ("depth", Integer)],
            BlockKind::Camera => &[
                ("position", Vector),
                ("direction", Vector),
                ("up direction", Vector),
                ("right direction", Vector),
                ("zoom", Number),
                ("look at", Vector),
                ("up", Vector),
                ("field of view", Number),
            ],
            BlockKind::Mesh => &[
                ("file", Text),
                ("scale", Vector),
                ("rotation", Vector),
                ("translation", Vector),
                ("color", Vector),
                ("material", Integer),
                ("group", Group),
                ("normals", Text),
                ("crease", Number),
            ],
        }
    }

    /// Properties an item may give more than once.
    fn repeatable(self, name: &str) -> bool {
        self == BlockKind::Mesh && name == "group"
    }

    /// The properties an item of this kind must have, given the ones it has: a camera is
    /// either in the thesis's form or in the look-at form (docs/scene-format.md).
    fn required(self, props: &[Prop]) -> Vec<&'static str> {
        match self {
            BlockKind::Camera if camera_form(props) == CameraForm::LookAt => LOOK_AT_FORM.to_vec(),
            BlockKind::Camera => THESIS_CAMERA_FORM.to_vec(),
            BlockKind::Mesh => MESH_REQUIRED.to_vec(),
            _ => self.properties().iter().map(|(name, _)| *name).collect(),
        }
    }

    fn property_list(self) -> String {
        self.properties()
            .iter()
            .map(|(name, _)| format!("`{name}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The thesis's camera: vectors and a zoom in pixels.
const THESIS_CAMERA_FORM: [&str; 5] = [
    "position",
    "direction",
    "up direction",
    "right direction",
    "zoom",
];
/// What a mesh must give; its transform defaults to none, and its groups to the mesh's look.
const MESH_REQUIRED: [&str; 3] = ["file", "color", "material"];

/// The optional look-at camera: a point to look at, an approximate up and a horizontal
/// field of view in degrees.
const LOOK_AT_FORM: [&str; 4] = ["position", "look at", "up", "field of view"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CameraForm {
    Thesis,
    LookAt,
}

/// Which form a camera's properties are in: look-at as soon as one of its own names is.
fn camera_form(props: &[Prop]) -> CameraForm {
    if props.iter().any(|p| LOOK_AT_FORM[1..].contains(&p.name)) {
        CameraForm::LookAt
    } else {
        CameraForm::Thesis
    }
}

fn block_list() -> String {
    ALL_BLOCKS
        .iter()
        .map(|k| format!("<{}>", k.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A parsed property value with the position of each number in it.
#[derive(Debug, Clone)]
struct Prop {
    name: &'static str,
    numbers: Vec<f64>,
    /// Whole-number properties keep their exact value.
    integer: u64,
    /// A text value (a file name, a group's name).
    text: String,
    positions: Vec<Pos>,
    /// Position of the value as a whole.
    at: Pos,
}

impl Prop {
    fn vector(&self) -> DVec3 {
        DVec3::new(self.numbers[0], self.numbers[1], self.numbers[2])
    }
}

/// The properties of one item (one object, light, material, camera or screen).
struct Item {
    kind: BlockKind,
    start: Pos,
    props: Vec<Prop>,
}

impl Item {
    fn get(&self, name: &str) -> &Prop {
        // Presence of every property was checked when the item was closed.
        self.props
            .iter()
            .find(|p| p.name == name)
            .expect("required property checked at close")
    }
}

/// A material reference, checked once all materials are known.
struct MaterialRef {
    number: u64,
    at: Pos,
}

/// A header count and where it stands.
struct Count {
    value: u64,
    at: Pos,
}

/// A camera as the file gives it: the look-at form needs the Screen's width for its zoom,
/// and the Screen block may come later.
enum CameraSpec {
    Thesis(Camera),
    LookAt {
        position: DVec3,
        target: DVec3,
        up: DVec3,
        degrees: f64,
    },
}

/// A block of which the file may have only one, and where it started.
struct Single<T> {
    value: T,
    start: Pos,
}

#[derive(Default)]
struct Contents {
    camera: Option<Single<CameraSpec>>,
    screen: Option<Single<Screen>>,
    lights: Vec<Light>,
    spheres: Vec<(Sphere, MaterialRef)>,
    triangles: Vec<(Triangle, MaterialRef)>,
    materials: Vec<Material>,
    /// Each mesh with its material references (the mesh's, then its groups') and site.
    meshes: Vec<(Mesh, Vec<MaterialRef>, MeshSite)>,
}

struct Parser<'a> {
    file: &'a str,
    lines: Vec<Line<'a>>,
    next: usize,
    /// Where the file ends, for "found end of file" errors.
    end: Pos,
    warnings: Vec<Diagnostic>,
    /// The mistakes found so far: the parser reads on past one, so that a run names them
    /// all (up to MAX_SCENE_ERRORS).
    errors: Vec<Diagnostic>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, file: &'a str) -> Self {
        let lines: Vec<Line<'a>> = text
            .split('\n')
            .enumerate()
            .map(|(i, raw)| Line {
                number: i + 1,
                text: raw.strip_suffix('\r').unwrap_or(raw),
            })
            .collect();
        let last = lines.last().copied().unwrap_or(Line {
            number: 1,
            text: "",
        });
        let end = last.pos(last.text.len());
        Parser {
            file,
            lines,
            next: 0,
            end,
            warnings: Vec::new(),
            errors: Vec::new(),
        }
    }

    /// Keeps mistake `e` and reads on.
    fn record(&mut self, e: SceneError) {
        self.errors.extend(e.all().cloned());
    }

    /// After a mistake inside a block: the lines up to and with the block's `<end>`, from
    /// where reading can go on. A mistake mends nothing, so the picture of a file with one
    /// is never made, and what follows is read only for more mistakes.
    fn skip_past_end(&mut self) {
        while let Some(line) = self.next_line() {
            if tag(line.text) == Some("end") {
                return;
            }
        }
    }

    fn diagnostic(
        &self,
        at: Pos,
        found: impl Into<String>,
        expected: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic {
            file: self.file.to_owned(),
            line: at.line,
            column: at.column,
            found: found.into(),
            expected: expected.into(),
            hint: String::new(),
        }
    }

    /// An error with a suggestion for the fix (nothing when `hint` is empty).
    fn hinted(
        &self,
        at: Pos,
        found: impl Into<String>,
        expected: impl Into<String>,
        hint: String,
    ) -> SceneError {
        let mut diagnostic = self.diagnostic(at, found, expected);
        diagnostic.hint = hint;
        SceneError::new(diagnostic)
    }

    fn error(&self, at: Pos, found: impl Into<String>, expected: impl Into<String>) -> SceneError {
        SceneError::new(self.diagnostic(at, found, expected))
    }

    fn warn(&mut self, at: Pos, found: impl Into<String>, expected: impl Into<String>) {
        let warning = self.diagnostic(at, found, expected);
        self.warnings.push(warning);
    }

    /// The next line that is neither blank nor a `#` comment, without a trailing
    /// `# comment` (no value of the format holds a `#`).
    fn next_line(&mut self) -> Option<Line<'a>> {
        while let Some(mut line) = self.lines.get(self.next).copied() {
            self.next += 1;
            if let Some(hash) = line.text.find('#') {
                line.text = &line.text[..hash];
            }
            if !line.text.trim().is_empty() {
                return Some(line);
            }
        }
        None
    }

    fn parse(mut self) -> Result<Parsed, SceneError> {
        self.version()?;
        let lights = self.count("lights")?;
        let objects = self.count("objects")?;
        let materials = self.count("materials")?;
        let mut contents = Contents::default();
        while let Some(line) = self.next_line() {
            if self.errors.len() >= MAX_SCENE_ERRORS {
                break;
            }
            let kind = match self.block_kind(line) {
                Ok(kind) => kind,
                Err(e) => {
                    // A line that opens no block: the next line may.
                    self.record(e);
                    continue;
                }
            };
            if let Err(e) = self.block(kind, line, &mut contents) {
                self.record(e);
                self.skip_past_end();
            }
        }
        if let Some((first, more)) = self.errors.split_first() {
            // The counts and the assembly would only echo what is missing.
            let mut more = more.to_vec();
            more.truncate(MAX_SCENE_ERRORS - 1);
            return Err(SceneError(Box::new(first.clone()), more));
        }
        self.check_count(&lights, contents.lights.len(), "lights", "lights")?;
        self.check_count(
            &objects,
            contents.spheres.len() + contents.triangles.len(),
            "objects",
            "objects (spheres and triangles)",
        )?;
        self.check_count(
            &materials,
            contents.materials.len(),
            "materials",
            "materials",
        )?;
        let (scene, mesh_sites) = self.assemble(contents)?;
        Ok(Parsed {
            scene,
            warnings: self.warnings,
            mesh_sites,
        })
    }

    /// Finds `words` at the start of `line`, separated by any spaces; returns the byte
    /// offset just after the last word.
    fn words(line: &str, words: &[&str]) -> Option<usize> {
        let mut at = 0;
        for word in words {
            let rest = &line[at..];
            let skipped = rest.len() - rest.trim_start().len();
            let rest = &rest[skipped..];
            if !rest.starts_with(word) {
                return None;
            }
            at += skipped + word.len();
            let follows = line[at..].chars().next();
            if follows.is_some_and(|c| !c.is_whitespace() && c != ':') {
                return None;
            }
        }
        Some(at)
    }

    fn header_line(
        &mut self,
        words: &[&str],
        shape: &str,
    ) -> Result<(Line<'a>, usize), SceneError> {
        let expected = format!("the header line `{shape}`");
        let Some(line) = self.next_line() else {
            return Err(self.error(self.end, "end of file", expected));
        };
        match Self::words(line.text, words) {
            Some(at) => Ok((line, at)),
            None => Err(self.error(line.start(), line.shown(), expected)),
        }
    }

    fn version(&mut self) -> Result<(), SceneError> {
        let (line, at) =
            self.header_line(&["scene", "file", "version"], "scene file version 1.0")?;
        let (token, token_at) = trimmed(line.text, at, line.text.len());
        let pos = line.pos(token_at);
        match token.parse::<f64>() {
            Ok(1.0) => Ok(()),
            Ok(_) => Err(self.error(pos, format!("version {token}"), "version 1.0")),
            Err(_) => Err(self.error(pos, found_token(token), "a version number (1.0)")),
        }
    }

    fn count(&mut self, what: &str) -> Result<Count, SceneError> {
        let shape = format!("Number of {what}: <count>");
        let (line, at) = self.header_line(&["Number", "of", what], &shape)?;
        let rest = &line.text[at..];
        let colon = rest.len() - rest.trim_start().len();
        if !rest[colon..].starts_with(':') {
            return Err(self.error(line.pos(at + colon), found_rest(&rest[colon..]), "`:`"));
        }
        let value_at = at + colon + 1;
        let (token, token_at) = trimmed(line.text, value_at, line.text.len());
        let pos = line.pos(token_at);
        let value = self.integer(token, pos, &format!("a whole number of {what}"))?;
        Ok(Count { value, at: pos })
    }

    fn check_count(
        &self,
        count: &Count,
        defined: usize,
        what: &str,
        defined_what: &str,
    ) -> Result<(), SceneError> {
        if count.value == defined as u64 {
            return Ok(());
        }
        Err(self.error(
            count.at,
            format!("{defined} {defined_what} defined in the file"),
            format!("{} {what}, as the header says", count.value),
        ))
    }

    /// The block of `kind` that `open` starts, read to its `<end>`. A mistake in a
    /// property is kept (`record`) and the block read on, so that its other properties'
    /// mistakes are found too; the item is then not kept. A mistake in the block's shape
    /// (a tag out of place, no `<end>`) is returned.
    fn block(
        &mut self,
        kind: BlockKind,
        open: Line<'a>,
        contents: &mut Contents,
    ) -> Result<(), SceneError> {
        let start = open.start();
        self.check_single(kind, start, contents)?;
        let mut item = Item {
            kind,
            start,
            props: Vec::new(),
        };
        let mut broken = false;
        loop {
            let Some(line) = self.next_line() else {
                return Err(self.error(
                    self.end,
                    "end of file",
                    format!(
                        "<end> closing the <{}> block opened at line {}",
                        kind.name(),
                        start.line
                    ),
                ));
            };
            match tag(line.text) {
                Some("end") => {
                    // Past the <end>: a mistake of the item's is kept, not returned.
                    self.close_unless_broken(item, broken, line.start(), "<end>", contents);
                    return Ok(());
                }
                Some("next") if kind.is_list() => {
                    self.close_unless_broken(item, broken, line.start(), "<next>", contents);
                    broken = false;
                    item = Item {
                        kind,
                        start: line.start(),
                        props: Vec::new(),
                    };
                }
                Some("next") => {
                    return Err(self.error(
                        line.start(),
                        "<next>",
                        format!("<end>: a scene has one {}", kind.noun()),
                    ))
                }
                Some(other) => return Err(self.tag_out_of_place(kind, start, line, other)),
                None => {
                    let added = self
                        .property(line, kind)
                        .and_then(|prop| self.add_property(&mut item, prop, line.start()));
                    if let Err(e) = added {
                        self.record(e);
                        broken = true;
                    }
                }
            }
        }
    }

    /// Closes `item` (see `close`) unless a mistake in it was found already; a mistake
    /// found now is kept, and reading goes on.
    fn close_unless_broken(
        &mut self,
        item: Item,
        broken: bool,
        at: Pos,
        closer: &str,
        contents: &mut Contents,
    ) {
        if broken {
            return;
        }
        if let Err(e) = self.close(item, at, closer, contents) {
            self.record(e);
        }
    }

    /// The mistake of tag `<other>` on `line`, inside the block of `kind` opened at
    /// `start`, where only `<next>` (in a list) or `<end>` may stand.
    fn tag_out_of_place(
        &self,
        kind: BlockKind,
        start: Pos,
        line: Line<'a>,
        other: &str,
    ) -> SceneError {
        let closers = if kind.is_list() {
            &["next", "end"][..]
        } else {
            &["end"][..]
        };
        self.hinted(
            line.start(),
            format!("<{other}>"),
            format!(
                "<next> or <end> closing the <{}> block opened at line {}",
                kind.name(),
                start.line,
            ),
            did_you_mean(other, closers.iter().copied(), |n| format!("<{n}>")),
        )
    }

    /// The kind of block the tag on `open` starts.
    fn block_kind(&self, open: Line<'a>) -> Result<BlockKind, SceneError> {
        let start = open.start();
        match tag(open.text) {
            Some(name) => BlockKind::from_tag(name).ok_or_else(|| {
                let names = ALL_BLOCKS.iter().map(|k| k.name());
                self.hinted(
                    start,
                    format!("<{name}>"),
                    format!("a block start: one of {}", block_list()),
                    did_you_mean(name, names, |n| format!("<{n}>")),
                )
            }),
            None => Err(self.error(
                start,
                open.shown(),
                format!("a block start: one of {}", block_list()),
            )),
        }
    }

    /// Adds `prop` (read at `at`) to `item`, unless the item has it already and its kind
    /// does not take it more than once.
    fn add_property(&self, item: &mut Item, prop: Prop, at: Pos) -> Result<(), SceneError> {
        let kind = item.kind;
        let again = item
            .props
            .iter()
            .find(|p| p.name == prop.name && !kind.repeatable(p.name));
        if let Some(first) = again {
            return Err(self.error(
                at,
                format!(
                    "`{}` a second time (first at line {})",
                    prop.name, first.at.line
                ),
                format!("each property once per {}", kind.noun()),
            ));
        }
        item.props.push(prop);
        Ok(())
    }

    fn check_single(
        &self,
        kind: BlockKind,
        start: Pos,
        contents: &Contents,
    ) -> Result<(), SceneError> {
        let first = match kind {
            BlockKind::Camera => contents.camera.as_ref().map(|c| c.start),
            BlockKind::Screen => contents.screen.as_ref().map(|s| s.start),
            _ => None,
        };
        match first {
            Some(first) => Err(self.error(
                start,
                format!("a second <{}> block", kind.name()),
                format!(
                    "one <{}> block (the first starts at line {})",
                    kind.name(),
                    first.line
                ),
            )),
            None => Ok(()),
        }
    }

    /// A `name: value` line inside a block of `kind`.
    fn property(&mut self, line: Line<'a>, kind: BlockKind) -> Result<Prop, SceneError> {
        let start = line.start();
        let Some(colon) = line.text.find(':') else {
            return Err(self.error(
                start,
                line.shown(),
                format!(
                    "a property line `name: value` ({}), <next> or <end>",
                    kind.property_list()
                ),
            ));
        };
        let name = line.text[..colon]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        let (name, value_kind) = self.property_kind(&name, kind, start)?;
        let value_start = colon + 1;
        let whole = trimmed(line.text, value_start, line.text.len());
        let at = line.pos(whole.1);
        if whole.0.is_empty() {
            return Err(self.error(at, "nothing", format!("a value for `{name}`")));
        }
        let mut prop = Prop {
            name,
            numbers: Vec::new(),
            integer: 0,
            text: String::new(),
            positions: Vec::new(),
            at,
        };
        match value_kind {
            ValueKind::Text => prop.text = whole.0.to_owned(),
            ValueKind::Group => self.group(line, value_start, &mut prop)?,
            ValueKind::Number => {
                let (token, token_at) = whole;
                prop.numbers.push(self.number(token, line.pos(token_at))?);
                prop.positions.push(line.pos(token_at));
            }
            ValueKind::Integer => {
                let (token, token_at) = whole;
                prop.integer = self.integer(token, line.pos(token_at), "a whole number")?;
                prop.positions.push(line.pos(token_at));
            }
            ValueKind::Vector => self.vector(line, value_start, line.text.len(), &mut prop)?,
            ValueKind::Vertices => {
                let parts = split(line.text, value_start, line.text.len(), ';');
                if parts.len() != 3 {
                    return Err(self.error(
                        at,
                        format!("{} group(s) separated by `;`", parts.len()),
                        "3 vertices `x, y, z; x, y, z; x, y, z`",
                    ));
                }
                for (from, to) in parts {
                    self.vector(line, from, to, &mut prop)?;
                }
            }
        }
        Ok(prop)
    }

    /// The property called `name` of a block of `kind`, with the kind of its value; an
    /// error at `start` names the block it belongs in, or the nearest of this block's.
    fn property_kind(
        &self,
        name: &str,
        kind: BlockKind,
        start: Pos,
    ) -> Result<(&'static str, ValueKind), SceneError> {
        if let Some(&found) = kind.properties().iter().find(|(n, _)| *n == name) {
            return Ok(found);
        }
        let home = ALL_BLOCKS
            .iter()
            .find(|k| k.properties().iter().any(|(n, _)| *n == name));
        let found = match home {
            Some(home) => format!("`{name}`, which belongs in a <{}> block", home.name()),
            None => format!("`{name}`"),
        };
        let hint = match home {
            Some(_) => String::new(),
            None => did_you_mean(name, kind.properties().iter().map(|(n, _)| *n), |n| {
                format!("`{n}`")
            }),
        };
        Err(self.hinted(
            start,
            found,
            format!(
                "a <{}> property: one of {}",
                kind.name(),
                kind.property_list()
            ),
            hint,
        ))
    }

    /// A mesh's `group: name; r, g, b; material` value, from `value_start` of `line`.
    fn group(&self, line: Line<'a>, value_start: usize, prop: &mut Prop) -> Result<(), SceneError> {
        let parts = split(line.text, value_start, line.text.len(), ';');
        let [name_part, color_part, material_part] = parts[..] else {
            return Err(self.error(
                prop.at,
                format!("{} part(s) separated by `;`", parts.len()),
                "a group `name; r, g, b; material`",
            ));
        };
        let (group_name, name_at) = trimmed(line.text, name_part.0, name_part.1);
        if group_name.is_empty() {
            return Err(self.error(line.pos(name_at), "nothing", "an OBJ group's name"));
        }
        prop.text = group_name.to_owned();
        self.vector(line, color_part.0, color_part.1, prop)?;
        let (token, token_at) = trimmed(line.text, material_part.0, material_part.1);
        prop.integer = self.integer(token, line.pos(token_at), "a material number")?;
        prop.positions.push(line.pos(token_at));
        Ok(())
    }

    /// Three comma-separated numbers in `line.text[from..to]`, appended to `prop`.
    fn vector(
        &self,
        line: Line<'a>,
        from: usize,
        to: usize,
        prop: &mut Prop,
    ) -> Result<(), SceneError> {
        let parts = split(line.text, from, to, ',');
        if parts.len() != 3 {
            let (_, at) = trimmed(line.text, from, to);
            return Err(self.error(
                line.pos(at),
                format!("{} item(s) separated by `,`", parts.len()),
                "3 numbers `x, y, z`",
            ));
        }
        for (a, b) in parts {
            let (token, at) = trimmed(line.text, a, b);
            prop.numbers.push(self.number(token, line.pos(at))?);
            prop.positions.push(line.pos(at));
        }
        Ok(())
    }

    fn number(&self, token: &str, at: Pos) -> Result<f64, SceneError> {
        let looks_numeric = !token.is_empty()
            && token
                .chars()
                .all(|c| c.is_ascii_digit() || "+-.eE".contains(c))
            && token.chars().any(|c| c.is_ascii_digit());
        let value = if looks_numeric {
            token.parse::<f64>().ok()
        } else {
            None
        };
        match value {
            None if matches!(
                token.to_ascii_lowercase().trim_start_matches(['+', '-']),
                "nan" | "inf" | "infinity"
            ) =>
            {
                Err(self.error(at, found_token(token), "a finite number"))
            }
            None => Err(self.error(at, found_token(token), "a number")),
            Some(v) if !v.is_finite() || v.abs() > MAX_MAGNITUDE => Err(self.error(
                at,
                found_token(token),
                format!("a finite number of magnitude at most {MAX_MAGNITUDE:e}"),
            )),
            Some(v) => Ok(v),
        }
    }

    fn integer(&self, token: &str, at: Pos, expected: &str) -> Result<u64, SceneError> {
        let digits = token.strip_prefix('+').unwrap_or(token);
        if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
            let expected = if token.starts_with('-') && self.number(token, at).is_ok() {
                format!("{expected} (not negative)")
            } else {
                expected.to_owned()
            };
            return Err(self.error(at, found_token(token), expected));
        }
        digits
            .parse::<u64>()
            .map_err(|_| self.error(at, found_token(token), format!("{expected} below 2^64")))
    }

    /// Checks a finished item and adds it to `contents`; `closer` is the tag at `at`.
    fn close(
        &mut self,
        item: Item,
        at: Pos,
        closer: &str,
        contents: &mut Contents,
    ) -> Result<(), SceneError> {
        self.check_properties(&item, at, closer)?;
        match item.kind {
            BlockKind::Light => contents.lights.push(self.light(&item)?),
            BlockKind::Sphere => contents
                .spheres
                .push((self.sphere(&item)?, material_ref(&item))),
            BlockKind::Triangle => {
                let triangle = self.triangle(&item)?;
                contents.triangles.push((triangle, material_ref(&item)));
            }
            BlockKind::Material => contents.materials.push(self.material(&item)?),
            BlockKind::Mesh => contents.meshes.push(self.mesh(&item)?),
            BlockKind::Screen => {
                let screen = self.screen(&item)?;
                contents.screen = Some(Single {
                    value: screen,
                    start: item.start,
                });
            }
            BlockKind::Camera => {
                let camera = self.camera(&item)?;
                contents.camera = Some(Single {
                    value: camera,
                    start: item.start,
                });
            }
        }
        Ok(())
    }

    /// Errors unless `item` (closed by `closer` at `at`) has every property its kind
    /// requires, and a camera the properties of one form only.
    fn check_properties(&self, item: &Item, at: Pos, closer: &str) -> Result<(), SceneError> {
        let required = item.kind.required(&item.props);
        if item.kind == BlockKind::Camera {
            // One form or the other: a property of neither form's list is a mix-up.
            if let Some(stray) = item.props.iter().find(|p| !required.contains(&p.name)) {
                let (this, other) = match camera_form(&item.props) {
                    CameraForm::LookAt => ("look-at", "the thesis form's"),
                    CameraForm::Thesis => ("thesis", "the look-at form's"),
                };
                return Err(self.error(
                    stray.at,
                    format!("`{}`, {other}", stray.name),
                    format!(
                        "the {this} form's properties only: {}",
                        required
                            .iter()
                            .map(|n| format!("`{n}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        for name in &required {
            if !item.props.iter().any(|p| p.name == *name) {
                return Err(self.error(
                    at,
                    closer,
                    format!(
                        "property `{name}` in the {} that starts at line {}",
                        item.kind.noun(),
                        item.start.line
                    ),
                ));
            }
        }
        Ok(())
    }

    fn light(&self, item: &Item) -> Result<Light, SceneError> {
        let color = item.get("color");
        self.check_components(
            color,
            0.0,
            f64::INFINITY,
            "light colour components of at least 0",
        )?;
        Ok(Light {
            position: item.get("position").vector(),
            color: color.vector(),
        })
    }

    fn sphere(&self, item: &Item) -> Result<Sphere, SceneError> {
        let radius = item.get("radius");
        if radius.numbers[0] <= 0.0 {
            return Err(self.error(
                radius.at,
                format!("radius {}", radius.numbers[0]),
                "a radius greater than 0",
            ));
        }
        Ok(Sphere {
            center: item.get("position").vector(),
            radius: radius.numbers[0],
            color: self.object_color(item)?,
            material: 0,
        })
    }

    /// A triangle item; one of zero area is a warning.
    fn triangle(&mut self, item: &Item) -> Result<Triangle, SceneError> {
        let vertices = item.get("vertices");
        let n = &vertices.numbers;
        let triangle = Triangle {
            vertices: [
                DVec3::new(n[0], n[1], n[2]),
                DVec3::new(n[3], n[4], n[5]),
                DVec3::new(n[6], n[7], n[8]),
            ],
            color: self.object_color(item)?,
            material: 0,
            normals: None,
        };
        if triangle.is_degenerate() {
            self.warn(
                vertices.at,
                "a triangle of zero area, which is never hit",
                "three vertices that span a triangle",
            );
        }
        Ok(triangle)
    }

    /// A mesh item, its material references (the mesh's, then each group's) and site.
    fn mesh(&self, item: &Item) -> Result<(Mesh, Vec<MaterialRef>, MeshSite), SceneError> {
        let file = item.get("file");
        let vector_or = |name: &str, default: DVec3| {
            item.props
                .iter()
                .find(|p| p.name == name)
                .map_or(default, Prop::vector)
        };
        let scale = vector_or("scale", DVec3::ONE);
        if let Some(s) = item.props.iter().find(|p| p.name == "scale") {
            if let Some((_, &at)) = s.numbers.iter().zip(&s.positions).find(|(v, _)| **v == 0.0) {
                return Err(self.error(at, "a scale of 0", "a non-zero scale on every axis"));
            }
        }
        let mut refs = vec![material_ref(item)];
        let mut groups = Vec::new();
        let mut group_sites = Vec::new();
        for g in item.props.iter().filter(|p| p.name == "group") {
            self.check_components(g, 0.0, 1.0, "colour components from 0 to 1")?;
            if let Some(first) = groups.iter().find(|l: &&GroupLook| l.name == g.text) {
                return Err(self.error(
                    g.at,
                    format!("group `{}` a second time", first.name),
                    "each group once per mesh",
                ));
            }
            groups.push(GroupLook {
                name: g.text.clone(),
                color: g.vector(),
                material: 0,
            });
            group_sites.push((g.at.line, g.at.column));
            refs.push(MaterialRef {
                number: g.integer,
                at: g.positions[3],
            });
        }
        let normals = match item.props.iter().find(|p| p.name == "normals") {
            None => Normals::Flat,
            Some(p) => Normals::from_name(&p.text).ok_or_else(|| {
                self.error(
                    p.at,
                    format!("`{}`", p.text),
                    "`smooth` (the OBJ's vertex normals) or `flat` (each triangle's own)",
                )
            })?,
        };
        let crease = match item.props.iter().find(|p| p.name == "crease") {
            None => DEFAULT_CREASE_DEGREES,
            Some(p) if (0.0..=180.0).contains(&p.numbers[0]) => p.numbers[0],
            Some(p) => {
                return Err(self.error(
                    p.at,
                    format!("{}", p.numbers[0]),
                    "a crease angle from 0 to 180 degrees",
                ))
            }
        };
        let mesh = Mesh {
            file: file.text.clone(),
            scale,
            rotation: vector_or("rotation", DVec3::ZERO),
            translation: vector_or("translation", DVec3::ZERO),
            color: self.object_color(item)?,
            material: 0,
            groups,
            triangles: 0,
            materials: 0,
            normals,
            crease,
        };
        let site = MeshSite {
            scene_file: self.file.to_owned(),
            line: file.at.line,
            column: file.at.column,
            groups: group_sites,
        };
        Ok((mesh, refs, site))
    }

    fn check_components(
        &self,
        prop: &Prop,
        lo: f64,
        hi: f64,
        expected: &str,
    ) -> Result<(), SceneError> {
        for (&v, &at) in prop.numbers.iter().zip(&prop.positions) {
            if !(lo..=hi).contains(&v) {
                return Err(self.error(at, format!("{v}"), expected));
            }
        }
        Ok(())
    }

    fn object_color(&self, item: &Item) -> Result<DVec3, SceneError> {
        let color = item.get("color");
        self.check_components(color, 0.0, 1.0, "colour components from 0 to 1")?;
        Ok(color.vector())
    }

    fn bounded(&self, prop: &Prop, lo: u64, hi: u64) -> Result<u32, SceneError> {
        if (lo..=hi).contains(&prop.integer) {
            // hi never exceeds u32::MAX for the properties that use this.
            Ok(prop.integer as u32)
        } else {
            Err(self.error(
                prop.at,
                format!("{} {}", prop.name, prop.integer),
                format!("`{}` from {lo} to {hi}", prop.name),
            ))
        }
    }

    fn fraction(&self, prop: &Prop) -> Result<f64, SceneError> {
        self.check_components(prop, 0.0, 1.0, &format!("`{}` from 0 to 1", prop.name))?;
        Ok(prop.numbers[0])
    }

    fn material(&self, item: &Item) -> Result<Material, SceneError> {
        let refraction = item.get("refraction");
        if refraction.numbers[0] <= 0.0 {
            return Err(self.error(
                refraction.at,
                format!("refraction {}", refraction.numbers[0]),
                "a refractive index greater than 0",
            ));
        }
        Ok(Material {
            shininess: self.bounded(item.get("shininess"), 0, MAX_SHININESS)?,
            specular: self.bounded(item.get("specular"), 0, 100)?,
            reflection: self.fraction(item.get("reflection"))?,
            refraction: refraction.numbers[0],
            transparency: self.fraction(item.get("transparency"))?,
        })
    }

    fn screen(&self, item: &Item) -> Result<Screen, SceneError> {
        let width = self.bounded(item.get("width"), 1, u64::from(MAX_SIDE))?;
        let height_prop = item.get("height");
        let height = self.bounded(height_prop, 1, u64::from(MAX_SIDE))?;
        let depth = self.bounded(item.get("depth"), 0, u64::from(MAX_DEPTH))?;
        let pixels = u64::from(width) * u64::from(height);
        if pixels > MAX_PIXELS {
            return Err(self.error(
                height_prop.at,
                format!("{width}x{height} = {pixels} pixels"),
                format!("at most {MAX_PIXELS} pixels"),
            ));
        }
        Ok(Screen {
            width,
            height,
            depth,
        })
    }

    fn camera(&self, item: &Item) -> Result<CameraSpec, SceneError> {
        if camera_form(&item.props) == CameraForm::LookAt {
            return self.look_at_camera(item);
        }
        let names = ["direction", "up direction", "right direction"];
        for name in names {
            let prop = item.get(name);
            if !(prop.vector().length_squared() > 0.0) {
                return Err(self.error(prop.at, "a zero vector", format!("a non-zero `{name}`")));
            }
        }
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let a = item.get(names[i]);
            let b = item.get(names[j]);
            let cosine = a.vector().normalize().dot(b.vector().normalize());
            if cosine.abs() > CAMERA_COSINE_TOLERANCE {
                let degrees = cosine.clamp(-1.0, 1.0).acos().to_degrees();
                // The fix: `up` made perpendicular to `direction`, or `right` recomputed
                // from both (right = direction x up), each keeping its length.
                let direction = item.get("direction").vector();
                let suggested = if j == 1 {
                    let d = direction.normalize();
                    let up = b.vector() - b.vector().dot(d) * d;
                    up.normalize_or_zero() * b.vector().length()
                } else {
                    let up = item.get("up direction").vector();
                    direction.cross(up).normalize_or_zero() * b.vector().length()
                };
                let hint = if suggested.length_squared() > 0.0 {
                    format!("for example `{}: {}`", names[j], format_vector(suggested))
                } else {
                    String::new()
                };
                return Err(self.hinted(
                    b.at,
                    format!("an angle of {degrees:.3} degrees to `{}`", names[i]),
                    format!(
                        "`{}` perpendicular to `{}` (|cos| at most {CAMERA_COSINE_TOLERANCE})",
                        names[j], names[i]
                    ),
                    hint,
                ));
            }
        }
        let zoom = item.get("zoom");
        if zoom.numbers[0] <= 0.0 {
            return Err(self.error(
                zoom.at,
                format!("zoom {}", zoom.numbers[0]),
                "a zoom greater than 0",
            ));
        }
        Ok(CameraSpec::Thesis(Camera {
            position: item.get("position").vector(),
            direction: item.get("direction").vector(),
            up: item.get("up direction").vector(),
            right: item.get("right direction").vector(),
            zoom: zoom.numbers[0],
        }))
    }

    /// The look-at form: `position`, `look at`, `up` (any vector not along the view) and
    /// `field of view` (horizontal, degrees, between 0 and 180).
    fn look_at_camera(&self, item: &Item) -> Result<CameraSpec, SceneError> {
        let position = item.get("position").vector();
        let look_at = item.get("look at");
        let view = look_at.vector() - position;
        if !(view.length_squared() > 0.0) {
            return Err(self.error(
                look_at.at,
                "the camera's own position",
                "a point to look at other than `position`",
            ));
        }
        let up = item.get("up");
        let sine = view
            .normalize()
            .cross(up.vector().normalize_or_zero())
            .length();
        if !(sine > CAMERA_COSINE_TOLERANCE) {
            return Err(self.error(
                up.at,
                "a zero vector or one along the view",
                "an `up` that is not along the line from `position` to `look at`",
            ));
        }
        let fov = item.get("field of view");
        let degrees = fov.numbers[0];
        if !(degrees > 0.0 && degrees < 180.0) {
            return Err(self.error(
                fov.at,
                format!("{degrees} degrees"),
                "a horizontal field of view between 0 and 180 degrees",
            ));
        }
        Ok(CameraSpec::LookAt {
            position,
            target: look_at.vector(),
            up: up.vector(),
            degrees,
        })
    }

    /// Resolves material numbers (now that every material is known) and builds the scene.
    fn assemble(&self, contents: Contents) -> Result<(Scene, Vec<MeshSite>), SceneError> {
        let Some(camera) = contents.camera else {
            return Err(self.error(self.end, "end of file", "a <Camera> block"));
        };
        let count = contents.materials.len();
        let resolve = |r: &MaterialRef| -> Result<usize, SceneError> {
            if r.number >= 1 && r.number <= count as u64 {
                Ok((r.number - 1) as usize)
            } else if count == 0 {
                Err(self.error(
                    r.at,
                    format!("material {}", r.number),
                    "a <Material> block: the file defines no materials",
                ))
            } else {
                Err(self.error(
                    r.at,
                    format!("material {}", r.number),
                    format!("a material number from 1 to {count}"),
                ))
            }
        };
        let mut spheres = Vec::new();
        for (mut sphere, r) in contents.spheres {
            sphere.material = resolve(&r)?;
            spheres.push(sphere);
        }
        let mut triangles = Vec::new();
        for (mut triangle, r) in contents.triangles {
            triangle.material = resolve(&r)?;
            triangles.push(triangle);
        }
        let mut meshes = Vec::new();
        let mut mesh_sites = Vec::new();
        for (mut mesh, refs, site) in contents.meshes {
            mesh.material = resolve(&refs[0])?;
            for (look, r) in mesh.groups.iter_mut().zip(&refs[1..]) {
                look.material = resolve(r)?;
            }
            meshes.push(mesh);
            mesh_sites.push(site);
        }
        let screen = contents.screen.map(|s| s.value);
        let camera = match camera.value {
            CameraSpec::Thesis(camera) => camera,
            CameraSpec::LookAt {
                position,
                target,
                up,
                degrees,
            } => {
                let width = screen.unwrap_or(Screen::DEFAULT).width;
                Camera::looking_at(position, target, up, degrees, width)
            }
        };
        Ok((
            Scene {
                camera,
                screen,
                lights: contents.lights,
                spheres,
                triangles,
                materials: contents.materials,
                meshes,
            },
            mesh_sites,
        ))
    }
}

fn material_ref(item: &Item) -> MaterialRef {
    let prop = item.get("material");
    MaterialRef {
        number: prop.integer,
        at: prop.at,
    }
}

/// A vector as a scene file writes it, to six decimals, trailing zeros dropped.
fn format_vector(v: DVec3) -> String {
    let one = |x: f64| {
        let text = format!("{x:.6}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text == "-0" {
            "0".to_owned()
        } else {
            text.to_owned()
        }
    };
    format!("{}, {}, {}", one(v.x), one(v.y), one(v.z))
}

/// Names other tools (POV-Ray, pbrt, Blender) give our properties, and short forms: `fov`
/// is `field of view`.
const ALIASES: [(&str, &str); 8] = [
    ("fov", "field of view"),
    ("angle", "field of view"),
    ("pos", "position"),
    ("location", "position"),
    ("center", "position"),
    ("dir", "direction"),
    ("ior", "refraction"),
    ("sky", "up"),
];

/// `"did you mean X?"` for the candidate closest to `found`: one it is another tool's
/// name for (`ALIASES`), the same but for case, or at most two edits away and nearer than
/// a fresh spelling; shown by `show`; else empty.
fn did_you_mean<'c>(
    found: &str,
    candidates: impl Iterator<Item = &'c str> + Clone,
    show: impl Fn(&str) -> String,
) -> String {
    let lower = found.to_lowercase();
    // What other tools call a property, too far from our name for the edit distance.
    let alias = ALIASES
        .iter()
        .find(|(other, _)| *other == lower)
        .and_then(|(_, ours)| candidates.clone().find(|c| c == ours));
    if let Some(c) = alias {
        return format!("did you mean {}?", show(c));
    }
    let best = candidates
        .map(|c| (strsim::damerau_levenshtein(&lower, &c.to_lowercase()), c))
        .filter(|&(d, c)| d <= 2 && d < c.chars().count().min(found.chars().count()))
        .min_by_key(|&(d, _)| d);
    match best {
        Some((_, c)) => format!("did you mean {}?", show(c)),
        None => String::new(),
    }
}

/// The tag name of a `<name>` line (spaces allowed inside the brackets), if it is one.
fn tag(line: &str) -> Option<&str> {
    let inner = line.trim().strip_prefix('<')?.strip_suffix('>')?;
    Some(inner.trim())
}

/// `text[from..to]` without surrounding spaces, and the byte offset where it starts.
fn trimmed(text: &str, from: usize, to: usize) -> (&str, usize) {
    let slice = &text[from..to];
    let lead = slice.len() - slice.trim_start().len();
    (slice.trim(), from + lead)
}

/// Splits `text[from..to]` at `sep` into byte ranges.
fn split(text: &str, from: usize, to: usize, sep: char) -> Vec<(usize, usize)> {
    let mut parts = Vec::new();
    let mut start = from;
    for (i, c) in text[from..to].char_indices() {
        if c == sep {
            parts.push((start, from + i));
            start = from + i + c.len_utf8();
        }
    }
    parts.push((start, to));
    parts
}

fn found_token(token: &str) -> String {
    if token.is_empty() {
        "nothing".into()
    } else {
        quote(token)
    }
}

fn found_rest(rest: &str) -> String {
    found_token(rest.trim())
}
