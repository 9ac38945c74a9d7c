//! The one error type glint reports: where (file, line, column), what (component and port, or
//! row and column of a stimulus), and why.

use std::fmt;

/// A position in a text file, both counted from 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pos {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

/// An error with everything a user needs to find its cause.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The file the error is in, when there is one.
    pub file: Option<String>,
    /// Where in the file.
    pub pos: Option<Pos>,
    /// The thing at fault: "component `mul` port `b`", "row 12 column `cos`".
    pub subject: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// Result with glint's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error with only a message.
    pub fn new(message: impl Into<String>) -> Error {
        Error {
            file: None,
            pos: None,
            subject: None,
            message: message.into(),
        }
    }

    /// The same error, in `file`.
    pub fn in_file(mut self, file: impl Into<String>) -> Error {
        self.file = Some(file.into());
        self
    }

    /// The same error, at `pos` (kept if already set).
    pub fn at(mut self, pos: Option<Pos>) -> Error {
        self.pos = self.pos.or(pos);
        self
    }

    /// The same error, about `subject` (kept if already set).
    pub fn about(mut self, subject: impl Into<String>) -> Error {
        if self.subject.is_none() {
            self.subject = Some(subject.into());
        }
        self
    }

    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, action: &str, err: std::io::Error) -> Error {
        Error::new(format!("cannot {action}: {err}")).in_file(path.display().to_string())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}")?;
            if let Some(pos) = self.pos {
                write!(f, ":{}:{}", pos.line, pos.column)?;
            }
            write!(f, ": ")?;
        }
        if let Some(subject) = &self.subject {
            write!(f, "{subject}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for Error {}

/// Text as it may appear in a message: control characters (a NUL in a name, say) escaped,
/// everything else as written.
pub fn printable(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_debug().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
