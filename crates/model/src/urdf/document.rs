//! The URDF document being loaded: its text and name, and errors placed in it.

use std::cell::Cell;
use std::path::PathBuf;

use crate::error::{Location, ModelError};

/// 1-based line and column (in characters) of byte `offset` of `text`.
pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |nl| nl + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// A document and where its problems are.
pub(super) struct Document<'a> {
    pub text: &'a str,
    pub source: PathBuf,
    /// Where `<robot>` starts (once the index has found it): the place of a problem of the
    /// whole robot.
    pub root: Cell<(usize, usize)>,
}

impl<'a> Document<'a> {
    pub fn new(text: &'a str, source: PathBuf) -> Self {
        Document {
            text,
            source,
            root: Cell::new((1, 1)),
        }
    }

    /// The location `position`, or `<robot>` for a problem of no one element.
    pub fn at(&self, position: Option<(usize, usize)>) -> Location {
        let (line, column) = position.unwrap_or(self.root.get());
        Location {
            source: self.source.clone(),
            line: Some(line),
            column: Some(column),
        }
    }

    /// A document that is not well-formed, at byte `offset` (or `<robot>`).
    pub fn malformed(&self, offset: Option<usize>, message: impl Into<String>) -> ModelError {
        ModelError::Malformed {
            location: self.at(offset.map(|o| line_column(self.text, o))),
            message: message.into(),
        }
    }

    /// An element that breaks a rule, at `position` (or `<robot>`).
    pub fn invalid(
        &self,
        position: Option<(usize, usize)>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> ModelError {
        ModelError::Invalid {
            location: self.at(position),
            element: element.into(),
            message: message.into(),
        }
    }

    /// A problem of the robot's tree, at `position` (or `<robot>`).
    pub fn topology(&self, position: Option<(usize, usize)>, message: String) -> ModelError {
        ModelError::Topology {
            location: self.at(position),
            message,
        }
    }

    /// An error of the URDF reader, placed where it says (`Line: N, Column: M`) or, when it
    /// does not say, at `<robot>`.
    pub fn reader_error(&self, message: &str) -> ModelError {
        let number_after = |label: &str| -> Option<usize> {
            let rest = &message[message.find(label)? + label.len()..];
            rest.trim_start()
                .split(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok()
        };
        let message = message.trim_start_matches("custom: ").to_string();
        match (number_after("Line:"), number_after("Column:")) {
            (Some(line), Some(column)) => ModelError::Malformed {
                location: self.at(Some((line.max(1), column.max(1)))),
                message,
            },
            _ => self.malformed(None, message),
        }
    }
}
