//! The crate's one error type.
//!
//! Every fallible library call returns [`Result<T>`]. Variants carry enough context
//! for the binary to say *which file, which field or line, and what was expected*.
//! Modules add variants here (append-only); keep each documented.

use std::path::PathBuf;

/// Everything that can go wrong in `sdmp`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder involved.
        path: PathBuf,
        /// The underlying OS error.
        source: std::io::Error,
    },

    /// A file was read but its content is not what was expected.
    #[error("{}{}: {message}", path.display(), location.as_ref().map(|l| format!(" ({l})")).unwrap_or_default())]
    Parse {
        /// The file involved.
        path: PathBuf,
        /// Where in the file: `line 12`, `field "styles[3]"`, `column q2`...
        location: Option<String>,
        /// What was wrong and what was expected.
        message: String,
    },

    /// A value given by the caller (CLI flag, API argument, file field after parsing) is invalid.
    #[error("invalid {what}: {message}")]
    Invalid {
        /// The parameter or field, e.g. `--styles`, `dt`, `goal`.
        what: String,
        /// What was wrong and what was expected.
        message: String,
    },

    /// Dimensions that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// The quantity whose size is wrong.
        what: String,
        /// The size that was expected.
        expected: usize,
        /// The size that was found.
        got: usize,
    },

    /// A numerical step failed (singular system, non-finite result...).
    #[error("numerical failure in {what}: {message}")]
    Numerical {
        /// The computation that failed.
        what: String,
        /// Why.
        message: String,
    },

    /// A robot description is unusable (URDF problems, unsupported joints, broken chains).
    #[error("robot description{}: {message}", path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    Robot {
        /// The URDF file, when there is one.
        path: Option<PathBuf>,
        /// What was wrong.
        message: String,
    },

    /// No GPU adapter could be used, or the GPU failed.
    #[error("gpu: {message}")]
    Gpu {
        /// What happened.
        message: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            what: what.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`Error::Parse`].
    pub fn parse(
        path: impl Into<PathBuf>,
        location: Option<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Parse {
            path: path.into(),
            location,
            message: message.into(),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
