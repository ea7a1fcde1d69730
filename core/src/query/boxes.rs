//! Candidates of a box, at slice granularity: on each axis the objects covering one of the
//! slices the box covers, ANDed over the axes; [`Candidates::exact`] adds the exact box
//! test (the paper's `DET_TEST`).

use super::{BoxSource, Candidates};
use crate::index::{IdMap, ObjectId};
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The candidates of box `query` at slice granularity: every object whose slices meet
    /// the query's on every axis. [`Candidates::exact`] keeps those whose box overlaps it.
    #[inline(always)]
    pub fn overlapping(&self, query: &Aabb<D>) -> Result<Candidates<'_, D, S, K>, Error> {
        let range = self.grid.cover(query)?;
        Ok(Candidates::of_box(self, range, *query))
    }

    /// `Ok` if `dst` has exactly `W` words.
    pub(crate) fn check_out_len(&self, dst: &[u64]) -> Result<(), Error> {
        if dst.len() == self.words_per_mask() {
            Ok(())
        } else {
            Err(Error::BufferSize {
                expected: self.words_per_mask(),
                got: dst.len(),
            })
        }
    }
}

/// An index's stored boxes ([`Options::stored_boxes`](crate::Options::stored_boxes)), as a
/// [`BoxSource`] for [`Candidates::exact`] and [`Pairs::exact`](super::Pairs::exact): the
/// exact test then reads the boxes by slot, next to the candidate words, and tests a whole
/// word's candidates at a time. Pass an index's boxes to that index's queries only (another
/// index's slots name other objects).
#[derive(Clone, Copy, Debug)]
pub struct StoredBoxes<'i, const D: usize> {
    /// The faces, 64 slots (one word) per lane array: word `i`'s lower faces on each
    /// axis, then its upper faces, at lanes `2D · i ..` (see [`crate::storage`]; short
    /// if the storage is, which `open` rules out).
    lanes: &'i [[f32; 64]],
    live: &'i [u64],
    /// The id map, `None` when ids are slots.
    ids: Option<IdMap<'i>>,
}

/// The 64 lower (or upper) faces of one word's slots on one axis.
type Lanes<'a> = &'a [f32; 64];

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The boxes this index keeps, for `.exact(index.boxes()?)`; [`Error::NoStoredBoxes`]
    /// without [`Options::stored_boxes`](crate::Options::stored_boxes).
    pub fn boxes(&self) -> Result<StoredBoxes<'_, D>, Error> {
        if !self.options.stored_boxes {
            return Err(Error::NoStoredBoxes);
        }
        let floats = self.storage.boxes();
        let n = self.options.box_floats(D, self.words_per_mask());
        Ok(StoredBoxes {
            lanes: floats.get(..n).unwrap_or(floats).as_chunks::<64>().0,
            live: self.live_mask(),
            ids: self.options.curve_ids.then(|| self.ids_map()),
        })
    }

    /// The boxes for `.exact(..)`: this index's own when it keeps them (the automatic
    /// configuration does for large scenes), else `given` (box `id` at index `id`). For
    /// code that takes whatever configuration the chooser picked: the exact test reads
    /// the faster source without the caller asking which one it is.
    #[inline]
    pub fn boxes_or<'a>(&'a self, given: &'a [Aabb<D>]) -> ExactBoxes<'a, D> {
        match self.boxes() {
            Ok(stored) => ExactBoxes::Stored(stored),
            Err(_) => ExactBoxes::Given(given),
        }
    }
}

/// The boxes an exact test reads, from [`BinaryMasks::boxes_or`]: an index's stored boxes
/// or a caller's slice.
#[derive(Clone, Copy, Debug)]
pub enum ExactBoxes<'a, const D: usize> {
    /// The index's own boxes, by slot.
    Stored(StoredBoxes<'a, D>),
    /// The caller's boxes, by id.
    Given(&'a [Aabb<D>]),
}

impl<const D: usize> BoxSource<D> for ExactBoxes<'_, D> {
    #[inline]
    fn overlaps(&self, id: ObjectId, query: &Aabb<D>) -> bool {
        match self {
            ExactBoxes::Stored(stored) => stored.overlaps(id, query),
            ExactBoxes::Given(given) => given.overlaps(id, query),
        }
    }

    #[inline]
    fn get(&self, id: ObjectId) -> Option<Aabb<D>> {
        match self {
            ExactBoxes::Stored(stored) => stored.get(id),
            ExactBoxes::Given(given) => BoxSource::get(given, id),
        }
    }

    #[inline(always)]
    fn stored(&self) -> Option<StoredBoxes<'_, D>> {
        match self {
            ExactBoxes::Stored(stored) => Some(*stored),
            ExactBoxes::Given(_) => None,
        }
    }

    #[inline(always)]
    fn by_id(&self) -> Option<&[Aabb<D>]> {
        match self {
            ExactBoxes::Stored(_) => None,
            ExactBoxes::Given(given) => Some(given),
        }
    }
}

impl<const D: usize> StoredBoxes<'_, D> {
    /// The live slot of object `id`.
    #[inline]
    fn slot_of(&self, id: ObjectId) -> Option<usize> {
        let slot = match &self.ids {
            Some(map) => map.slot_of(id)?,
            None => id as usize,
        };
        crate::index::bit(self.live, slot).then_some(slot)
    }

    /// The faces of word `word`'s 64 slots on `axis`, lower (`side = 0`) or upper (`1`);
    /// `None` past the storage.
    #[inline(always)]
    fn lanes(&self, side: usize, axis: usize, word: usize) -> Option<Lanes<'_>> {
        self.lanes
            .get(crate::storage::box_lane(D, word, side, axis))
    }

    /// The bits of `word` (candidate word `index`: slots `64 · index ..`) whose stored box
    /// overlaps `query`. The faces are read as 64-lane arrays once per word, so the test
    /// per candidate is `2·D` compares without a bounds check or a branch.
    #[inline(always)]
    pub(crate) fn filter_word(&self, word: u64, index: usize, query: &Aabb<D>) -> u64 {
        if word == 0 {
            return 0;
        }
        let mut lo: [Lanes<'_>; D] = [&NO_LANES; D];
        let mut hi: [Lanes<'_>; D] = [&NO_LANES; D];
        for axis in 0..D {
            match (self.lanes(0, axis, index), self.lanes(1, axis, index)) {
                (Some(l), Some(h)) => (lo[axis], hi[axis]) = (l, h),
                _ => return 0,
            }
        }
        let mut out = 0u64;
        let mut bits = word;
        while bits != 0 {
            let bit = bits.trailing_zeros() as usize & 63;
            let mut hit = true;
            for axis in 0..D {
                hit &= (lo[axis][bit] <= query.hi[axis]) & (hi[axis][bit] >= query.lo[axis]);
            }
            out |= u64::from(hit) << bit;
            bits &= bits - 1;
        }
        out
    }

    /// The stored box of slot `slot`.
    #[inline]
    pub(crate) fn slot_box(&self, slot: usize) -> Option<Aabb<D>> {
        let (word, bit) = (slot / 64, slot % 64);
        let mut b = Aabb::new([0.0; D], [0.0; D]);
        for axis in 0..D {
            b.lo[axis] = self.lanes(0, axis, word)?[bit];
            b.hi[axis] = self.lanes(1, axis, word)?[bit];
        }
        Some(b)
    }

    /// Whether slot `slot`'s stored box overlaps `query`.
    #[inline]
    pub(crate) fn slot_overlaps(&self, slot: usize, query: &Aabb<D>) -> bool {
        self.filter_word(1u64 << (slot % 64), slot / 64, query) != 0
    }
}

/// Lanes for an axis not yet read (never used: every axis is read before the test).
static NO_LANES: [f32; 64] = [0.0; 64];

impl<const D: usize> BoxSource<D> for StoredBoxes<'_, D> {
    #[inline]
    fn overlaps(&self, id: ObjectId, query: &Aabb<D>) -> bool {
        self.slot_of(id)
            .is_some_and(|slot| self.slot_overlaps(slot, query))
    }

    #[inline]
    fn get(&self, id: ObjectId) -> Option<Aabb<D>> {
        self.slot_box(self.slot_of(id)?)
    }

    #[inline(always)]
    fn stored(&self) -> Option<StoredBoxes<'_, D>> {
        Some(*self)
    }
}
