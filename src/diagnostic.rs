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

/// A scene file that cannot be used. Rendering never starts from one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub Box<Diagnostic>);

impl SceneError {
    pub fn diagnostic(&self) -> &Diagnostic {
        &self.0
    }
}
