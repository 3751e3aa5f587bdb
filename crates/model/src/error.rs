//! Errors raised while loading a robot model.

use std::fmt;
use std::path::PathBuf;

/// Where in a URDF document a problem was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file, or a placeholder such as `<string>` for in-memory documents.
    pub source: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        Ok(())
    }
}

/// A model could not be built from a URDF document.
///
/// Every variant carries the [`Location`] of the problem; `Display` prints it first,
/// e.g. `assets/robots/arm.urdf:42: link "forearm": mass must be >= 0 (got -1)`.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{location}: cannot read robot description: {message}")]
    Io { location: Location, message: String },

    /// The document is not well-formed XML, or not a URDF `<robot>`.
    #[error("{location}: malformed URDF: {message}")]
    Malformed { location: Location, message: String },

    /// A well-formed element has a value the model cannot accept.
    #[error("{location}: {element}: {message}")]
    Invalid {
        location: Location,
        /// The element, e.g. `joint "elbow"` or `link "forearm"`.
        element: String,
        message: String,
    },

    /// The links and joints do not form a single tree.
    #[error("{location}: {message}")]
    Topology { location: Location, message: String },
}

impl ModelError {
    /// The location of the problem.
    pub fn location(&self) -> &Location {
        match self {
            ModelError::Io { location, .. }
            | ModelError::Malformed { location, .. }
            | ModelError::Invalid { location, .. }
            | ModelError::Topology { location, .. } => location,
        }
    }
}
