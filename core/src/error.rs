//! The one error type: every bad input names what was wrong, and leaves the index as it was.

use core::fmt;

use crate::ray::RayError;

/// What was wrong with a call. Every fallible operation checks all of its input before it
/// changes anything, so on `Err` the index is exactly as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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
    /// A caller's buffer that must have one exact length has another (a result mask of
    /// `W` words, a buffer for a given storage shape, the ray buffers).
    BufferSize {
        /// The length needed.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A buffer for [`BufferStorage::new`](crate::storage::BufferStorage::new) that is not
    /// `W · unit` words for any `W` from 1 to [`MAX_WORDS`](crate::storage::MAX_WORDS).
    BufferNotMultiple {
        /// Words per `W`: one live word plus one word per mask.
        unit: usize,
        /// The length given.
        got: usize,
    },
    /// A storage whose words per mask `W` is 0 or above
    /// [`MAX_WORDS`](crate::storage::MAX_WORDS) (ids must fit in `u32`).
    WordsPerMask {
        /// The `W` of the storage.
        words: usize,
    },
    /// A storage whose live mask is not `W` words long.
    LiveMaskLength {
        /// `W`, the words per mask.
        expected: usize,
        /// The live mask's length.
        got: usize,
    },
    /// A storage with fewer summary words than the grid and options need.
    SummaryWords {
        /// Summary words needed (`ceil(W/64)` per mask).
        needed: usize,
        /// Summary words the storage has.
        got: usize,
    },
    /// A storage with fewer id-map words than curve ids need (`64 · W`).
    IdMapWords {
        /// Id-map words needed.
        needed: usize,
        /// Id-map words the storage has.
        got: usize,
    },
    /// Stored boxes were asked for ([`Options::stored_boxes`](crate::Options::stored_boxes))
    /// but the storage has room for fewer than `2 · D · 64 · W` floats.
    BoxFloats {
        /// Floats needed.
        needed: usize,
        /// Floats the storage has.
        got: usize,
    },
    /// [`BinaryMasks::boxes`](crate::BinaryMasks::boxes) on an index built without
    /// [`Options::stored_boxes`](crate::Options::stored_boxes).
    NoStoredBoxes,
    /// A slice of boxes that has no box for a live object (`boxes[id]` is object `id`'s).
    MissingBox {
        /// The live object without a box.
        id: u32,
        /// The number of boxes given.
        boxes: usize,
    },
    /// The id map of curve-ordered ids has no free id although a slot is free: only storage
    /// reopened from corrupt words does that ([`BinaryMasks::validate`](crate::BinaryMasks::validate)
    /// names the slot).
    CorruptIdMap,
    /// The grid has more cells (the product of its slices) than a `u64`, or this
    /// machine's `usize`, can count: a structure with one entry per cell cannot exist.
    TooManyCells,
    /// Memory for a structure of a user-given size could not be reserved.
    AllocationFailed {
        /// The bytes asked for (saturated at `usize::MAX`).
        bytes: usize,
    },
    /// A bad ray.
    Ray(RayError),
}

impl From<RayError> for Error {
    fn from(e: RayError) -> Self {
        Error::Ray(e)
    }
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
            Error::BufferSize { expected, got } => {
                write!(f, "buffer holds {got} words, needs exactly {expected}")
            }
            Error::BufferNotMultiple { unit, got } => write!(
                f,
                "buffer holds {got} words, needs W·{unit} words for some W from 1 to {}",
                crate::storage::MAX_WORDS
            ),
            Error::WordsPerMask { words } => write!(
                f,
                "storage has {words} words per mask, needs 1 to {}",
                crate::storage::MAX_WORDS
            ),
            Error::LiveMaskLength { expected, got } => write!(
                f,
                "storage live mask holds {got} words, needs {expected} (one per mask word)"
            ),
            Error::SummaryWords { needed, got } => write!(
                f,
                "storage holds {got} summary words, the grid and options need at least {needed}"
            ),
            Error::IdMapWords { needed, got } => write!(
                f,
                "storage holds {got} id-map words, curve ids need at least {needed}"
            ),
            Error::BoxFloats { needed, got } => write!(
                f,
                "storage holds {got} box floats, stored boxes need at least {needed}"
            ),
            Error::NoStoredBoxes => {
                write!(f, "the index keeps no boxes (Options::stored_boxes is off)")
            }
            Error::MissingBox { id, boxes } => write!(
                f,
                "object {id} is live but only {boxes} boxes were given (boxes[id] is its box)"
            ),
            Error::CorruptIdMap => write!(
                f,
                "id map has no free id although a slot is free (corrupt storage; see validate())"
            ),
            Error::Ray(e) => write!(f, "{e}"),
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

impl core::error::Error for Error {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Error::Ray(e) => Some(e),
            _ => None,
        }
    }
}
