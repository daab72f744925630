//! The crate-level error: what went wrong, and which exit code it maps to.
//!
//! Exit codes are part of the interface (pipeline.md): 0 success, 1 a negative verdict,
//! 2 bad input, 3 numerical breakdown. Library modules return their own typed errors
//! (carrying the numbers that matter); `error_map` converts each into [`Error`] with
//! `From`, the one place that decides which kind of failure a variant is; only `cli` turns
//! an [`Error`] into a message on stderr and an exit code.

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
        write!(f, "{}", compact_numbers(&self.message))?;
        if let Some(hint) = &self.hint {
            write!(f, " (hint: {})", compact_numbers(hint))?;
        }
        Ok(())
    }
}

/// Rewrites the decimal numbers of a message that Rust's `{}` for `f64` spells out in full
/// (`1e300` as 301 digits, `1e-300` as 300 zeros) in scientific notation: a run of more
/// than [`LONG_NUMBER_DIGITS`] digits (with an optional sign and decimal point) that parses
/// as a finite `f64` is printed with `{:e}`, the shortest form that reads back to the same
/// value. Shorter numbers, and everything else, are left as they are.
pub fn compact_numbers(message: &str) -> String {
    let bytes = message.as_bytes();
    let mut out = String::with_capacity(message.len());
    let mut i = 0;
    while i < bytes.len() {
        let starts_number = bytes[i].is_ascii_digit()
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
        if !starts_number {
            // Copy one UTF-8 character.
            let ch = message[i..].chars().next().expect("in bounds");
            out.push(ch);
            i += ch.len_utf8();
            continue;
        }
        let mut j = i;
        let mut digits = 0;
        let mut seen_point = false;
        while j < bytes.len() {
            match bytes[j] {
                b'0'..=b'9' => digits += 1,
                b'.' if !seen_point && j + 1 < bytes.len() && bytes[j + 1].is_ascii_digit() => {
                    seen_point = true
                }
                _ => break,
            }
            j += 1;
        }
        let run = &message[i..j];
        match run.parse::<f64>() {
            Ok(v) if digits > LONG_NUMBER_DIGITS && v.is_finite() => {
                out.push_str(&format!("{v:e}"))
            }
            _ => out.push_str(run),
        }
        i = j;
    }
    out
}

/// Digit runs up to this length are printed as written (an `f64` needs at most 17
/// significant digits; a longer run is padding from the full decimal expansion).
pub const LONG_NUMBER_DIGITS: usize = 24;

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
    /// singular pencil, an iteration that did not converge): the kernel's typed error, with
    /// the files it was met in. Exit code 3.
    #[error("numerical breakdown: {}", compact_numbers(&.0.to_string()))]
    Numerical(#[source] Failure),
    /// A negative verdict that is not an error (an unstable case in `evaluate`, no γ below
    /// the given bound in `synthesize`), with the stage's typed finding. Exit code 1.
    #[error("{0}")]
    Verdict(#[source] Failure),
}

/// What a numerical breakdown or a negative verdict carries to the top: the typed error of
/// the stage that met it (its numbers intact, [`Failure::downcast_ref`] gets them back) and
/// where it was met (files, a stage), outermost first. Displayed as
/// `context: … : cause`.
#[derive(Debug)]
pub struct Failure {
    context: Vec<String>,
    cause: Box<dyn std::error::Error + Send + Sync + 'static>,
}

impl Failure {
    /// A failure caused by a typed error (or, where a stage has no type for it, a message).
    pub fn new(cause: impl Into<Box<dyn std::error::Error + Send + Sync + 'static>>) -> Self {
        Failure { context: Vec::new(), cause: cause.into() }
    }
    /// Adds where it was met (a file, a stage) in front of the context it has.
    pub fn context(mut self, context: impl fmt::Display) -> Self {
        self.context.insert(0, context.to_string());
        self
    }
    /// The error that caused it.
    pub fn cause(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.cause
    }
    /// The cause as the stage's own error type, if it is one.
    pub fn downcast_ref<T: std::error::Error + 'static>(&self) -> Option<&T> {
        self.cause.downcast_ref::<T>()
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.context {
            write!(f, "{c}: ")?;
        }
        write!(f, "{}", self.cause)
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&*self.cause)
    }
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

    /// A numerical breakdown caused by a typed error (or a message).
    pub fn numerical(cause: impl Into<Box<dyn std::error::Error + Send + Sync + 'static>>) -> Self {
        Error::Numerical(Failure::new(cause))
    }

    /// A negative verdict: the stage's typed finding (or a message).
    pub fn verdict(cause: impl Into<Box<dyn std::error::Error + Send + Sync + 'static>>) -> Self {
        Error::Verdict(Failure::new(cause))
    }

    /// The typed error that caused a breakdown or a verdict, as `T` if it is one (a
    /// library user's way to the numbers: `e.cause_as::<SynthError>()`).
    pub fn cause_as<T: std::error::Error + 'static>(&self) -> Option<&T> {
        match self {
            Error::Numerical(f) | Error::Verdict(f) => f.downcast_ref::<T>(),
            Error::Input(_) | Error::Io { .. } => None,
        }
    }

    /// Attaches where a breakdown or a verdict was met (a file, a stage) in front of its
    /// message; bad input keeps its own file and field (see [`Error::in_file`]).
    pub fn context(self, context: impl fmt::Display) -> Self {
        match self {
            Error::Numerical(f) => Error::Numerical(f.context(context)),
            Error::Verdict(f) => Error::Verdict(f.context(context)),
            other => other,
        }
    }

    /// Attaches the file an error came from: bad input gets it as its file (if it has none),
    /// a breakdown or a verdict as context in front of its message.
    pub fn at_file(self, file: impl AsRef<Path>) -> Self {
        match self {
            e @ (Error::Numerical(_) | Error::Verdict(_)) => e.context(file.as_ref().display()),
            other => other.in_file(file),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_decimal_expansions_become_scientific() {
        let big = format!("found {}", 1e300);
        assert!(big.len() > 300);
        assert_eq!(compact_numbers(&big), "found 1e300");
        assert_eq!(compact_numbers(&format!("found {} s", 1e-300)), "found 1e-300 s");
        assert_eq!(compact_numbers(&format!("{}", -2.5e200)), "-2.5e200");
        // Ordinary numbers, names with digits and non-ASCII text are kept.
        let plain = "k4.6 at 23.6 rad/s, |z| = 0.99824, 0.30000000000000004, x2_1000000000000000000000000000, γ 1e308";
        assert_eq!(compact_numbers(plain), plain);
        let e = InputError::new(format!("expected at most 1e10 N/m, found {}", 1e300)).field("--k");
        assert_eq!(e.to_string(), "--k: expected at most 1e10 N/m, found 1e300");
        let n = Error::numerical(format!("dt = {}", 1e308));
        assert_eq!(n.to_string(), "numerical breakdown: dt = 1e308");
    }
}
