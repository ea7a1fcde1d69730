//! The one error type: every bad input names what was wrong, and leaves the index as it was.

use core::fmt;

/// What was wrong with a call. Every fallible operation checks all of its input before it
/// changes anything, so on `Err` the index is exactly as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A coordinate is NaN or infinite.
    NonFinite {
        /// The axis of the bad coordinate.
        axis: usize,
    },
    /// A box has `lo > hi` on an axis.
    InvertedBox {
        /// The first axis where `lo > hi`.
        axis: usize,
    },
    /// A domain with `lo >= hi` on an axis.
    EmptyDomain {
        /// The degenerate axis.
        axis: usize,
    },
    /// An axis with zero subdivisions.
    ZeroSubdivisions {
        /// The axis.
        axis: usize,
    },
    /// More subdivisions than the storage, or the format, holds.
    TooManySubdivisions {
        /// The axis.
        axis: usize,
        /// What was asked for.
        requested: usize,
        /// The most this storage allows on this axis.
        max: usize,
    },
    /// Every object slot is taken.
    CapacityExhausted {
        /// The number of objects the index holds.
        capacity: usize,
    },
    /// The id does not name a live object (never issued, or already removed).
    UnknownId {
        /// The id.
        id: u32,
    },
    /// A cell index past the grid's last slice.
    CellOutOfRange {
        /// The axis.
        axis: usize,
        /// The index given.
        index: u32,
        /// The number of slices on that axis.
        slices: u32,
    },
    /// A caller-provided buffer of the wrong length.
    BufferSize {
        /// A length that fits (the buffer must be a multiple of it, see the constructor).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The grid has more cells (the product of its slices) than a `u64`, or this
    /// machine's `usize`, can count: a structure with one entry per cell cannot exist.
    TooManyCells,
    /// Memory for a structure of a user-given size could not be reserved.
    AllocationFailed {
        /// The bytes asked for (saturated at `usize::MAX`).
        bytes: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { axis } => write!(f, "coordinate on axis {axis} is NaN or infinite"),
            Error::InvertedBox { axis } => write!(f, "box is inverted on axis {axis} (lo > hi)"),
            Error::EmptyDomain { axis } => {
                write!(
                    f,
                    "grid domain is empty on axis {axis} (needs lo < hi, both finite)"
                )
            }
            Error::ZeroSubdivisions { axis } => write!(f, "axis {axis} has zero subdivisions"),
            Error::TooManySubdivisions {
                axis,
                requested,
                max,
            } => write!(
                f,
                "axis {axis} asks for {requested} subdivisions, at most {max} fit"
            ),
            Error::CapacityExhausted { capacity } => {
                write!(
                    f,
                    "capacity exhausted: all {capacity} object slots are in use"
                )
            }
            Error::UnknownId { id } => write!(f, "object id {id} is not live"),
            Error::CellOutOfRange {
                axis,
                index,
                slices,
            } => write!(
                f,
                "cell index {index} on axis {axis} is out of range (the axis has {slices} slices)"
            ),
            Error::BufferSize { expected, got } => write!(
                f,
                "buffer holds {got} words, needs a positive multiple of {expected}"
            ),
            Error::TooManyCells => write!(
                f,
                "the grid has more cells than a u64 (or this machine's usize) can count"
            ),
            Error::AllocationFailed { bytes } => {
                write!(f, "could not reserve {bytes} bytes of memory")
            }
        }
    }
}

impl core::error::Error for Error {}
