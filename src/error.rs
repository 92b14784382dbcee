//! One error type for the whole library: a damaged file is a `Parse` error that names the file, the place
//! (byte offset or line) and what was expected; a file that would need absurd memory is a `Limit` error,
//! never an abort. The command line prints an error's `Display` as its one line on stderr.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Byte offset from the start of the file.
    Byte(u64),
    /// 1-based line number (text formats), with an optional 1-based column.
    Line(usize),
    /// The file as a whole (e.g. its size).
    Whole,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Byte(b) => write!(f, "byte {b}"),
            Place::Line(l) => write!(f, "line {l}"),
            Place::Whole => write!(f, "file"),
        }
    }
}

/// Everything that can go wrong reading, converting or writing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file is not what its format says it must be.
    #[error("{}: {place}: {message}", file.display())]
    Parse { file: PathBuf, place: Place, message: String },
    /// The file asks for more than it can hold (a frame count past its length, ...).
    #[error("{}: {place}: {message}", file.display())]
    Limit { file: PathBuf, place: Place, message: String },
    /// A valid file (or request) this program does not handle.
    #[error("{}: unsupported: {message}", file.display())]
    Unsupported { file: PathBuf, message: String },
    /// The operating system refused.
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    /// A request that does not fit the data (a bad option value, an empty take to segment, ...).
    #[error("{0}")]
    Invalid(String),
    /// A take that holds nothing the analysis can use: no body to segment (no skeleton, no markers, or
    /// none that moves), no frames. A converter writes such a take without annotation.
    #[error("{0}")]
    NothingToSegment(String),
}

impl Error {
    /// A parse error at a byte offset.
    pub fn at_byte(file: &Path, offset: u64, message: impl Into<String>) -> Self {
        Error::Parse { file: file.to_path_buf(), place: Place::Byte(offset), message: message.into() }
    }

    /// A parse error at a line.
    pub fn at_line(file: &Path, line: usize, message: impl Into<String>) -> Self {
        Error::Parse { file: file.to_path_buf(), place: Place::Line(line), message: message.into() }
    }

    /// A limit error (absurd size) at a byte offset.
    pub fn limit(file: &Path, offset: u64, message: impl Into<String>) -> Self {
        Error::Limit { file: file.to_path_buf(), place: Place::Byte(offset), message: message.into() }
    }

    /// An I/O error on a path.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), source }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
