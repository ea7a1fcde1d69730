//! `validate()`: the paper's consistency check plus the index's own invariants.

use core::fmt;

use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{BinaryMasks, Storage};

/// What [`BinaryMasks::validate`] found wrong, naming the object and axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inconsistency {
    /// A live object is in no slice of this axis (the paper's check: the OR of the axis's
    /// slices must cover every object).
    Uncovered {
        /// The object.
        object: ObjectId,
        /// The axis.
        axis: usize,
    },
    /// A slice holds an object that is not live.
    Ghost {
        /// The object.
        object: ObjectId,
        /// The axis.
        axis: usize,
        /// The slice holding it.
        slice: u32,
    },
    /// An object's slices on an axis are not one contiguous run, as a box's must be.
    Gap {
        /// The object.
        object: ObjectId,
        /// The axis.
        axis: usize,
        /// The slice where the object reappears after a gap.
        slice: u32,
    },
    /// The live count kept does not match the live mask.
    LenMismatch {
        /// The count kept.
        recorded: usize,
        /// Bits set in the live mask.
        live: usize,
    },
}

impl fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Inconsistency::Uncovered { object, axis } => {
                write!(f, "object {object} is in no slice of axis {axis}")
            }
            Inconsistency::Ghost { object, axis, slice } => {
                write!(f, "slice {slice} of axis {axis} holds object {object}, which is not live")
            }
            Inconsistency::Gap { object, axis, slice } => write!(
                f,
                "object {object} has a gap in its slices on axis {axis}, reappearing at slice {slice}"
            ),
            Inconsistency::LenMismatch { recorded, live } => {
                write!(f, "live count {recorded} but {live} live bits")
            }
        }
    }
}

impl core::error::Error for Inconsistency {}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Checks the index: every live object covers one contiguous run of slices on every
    /// axis, no slice holds a dead object, and the live count is right. `O(W · total slices)`.
    pub fn validate(&self) -> Result<(), Inconsistency> {
        let live = self.live_mask();
        let counted = live.iter().map(|w| w.count_ones() as usize).sum();
        if counted != self.len {
            return Err(Inconsistency::LenMismatch {
                recorded: self.len,
                live: counted,
            });
        }
        let first = |bits: u64, i: usize| (64 * i + bits.trailing_zeros() as usize) as ObjectId;
        for axis in 0..D {
            for (i, &live_word) in live.iter().enumerate() {
                let (mut union, mut ended, mut prev) = (0u64, 0u64, 0u64);
                for slice in 0..self.grid.slices()[axis] {
                    let cur = self.mask(axis, slice)[i];
                    let ghost = cur & !live_word;
                    if ghost != 0 {
                        let object = first(ghost, i);
                        return Err(Inconsistency::Ghost {
                            object,
                            axis,
                            slice,
                        });
                    }
                    let gap = ended & cur;
                    if gap != 0 {
                        let object = first(gap, i);
                        return Err(Inconsistency::Gap {
                            object,
                            axis,
                            slice,
                        });
                    }
                    ended |= prev & !cur;
                    prev = cur;
                    union |= cur;
                }
                let uncovered = live_word & !union;
                if uncovered != 0 {
                    let object = first(uncovered, i);
                    return Err(Inconsistency::Uncovered { object, axis });
                }
            }
        }
        Ok(())
    }
}
