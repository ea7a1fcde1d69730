//! `validate()`: the paper's consistency check plus the index's own invariants.

use core::fmt;

use crate::index::ObjectId;
use crate::index::{high, low};
use crate::kernel::Kernel;
use crate::layout::Layout;
use crate::storage::RomStorage;
use crate::{BinaryMasks, Storage};

/// What [`BinaryMasks::validate`] found wrong, naming the object and axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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
    /// A summary bit disagrees with its word (set for a zero word, or clear for a
    /// non-zero one).
    Summary {
        /// The mask.
        mask: usize,
        /// The word.
        word: usize,
    },
    /// A coarse summary bit disagrees with its summary word (see
    /// [`crate::storage::coarse_words_per_mask`]).
    CoarseSummary {
        /// The mask.
        mask: usize,
        /// The summary word.
        summary_word: usize,
    },
    /// The id map of curve-ordered ids disagrees with itself or with the live mask.
    IdMap {
        /// The slot (or, for a dangling id, the slot it names).
        slot: usize,
    },
    /// A live object's stored box ([`Options::stored_boxes`](crate::Options::stored_boxes))
    /// is not a valid box, or does not cover the slices its masks hold.
    StoredBox {
        /// The slot.
        slot: usize,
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
            Inconsistency::Summary { mask, word } => {
                write!(f, "summary of mask {mask} is wrong about word {word}")
            }
            Inconsistency::CoarseSummary { mask, summary_word } => write!(
                f,
                "coarse summary of mask {mask} is wrong about summary word {summary_word}"
            ),
            Inconsistency::IdMap { slot } => write!(f, "id map is inconsistent at slot {slot}"),
            Inconsistency::StoredBox { slot } => write!(
                f,
                "the stored box of slot {slot} is invalid or disagrees with its masks"
            ),
            Inconsistency::LenMismatch { recorded, live } => {
                write!(f, "live count {recorded} but {live} live bits")
            }
        }
    }
}

impl core::error::Error for Inconsistency {}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Checks the index: every live object covers one contiguous, non-empty run of slices
    /// on every axis, no mask holds a dead object, every summary bit says exactly whether
    /// its word is non-zero, the live count is right, and stored boxes match the masks.
    /// `O(W · masks)`.
    pub fn validate(&self) -> Result<(), Inconsistency> {
        // Through a read-only view of the words: the checks are compiled once per `D` and
        // kernel, not once per storage type as well (code size on a microcontroller).
        self.read_view().validate_words()
    }
}

impl<const D: usize, K: Kernel> BinaryMasks<D, RomStorage<'_>, K> {
    /// [`BinaryMasks::validate`] proper.
    fn validate_words(&self) -> Result<(), Inconsistency> {
        let live = self.live_mask();
        let counted = live.iter().map(|w| w.count_ones() as usize).sum();
        if counted != self.len {
            return Err(Inconsistency::LenMismatch {
                recorded: self.len,
                live: counted,
            });
        }
        for axis in 0..D {
            for (i, &live_word) in live.iter().enumerate() {
                match self.options.layout {
                    Layout::Slices => self.check_slices(axis, i, live_word)?,
                    Layout::PrefixSuffix => self.check_prefix_suffix(axis, i, live_word)?,
                }
            }
        }
        self.check_summaries()?;
        self.check_id_map()?;
        self.check_stored_boxes()
    }

    /// With stored boxes: every live slot's box is finite, not inverted, and covers exactly
    /// the slices its masks hold.
    fn check_stored_boxes(&self) -> Result<(), Inconsistency> {
        if !self.options.stored_boxes {
            return Ok(());
        }
        for slot in self.slots() {
            let agrees = self
                .slot_box(slot)
                .and_then(|b| self.grid.cover(&b).ok())
                .is_some_and(|range| range == self.cells_of_live(slot as ObjectId));
            if !agrees {
                return Err(Inconsistency::StoredBox { slot });
            }
        }
        Ok(())
    }

    /// With curve ids: every live slot names an id that names it back, and no id names a
    /// free slot.
    fn check_id_map(&self) -> Result<(), Inconsistency> {
        if !self.options.curve_ids {
            return Ok(());
        }
        let all = self.id_map();
        let map = all.get(..self.capacity()).unwrap_or(all);
        for (slot, &w) in map.iter().enumerate() {
            let id = low(w);
            let live = crate::index::bit(self.live_mask(), slot);
            let names_back = map
                .get(id as usize)
                .is_some_and(|&v| high(v) as usize == slot);
            // A free slot's low half is only a hint (a free id for the next insert, checked
            // there), so only live slots must name an id that names them back.
            if live && (id == u32::MAX || !names_back) {
                return Err(Inconsistency::IdMap { slot });
            }
            let back = high(w);
            if back != u32::MAX
                && (map
                    .get(back as usize)
                    .is_none_or(|&v| low(v) as usize != slot)
                    || !crate::index::bit(self.live_mask(), back as usize))
            {
                return Err(Inconsistency::IdMap {
                    slot: back as usize,
                });
            }
        }
        Ok(())
    }

    /// Word `i` of every slice of `axis`: no ghosts, no gaps, every live object covered.
    fn check_slices(&self, axis: usize, i: usize, live: u64) -> Result<(), Inconsistency> {
        let (mut union, mut ended, mut prev) = (0u64, 0u64, 0u64);
        for slice in 0..self.grid.slices()[axis] {
            let cur = word_at(self.mask(self.low_mask_index(axis, slice)), i);
            let ghost = cur & !live;
            flag(ghost, i, |object| Inconsistency::Ghost {
                object,
                axis,
                slice,
            })?;
            let gap = ended & cur;
            flag(gap, i, |object| Inconsistency::Gap {
                object,
                axis,
                slice,
            })?;
            ended |= prev & !cur;
            prev = cur;
            union |= cur;
        }
        uncovered(live & !union, i, axis)
    }

    /// Word `i` of the prefix masks (only growing with `s`) and suffix masks (only
    /// shrinking): no ghosts, and every live object in some `H[s] & L[s]`.
    fn check_prefix_suffix(&self, axis: usize, i: usize, live: u64) -> Result<(), Inconsistency> {
        let m = self.grid.slices()[axis];
        let (mut covered, mut prev_low, mut prev_high) = (0u64, 0u64, !0u64);
        for slice in 0..m {
            let low = word_at(self.mask(self.low_mask_index(axis, slice)), i);
            let high = word_at(self.mask(self.high_mask_index(axis, slice)), i);
            let ghost = (low | high) & !live;
            flag(ghost, i, |object| Inconsistency::Ghost {
                object,
                axis,
                slice,
            })?;
            // An object leaving L, or entering H, after the first slice breaks its run.
            let broken = (prev_low & !low) | (high & !prev_high);
            flag(broken, i, |object| Inconsistency::Gap {
                object,
                axis,
                slice,
            })?;
            covered |= low & high;
            (prev_low, prev_high) = (low, high);
        }
        uncovered(live & !covered, i, axis)
    }

    fn check_summaries(&self) -> Result<(), Inconsistency> {
        if !self.options.summaries {
            return Ok(());
        }
        let cw = self.coarse_words_per_mask();
        for mask in 0..self.mask_count() {
            let summary = self.summary(mask);
            if let Some(word) = wrong_summary_bit(self.mask(mask), summary) {
                return Err(Inconsistency::Summary { mask, word });
            }
            if cw > 0 {
                let coarse = crate::storage::block(self.storage.parts().coarse, mask, cw);
                if let Some(summary_word) = wrong_summary_bit(summary, coarse) {
                    return Err(Inconsistency::CoarseSummary { mask, summary_word });
                }
            }
        }
        Ok(())
    }
}

/// The first bit of `bits` (the summary of `words`) that does not say whether its word is
/// non-zero, `words.len()` for a bit set past the last word, or `None`.
fn wrong_summary_bit(words: &[u64], bits: &[u64]) -> Option<usize> {
    let mut by_word = words.iter().enumerate();
    if let Some((i, _)) = by_word.find(|&(i, &w)| crate::index::bit(bits, i) != (w != 0)) {
        return Some(i);
    }
    let tail = bits.len().saturating_mul(64).saturating_sub(words.len());
    let last = bits.last().copied().unwrap_or(0);
    ((1..64).contains(&tail) && last >> (64 - tail) != 0).then_some(words.len())
}

/// Word `i` of `words`, zero past the end (a mask is never shorter than the live mask in
/// an index that opened, but a zero costs nothing and cannot panic).
#[inline(always)]
fn word_at(words: &[u64], i: usize) -> u64 {
    words.get(i).copied().unwrap_or(0)
}

fn first(bits: u64, i: usize) -> ObjectId {
    (64usize.wrapping_mul(i) + bits.trailing_zeros() as usize) as ObjectId
}

fn uncovered(bits: u64, i: usize, axis: usize) -> Result<(), Inconsistency> {
    flag(bits, i, |object| Inconsistency::Uncovered { object, axis })
}

/// `Err` naming the first object of word `i` that `bits` flags, if it flags any.
fn flag(
    bits: u64,
    i: usize,
    inconsistency: impl FnOnce(ObjectId) -> Inconsistency,
) -> Result<(), Inconsistency> {
    match bits {
        0 => Ok(()),
        _ => Err(inconsistency(first(bits, i))),
    }
}
