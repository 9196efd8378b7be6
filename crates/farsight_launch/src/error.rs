//! The one error type of the crate.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Where in a launch file a problem is. Line and column are 1-based; a line of 0 means the place is not known
/// (for example an argument given on the command line that the file does not declare).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    pub line: u64,
    pub column: u64,
}

impl Position {
    pub(crate) const UNKNOWN: Position = Position { line: 0, column: 0 };

    pub(crate) fn of(location: &serde_saphyr::Location) -> Position {
        Position {
            line: location.line(),
            column: location.column(),
        }
    }
}

/// Everything that can go wrong in this crate. Validation errors carry the file and position so that the
/// message reads like a compiler's (`file:line:column: problem`) and editors can jump to it.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error("{}: cannot read launch file: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("{}", Located { file, position, message })]
    Invalid {
        file: PathBuf,
        position: Position,
        message: String,
    },
    #[error("cannot install the SIGINT/SIGTERM/SIGHUP handlers: {0}")]
    Signals(#[source] io::Error),
}

struct Located<'a> {
    file: &'a PathBuf,
    position: &'a Position,
    message: &'a str,
}

impl fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Position { line, column } = *self.position;
        match (line, column) {
            (0, _) => write!(f, "{}: {}", self.file.display(), self.message),
            (line, 0) => write!(f, "{}:{line}: {}", self.file.display(), self.message),
            (line, column) => write!(
                f,
                "{}:{line}:{column}: {}",
                self.file.display(),
                self.message
            ),
        }
    }
}

impl LaunchError {
    /// The position of a validation error, for callers (and tests) that want it without parsing the message.
    pub fn position(&self) -> Option<Position> {
        match self {
            LaunchError::Invalid { position, .. } if position.line > 0 => Some(*position),
            _ => None,
        }
    }
}
