//! Bounds on what a reader accepts, so that a small hostile file cannot make it allocate or
//! work without end, and the input budget that enforces the byte limit.

use std::io::{self, BufRead, Read};

use super::error::InputOverBudget;
use super::{LimitKind, Position, SceneError};

/// Bounds on what the readers accept. Every limit exceeded is a [`SceneError::Limit`] naming
/// the limit and the line (or byte) where it was crossed.
///
/// The defaults keep a reader's memory within a small multiple of the geometry it returns:
/// a line is buffered only up to `max_line_bytes`, a polygon up to `max_face_vertices`
/// corners, and nothing is reserved from a count in the input beyond what arrives. They are
/// far above every real scene we know (the 871K-triangle Stanford dragon uses 3 % of
/// `max_primitives`); raise them for larger files.
///
/// ```
/// use slicemask_std::scene::{read_obj_with, LimitKind, Limits, SceneError};
///
/// let mut limits = Limits::default();
/// limits.max_face_vertices = 3;
/// let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
/// match read_obj_with(quad.as_bytes(), &limits) {
///     Err(SceneError::Limit { kind: LimitKind::FaceVertices, limit: 3, .. }) => {}
///     other => panic!("{other:?}"),
/// }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Limits {
    /// Longest line of a text format, in bytes including its terminator (and, in OBJ, all the
    /// lines a `\` continuation joins). Default 4 MiB.
    pub max_line_bytes: usize,
    /// Most primitives in a scene (triangles after splitting polygons, spheres, cones).
    /// Default 2^25 (about 1.2 GB of primitives).
    pub max_primitives: usize,
    /// Most vertices in a mesh (OBJ `v` lines, the PLY vertex element). Default 2^25.
    pub max_vertices: usize,
    /// Most corners of one polygon (OBJ `f`, PLY face lists, NFF `p`/`pp`). Default 4096.
    pub max_face_vertices: usize,
    /// Most bytes read from the input, counted after decompression for `.gz` files.
    /// Default 4 GiB.
    pub max_decompressed_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_line_bytes: 4 << 20,
            max_primitives: 1 << 25,
            max_vertices: 1 << 25,
            max_face_vertices: 4096,
            max_decompressed_bytes: 4 << 30,
        }
    }
}

impl Limits {
    /// No limits at all (for trusted input only).
    pub fn unlimited() -> Self {
        Limits {
            max_line_bytes: usize::MAX,
            max_primitives: usize::MAX,
            max_vertices: usize::MAX,
            max_face_vertices: usize::MAX,
            max_decompressed_bytes: u64::MAX,
        }
    }

    /// A [`SceneError::Limit`] for `kind` crossed at `at`.
    pub(crate) fn exceeded(&self, kind: LimitKind, at: Position) -> SceneError {
        let limit = match kind {
            LimitKind::LineBytes => self.max_line_bytes as u64,
            LimitKind::Primitives => self.max_primitives as u64,
            LimitKind::Vertices => self.max_vertices as u64,
            LimitKind::FaceVertices => self.max_face_vertices as u64,
            LimitKind::DecompressedBytes => self.max_decompressed_bytes,
        };
        SceneError::Limit { at, kind, limit }
    }

    /// `Ok` when a scene holding `have` primitives may take `more`.
    pub(crate) fn check_primitives(
        &self,
        have: usize,
        more: usize,
        at: Position,
    ) -> Result<(), SceneError> {
        match have.checked_add(more) {
            Some(total) if total <= self.max_primitives => Ok(()),
            _ => Err(self.exceeded(LimitKind::Primitives, at)),
        }
    }
}

/// A reader that hands out at most `max` bytes of its input and fails (with an
/// [`InputOverBudget`] error) if there is more; it also counts the bytes consumed, which is
/// the offset binary readers report.
pub(crate) struct Budget<R> {
    inner: R,
    consumed: u64,
    max: u64,
}

impl<R: BufRead> Budget<R> {
    pub(crate) fn new(inner: R, max: u64) -> Self {
        Budget {
            inner,
            consumed: 0,
            max,
        }
    }

    /// Bytes consumed so far: the offset of the next byte.
    pub(crate) fn offset(&self) -> u64 {
        self.consumed
    }
}

impl<R: BufRead> Read for Budget<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(out.len());
        out[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl<R: BufRead> BufRead for Budget<R> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        let left = self.max.saturating_sub(self.consumed);
        let max = self.max;
        let available = self.inner.fill_buf()?;
        if left == 0 && !available.is_empty() {
            return Err(io::Error::other(InputOverBudget(max)));
        }
        let n = usize::try_from(left).map_or(available.len(), |l| l.min(available.len()));
        Ok(&available[..n])
    }

    fn consume(&mut self, amount: usize) {
        self.consumed = self.consumed.saturating_add(amount as u64);
        self.inner.consume(amount);
    }
}
