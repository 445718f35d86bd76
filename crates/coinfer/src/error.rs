//! The crate's error type: every message names the file (and line) or the argument at fault.

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in `coinfer`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A malformed line of a CSV or TOML file, e.g. `scope.csv, line 7: column 3 (ch1): "x" is not a number`.
    #[error("{file}, line {line}: {message}")]
    Line {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file that cannot be read or written, or that is wrong as a whole (empty, too short).
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// Inconsistent inputs (lengths, channel counts, ranges).
    #[error("{0}")]
    Invalid(String),
    /// From the laser simulator.
    #[error(transparent)]
    Laser(#[from] dfbsa::Error),
    /// From the navigation environment.
    #[error(transparent)]
    Nav(#[from] navsim::NavError),
}

impl Error {
    pub(crate) fn line(file: &str, line: usize, message: impl Into<String>) -> Error {
        Error::Line {
            file: file.into(),
            line,
            message: message.into(),
        }
    }

    pub(crate) fn file(file: &str, message: impl Into<String>) -> Error {
        Error::File {
            file: file.into(),
            message: message.into(),
        }
    }
}
