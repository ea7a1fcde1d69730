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
/// exact test then reads the boxes by slot, a whole candidate word at a time, with no id
/// lookup. Pass an index's boxes to that index's queries only (another index's slots name
/// other objects).
#[derive(Clone, Copy, Debug)]
pub struct StoredBoxes<'i, const D: usize> {
    /// The faces, `2D` floats a slot: lower faces, then upper (see [`crate::storage`];
    /// short if the storage is, which `open` rules out).
    floats: &'i [f32],
    live: &'i [u64],
    /// The id map, `None` when ids are slots.
    ids: Option<IdMap<'i>>,
}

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
            floats: floats.get(..n).unwrap_or(floats),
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

    /// Slot `slot`'s lower and upper faces; `None` past the storage.
    #[inline(always)]
    fn faces(&self, slot: usize) -> Option<(&[f32; D], &[f32; D])> {
        faces_at(self.floats, slot)
    }

    /// The bits of `word` (candidate word `index`: slots `64 · index ..`) whose stored box
    /// overlaps `query`. The word's boxes are bounds-checked once, as one block, so the
    /// test per candidate is one read of `2·D` neighbouring floats and `2·D` compares,
    /// without a branch.
    #[inline(always)]
    pub(crate) fn filter_word(&self, word: u64, index: usize, query: &Aabb<D>) -> u64 {
        self.filter_word_by(word, index, |lo, hi| faces_meet((lo, hi), query))
    }

    /// [`Self::filter_word`] by [`Aabb::intersects_in_lanes`]: for a `query` read from
    /// memory nobody just wrote (the pair pass's own box), not a query held in a struct
    /// the caller just filled (see there).
    #[cfg(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_arch = "aarch64", target_feature = "neon")
    ))]
    #[inline(always)]
    pub(crate) fn filter_word_in_lanes(&self, word: u64, index: usize, query: &Aabb<D>) -> u64 {
        self.filter_word_by(word, index, |lo, hi| {
            Aabb::new(*lo, *hi).intersects_in_lanes(query)
        })
    }

    /// The bits of `word` whose stored faces pass `meets`.
    #[inline(always)]
    fn filter_word_by(
        &self,
        word: u64,
        index: usize,
        meets: impl Fn(&[f32; D], &[f32; D]) -> bool,
    ) -> u64 {
        // Empty past the storage: no face is found there, so no bit is kept.
        let block = crate::storage::block(self.floats, index, crate::storage::box_floats(D, 1));
        let mut out = 0u64;
        let mut bits = word;
        // A whole word's boxes (always, but past a short storage): every slot's faces in
        // range by the length alone, so the loop has no bounds check.
        let full = block.len() == 128 * D;
        while bits != 0 {
            let bit = bits.trailing_zeros() & 63;
            let hit = if full {
                let (lo, hi) = whole_word_faces(block, bit as usize);
                meets(&lo, &hi)
            } else {
                faces_at(block, bit as usize).is_some_and(|(lo, hi)| meets(lo, hi))
            };
            out |= u64::from(hit) << bit;
            bits &= bits - 1;
        }
        out
    }

    /// Without vectors the lanes are the scalar test: one copy of the loop.
    #[cfg(not(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_arch = "aarch64", target_feature = "neon")
    )))]
    #[inline(always)]
    pub(crate) fn filter_word_in_lanes(&self, word: u64, index: usize, query: &Aabb<D>) -> u64 {
        self.filter_word(word, index, query)
    }

    /// The stored box of slot `slot`.
    #[inline]
    pub(crate) fn slot_box(&self, slot: usize) -> Option<Aabb<D>> {
        let (lo, hi) = self.faces(slot)?;
        Some(Aabb::new(*lo, *hi))
    }

    /// Whether slot `slot`'s stored box overlaps `query`.
    #[inline]
    pub(crate) fn slot_overlaps(&self, slot: usize, query: &Aabb<D>) -> bool {
        self.faces(slot).is_some_and(|f| faces_meet(f, query))
    }
}

/// Slot `slot`'s lower and upper faces among stored-box floats `floats` (see
/// [`crate::storage`]); `None` past their end.
#[inline(always)]
fn faces_at<const D: usize>(floats: &[f32], slot: usize) -> Option<(&[f32; D], &[f32; D])> {
    let rest = floats.get(crate::storage::box_float_at(D, slot, 0, 0)..)?;
    let (lo, rest) = rest.split_first_chunk::<D>()?;
    Some((lo, rest.first_chunk::<D>()?))
}

/// Slot `bit`'s faces in `block`, a whole word's stored-box floats (`128·D`, `bit < 64`):
/// every read in range by the length alone, so the compiler drops the bounds checks
/// (`faces_at` keeps two a candidate).
#[inline(always)]
fn whole_word_faces<const D: usize>(block: &[f32], bit: usize) -> ([f32; D], [f32; D]) {
    let at = 2 * D * (bit & 63);
    let face = |k: usize| block.get(at + k).copied().unwrap_or(0.0);
    (
        core::array::from_fn(face),
        core::array::from_fn(|k| face(D + k)),
    )
}

/// Whether faces `(lo, hi)` meet `query`: every compare made, no branch.
#[inline(always)]
fn faces_meet<const D: usize>((lo, hi): (&[f32; D], &[f32; D]), query: &Aabb<D>) -> bool {
    let mut hit = true;
    for axis in 0..D {
        hit &= (lo[axis] <= query.hi[axis]) & (hi[axis] >= query.lo[axis]);
    }
    hit
}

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
