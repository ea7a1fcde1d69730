//! The error every reader returns.

use std::fmt;
use std::io;

/// What went wrong while reading a scene. Line numbers are 1-based.
#[derive(Debug)]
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
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for SceneError {
    fn from(e: io::Error) -> Self {
        SceneError::Io(e)
    }
}
