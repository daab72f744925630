//! The crate-level error: what went wrong, and which exit code it maps to.
//!
//! Exit codes are part of the interface (pipeline.md): 0 success, 1 a negative verdict,
//! 2 bad input, 3 numerical breakdown. Library modules return their own typed errors
//! (carrying the numbers that matter) and convert into [`Error`] with `From`; only `cli`
//! turns an [`Error`] into a message on stderr and an exit code.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: names the file, the field (a JSON path such as `.A[2][1]` or a CSV column)
/// and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file the bad value came from, if any.
    pub file: Option<PathBuf>,
    /// The field path or column name, if known.
    pub field: Option<String>,
    /// What is wrong: the value found and what was expected.
    pub message: String,
    /// A hint on how to fix it, when it is known.
    pub hint: Option<String>,
}

impl InputError {
    /// A bad-input error with only a message.
    pub fn new(message: impl Into<String>) -> Self {
        InputError { file: None, field: None, message: message.into(), hint: None }
    }
    /// Sets the field path or column name.
    pub fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
    /// Sets the file (kept if already set: the innermost file wins).
    pub fn in_file(mut self, file: impl AsRef<Path>) -> Self {
        if self.file.is_none() {
            self.file = Some(file.as_ref().to_path_buf());
        }
        self
    }
    /// Adds a hint.
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        if let Some(field) = &self.field {
            write!(f, "{field}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(hint) = &self.hint {
            write!(f, " (hint: {hint})")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

/// Every failure a subcommand can report.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: usage, an unreadable or invalid file, data too short. Exit code 2.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A file could not be read or written. Exit code 2.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A numerical breakdown with its reason (a Riccati solution that does not exist, a
    /// singular pencil, an iteration that did not converge). Exit code 3.
    #[error("numerical breakdown: {0}")]
    Numerical(String),
    /// A negative verdict that is not an error (an unstable case in `evaluate`, no γ below
    /// the given bound in `synthesize`). Exit code 1.
    #[error("{0}")]
    Verdict(String),
}

impl Error {
    /// The process exit code for this error (pipeline.md).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Verdict(_) => 1,
            Error::Input(_) | Error::Io { .. } => 2,
            Error::Numerical(_) => 3,
        }
    }

    /// A bad-input error with a message.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(InputError::new(message))
    }

    /// Attaches a file name to a bad-input error that has none.
    pub fn in_file(self, file: impl AsRef<Path>) -> Self {
        match self {
            Error::Input(e) => Error::Input(e.in_file(file)),
            other => other,
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
