//! Errors and warnings about input text (scene files, OBJ and MTL files), each pointing at
//! a file, line and column.

use std::fmt;

/// Where in a scene file something was found, and what was wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file name as the user gave it (or a label such as `<memory>`).
    pub file: String,
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// What the file holds at that place.
    pub found: String,
    /// What the format asks for there.
    pub expected: String,
    /// A suggestion for the fix ("did you mean `radius`?"), or empty.
    pub hint: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: expected {}, found {}",
            self.file, self.line, self.column, self.expected, self.found
        )?;
        if !self.hint.is_empty() {
            write!(f, "; {}", self.hint)?;
        }
        Ok(())
    }
}

/// A scene file that cannot be used, with the mistakes found in it: the first, and those
/// after it up to [`MAX_SCENE_ERRORS`] in all, so that one run shows what to fix. Rendering
/// never starts from one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError(pub Box<Diagnostic>, pub Vec<Diagnostic>);

/// The most mistakes a scene error names; the parser stops looking after them.
pub const MAX_SCENE_ERRORS: usize = 20;

impl SceneError {
    pub fn new(first: Diagnostic) -> SceneError {
        SceneError(Box::new(first), Vec::new())
    }

    /// The first mistake.
    pub fn diagnostic(&self) -> &Diagnostic {
        &self.0
    }

    /// Every mistake found, in file order.
    pub fn all(&self) -> impl Iterator<Item = &Diagnostic> {
        std::iter::once(&*self.0).chain(&self.1)
    }
}

/// The first mistake, and each further one on a line of its own as `error: ...`, the way
/// the command line prints the first.
impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)?;
        for more in &self.1 {
            write!(f, "\nerror: {more}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}
