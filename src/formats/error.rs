//! Errors of the particle-file readers.
//!
//! Every error names the file, and where it applies the frame, the byte
//! offset or the line, so that a user can find the bad spot at once.

use std::fmt;
use std::path::PathBuf;

/// Where in a file an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// Byte offset from the start of the data: of the file for a broken
    /// gzip stream, of the inflated data for what is read from it.
    Byte(u64),
    /// One-based line number of a text file.
    Line(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Byte(offset) => write!(f, "at byte {offset}"),
            Location::Line(line) => write!(f, "at line {line}"),
        }
    }
}

/// What went wrong while reading particles.
#[derive(Debug, thiserror::Error)]
pub enum ReadErrorKind {
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error("the file ends early: {needed} more bytes were expected for {what}")]
    Truncated { what: String, needed: u64 },
    #[error("not a {expected} file (starts with {found})")]
    BadMagic {
        expected: &'static str,
        found: String,
    },
    #[error("unsupported: {0}")]
    Unsupported(String),
    #[error("{what}: the file declares {declared} but holds {found}")]
    CountMismatch {
        what: String,
        declared: u64,
        found: u64,
    },
    #[error("{0}")]
    Malformed(String),
    #[error("field `{field}` of particle {particle} is not finite ({value})")]
    NonFinite {
        field: String,
        particle: usize,
        value: f32,
    },
    #[error("duplicate particle id {id} (particles {first} and {second})")]
    DuplicateId {
        id: i64,
        first: usize,
        second: usize,
    },
    #[error(
        "the format of the file is not recognised (known: .bgeo, .bgeo.gz, .vtk, .vtu, .vtp, .ply, .csv, .txt, .xyz)"
    )]
    UnknownFormat,
    #[error("the folder holds no particle files")]
    EmptyFolder,
    #[error("no file matches the pattern")]
    NoMatch,
}

/// A format-level error: what went wrong and where, without the file name.
/// Readers of one format return it; [`ReadError`] adds the path and frame.
#[derive(Debug)]
pub struct FormatError {
    pub location: Option<Location>,
    pub kind: ReadErrorKind,
}

impl FormatError {
    pub fn new(kind: ReadErrorKind) -> Self {
        Self {
            location: None,
            kind,
        }
    }
    pub fn at_byte(offset: usize, kind: ReadErrorKind) -> Self {
        Self {
            location: Some(Location::Byte(offset as u64)),
            kind,
        }
    }
    pub fn at_line(line: usize, kind: ReadErrorKind) -> Self {
        Self {
            location: Some(Location::Line(line)),
            kind,
        }
    }
    pub fn malformed_at_byte(offset: usize, message: impl Into<String>) -> Self {
        Self::at_byte(offset, ReadErrorKind::Malformed(message.into()))
    }
    pub fn malformed_at_line(line: usize, message: impl Into<String>) -> Self {
        Self::at_line(line, ReadErrorKind::Malformed(message.into()))
    }
    pub fn in_file(self, path: impl Into<PathBuf>) -> ReadError {
        ReadError {
            path: path.into(),
            frame: None,
            location: self.location,
            kind: self.kind,
        }
    }
}

impl From<ReadErrorKind> for FormatError {
    fn from(kind: ReadErrorKind) -> Self {
        Self::new(kind)
    }
}

/// An error reading particle input, naming the file and, where known, the
/// frame number and the place in the file.
#[derive(Debug)]
pub struct ReadError {
    pub path: PathBuf,
    /// Frame number as in the file name (e.g. 12 for `ParticleData_Fluid_12.bgeo`).
    pub frame: Option<i64>,
    pub location: Option<Location>,
    pub kind: ReadErrorKind,
}

impl ReadError {
    pub fn new(path: impl Into<PathBuf>, kind: ReadErrorKind) -> Self {
        Self {
            path: path.into(),
            frame: None,
            location: None,
            kind,
        }
    }
    pub fn with_frame(mut self, frame: i64) -> Self {
        self.frame = Some(frame);
        self
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(frame) = self.frame {
            write!(f, ": frame {frame}")?;
        }
        if let Some(location) = self.location {
            write!(f, ": {location}")?;
        }
        write!(f, ": {}", self.kind)
    }
}

/// The message already includes the cause (e.g. the I/O error), so no
/// `source` is given: error chains would print it twice.
impl std::error::Error for ReadError {}
