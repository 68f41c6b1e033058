//! Errors and warnings of the scene readers.
//!
//! Every syntax or semantic error names `file:line:col` and says what was expected; errors
//! that have no position in a scene file (a missing main file, a broken PLY file) name the file.

use glint::desc::SourceLoc;
use std::fmt;
use std::path::PathBuf;

/// Something in the scene that was accepted but ignored or approximated (an unused
/// parameter, an unsupported feature). Display: `file:line:col: warning: message`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    pub loc: SourceLoc,
    pub message: String,
}

impl Warning {
    pub fn new(loc: SourceLoc, message: impl Into<String>) -> Warning {
        Warning {
            loc,
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: warning: {}", self.loc, self.message)
    }
}

/// A scene that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A syntax or semantic error at a place in a scene file (also used for files that an
    /// `Include` or `Shape "plymesh"` names and that cannot be read: the location is the
    /// directive's).
    #[error("{loc}: error: {message}")]
    Parse { loc: SourceLoc, message: String },
    /// A file that cannot be read or is malformed, with no place in a scene file to point
    /// at (the main scene file, a PLY file read on its own).
    #[error("{}: error: {message}", path.display())]
    File { path: PathBuf, message: String },
}

impl SceneError {
    pub fn parse(loc: SourceLoc, message: impl Into<String>) -> SceneError {
        SceneError::Parse {
            loc,
            message: message.into(),
        }
    }

    pub fn file(path: impl Into<PathBuf>, message: impl Into<String>) -> SceneError {
        SceneError::File {
            path: path.into(),
            message: message.into(),
        }
    }

    /// The source location, for errors that have one.
    pub fn loc(&self) -> Option<&SourceLoc> {
        match self {
            SceneError::Parse { loc, .. } => Some(loc),
            SceneError::File { .. } => None,
        }
    }
}
