//! The error every reader returns.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Where in a file something was found: a 1-based line of a text format, or a 0-based byte
/// offset in binary data (binary PLY bodies, binary STL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Position {
    /// A 1-based line number.
    Line(usize),
    /// A 0-based byte offset from the start of the (decompressed) input.
    Byte(u64),
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Position::Line(n) => write!(f, "line {n}"),
            Position::Byte(n) => write!(f, "byte {n}"),
        }
    }
}

/// Which reader limit an input exceeded (see [`Limits`](super::Limits)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LimitKind {
    /// [`Limits::max_line_bytes`](super::Limits::max_line_bytes).
    LineBytes,
    /// [`Limits::max_primitives`](super::Limits::max_primitives).
    Primitives,
    /// [`Limits::max_vertices`](super::Limits::max_vertices).
    Vertices,
    /// [`Limits::max_face_vertices`](super::Limits::max_face_vertices).
    FaceVertices,
    /// [`Limits::max_decompressed_bytes`](super::Limits::max_decompressed_bytes).
    DecompressedBytes,
}

impl LimitKind {
    /// The limit's name as the command line spells its flag (`max-line-bytes`, ...).
    pub fn flag(self) -> &'static str {
        match self {
            LimitKind::LineBytes => "max-line-bytes",
            LimitKind::Primitives => "max-primitives",
            LimitKind::Vertices => "max-vertices",
            LimitKind::FaceVertices => "max-face-vertices",
            LimitKind::DecompressedBytes => "max-decompressed-bytes",
        }
    }
}

/// What went wrong while reading a scene. Line numbers are 1-based.
#[derive(Debug)]
#[non_exhaustive]
pub enum SceneError {
    /// The underlying reader failed (including a corrupt gzip stream).
    Io(io::Error),
    /// The text does not follow the format.
    Parse {
        /// Line of the offending text.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// A face refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Line of the face.
        line: usize,
        /// The index as written in the file (OBJ indices are 1-based or negative, PLY 0-based).
        index: i64,
        /// How many vertices were available.
        vertices: usize,
    },
    /// The file is valid but uses something these readers do not handle (binary PLY, an
    /// unknown file extension, ...).
    Unsupported {
        /// What is not supported.
        message: String,
    },
    /// A coordinate or radius is NaN or infinite, or a primitive's box overflows `f32`.
    NonFinite {
        /// Line of the value.
        line: usize,
    },
    /// The input exceeds one of the reader's [`Limits`](super::Limits).
    Limit {
        /// Where the limit was crossed.
        at: Position,
        /// Which limit.
        kind: LimitKind,
        /// The limit's value.
        limit: u64,
    },
    /// Binary data (a binary PLY body or a binary STL file) is malformed.
    Binary {
        /// Offset of the offending value.
        at: Position,
        /// What was wrong.
        message: String,
    },
    /// An error while reading the file `path` (from [`read_path`](super::read_path)).
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong in it.
        error: Box<SceneError>,
    },
}

impl SceneError {
    /// The error without the file it happened in: `self` unless this is [`SceneError::File`].
    pub fn inner(&self) -> &SceneError {
        match self {
            SceneError::File { error, .. } => error.inner(),
            other => other,
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Io(e) => write!(f, "I/O error: {e}"),
            SceneError::Parse { line, message } => write!(f, "line {line}: {message}"),
            SceneError::IndexOutOfRange {
                line,
                index,
                vertices,
            } => write!(
                f,
                "line {line}: vertex index {index} out of range ({vertices} vertices available)"
            ),
            SceneError::Unsupported { message } => write!(f, "unsupported: {message}"),
            SceneError::NonFinite { line } => {
                write!(
                    f,
                    "line {line}: non-finite value (NaN, infinity or overflow)"
                )
            }
            SceneError::Limit { at, kind, limit } => write!(
                f,
                "{at}: input exceeds the reader limit {} = {limit} (raise it with --{})",
                kind.flag().replace('-', "_"),
                kind.flag()
            ),
            SceneError::Binary { at, message } => write!(f, "{at}: {message}"),
            SceneError::File { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneError::Io(e) => Some(e),
            SceneError::File { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}

impl From<io::Error> for SceneError {
    fn from(e: io::Error) -> Self {
        // The input budget reports itself through `io::Error`; turn it back into its type.
        if let Some(over) = e
            .get_ref()
            .and_then(|inner| inner.downcast_ref::<InputOverBudget>())
        {
            return SceneError::Limit {
                at: Position::Byte(over.0),
                kind: LimitKind::DecompressedBytes,
                limit: over.0,
            };
        }
        SceneError::Io(e)
    }
}

/// The payload of the `io::Error` a [`Budget`](super::lines::Budget) returns once the input
/// is longer than its limit (the limit in bytes).
#[derive(Debug)]
pub(crate) struct InputOverBudget(pub(crate) u64);

impl fmt::Display for InputOverBudget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "input longer than {} bytes", self.0)
    }
}

impl std::error::Error for InputOverBudget {}
