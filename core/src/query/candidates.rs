//! The one query shape: [`BinaryMasks::cell`] and [`BinaryMasks::overlapping`] give a
//! [`Candidates`] value, consumed by [`Candidates::iter`], [`Candidates::for_each`],
//! [`Candidates::count`], [`Candidates::any`] or [`Candidates::write_mask`], or first
//! narrowed to the exact answer by [`Candidates::exact`].

use core::ops::ControlFlow;

use super::plan::{Any, CopyInto, Count, Visit};
use crate::index::{set_bit, ObjectId};
use crate::kernel::Kernel;
use crate::layout::Layout;
use crate::{Aabb, BinaryMasks, CellRange, Error, Storage};

/// Where the exact boxes of the objects are kept, for [`Candidates::exact`] and
/// [`Pairs::exact`](super::Pairs::exact): a caller's `&[Aabb<D>]` (box `id` at index `id`),
/// or boxes stored elsewhere.
pub trait BoxSource<const D: usize> {
    /// Whether object `id`'s box overlaps `query` (closed boxes); `false` when the source
    /// has no box for `id`.
    fn overlaps(&self, id: ObjectId, query: &Aabb<D>) -> bool;

    /// Object `id`'s box, if the source has one.
    fn get(&self, id: ObjectId) -> Option<Aabb<D>>;
}

impl<const D: usize> BoxSource<D> for &[Aabb<D>] {
    #[inline(always)]
    fn overlaps(&self, id: ObjectId, query: &Aabb<D>) -> bool {
        <[Aabb<D>]>::get(self, id as usize).is_some_and(|b| b.intersects(query))
    }

    #[inline(always)]
    fn get(&self, id: ObjectId) -> Option<Aabb<D>> {
        <[Aabb<D>]>::get(self, id as usize).copied()
    }
}

impl<const D: usize, const N: usize> BoxSource<D> for &[Aabb<D>; N] {
    #[inline(always)]
    fn overlaps(&self, id: ObjectId, query: &Aabb<D>) -> bool {
        self.as_slice().overlaps(id, query)
    }

    #[inline(always)]
    fn get(&self, id: ObjectId) -> Option<Aabb<D>> {
        BoxSource::get(&self.as_slice(), id)
    }
}

/// Indexes of at most this many words per mask take the fast path: the candidate words
/// are computed straight from the slice range into an array on the stack, without a plan,
/// a kernel call or a visitor behind a pointer. With [`ArrayStorage`](crate::storage::ArrayStorage)
/// `W` is a constant, so the branch and the word loops fold away at compile time.
pub(crate) const SMALL_WORDS: usize = 4;

/// The candidate words of a small index (`W <= SMALL_WORDS`), word `i` at `words[i]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SmallWords {
    words: [u64; SMALL_WORDS],
    len: usize,
}

impl SmallWords {
    #[inline(always)]
    pub(crate) fn words(&self) -> &[u64] {
        self.words.get(..self.len).unwrap_or(&self.words)
    }
}

/// The candidates of one cell or box: every object whose slices meet the query's slices on
/// every axis (the AND of the slice masks). Nothing is computed until it is consumed, and
/// every way of consuming it reads the masks once.
#[derive(Clone, Debug)]
pub struct Candidates<'i, const D: usize, S: Storage, K: Kernel> {
    pub(super) index: &'i BinaryMasks<D, S, K>,
    /// The slices of the query on every axis (all in the grid).
    pub(super) range: CellRange<D>,
    /// The query box; `None` for a cell, whose box is computed only if asked for.
    pub(super) query: Option<Aabb<D>>,
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Word `i` of mask `m`, or 0 past the storage (never for a sound index).
    #[inline(always)]
    fn mask_word(masks: &[u64], w: usize, m: usize, i: usize) -> u64 {
        masks.get(m * w + i).copied().unwrap_or(0)
    }

    /// Word `i` of the AND over the axes of `range`'s slice sets, read from one level of
    /// flat words (`len` per mask): the masks (`len = W`) or the summaries.
    #[inline(always)]
    pub(crate) fn range_word(
        &self,
        range: &CellRange<D>,
        words: &[u64],
        len: usize,
        i: usize,
    ) -> u64 {
        let mut out = !0u64;
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            out &= match self.options.layout {
                Layout::Slices => {
                    let (first, last) =
                        (self.low_mask_index(axis, lo), self.low_mask_index(axis, hi));
                    // An exclusive range: `..=` keeps an extra flag that costs in this loop.
                    (first..last + 1).fold(0u64, |any, m| any | Self::mask_word(words, len, m, i))
                }
                Layout::PrefixSuffix => {
                    let high = self.high_mask_index(axis, lo);
                    let low = self.low_mask_index(axis, hi);
                    Self::mask_word(words, len, high, i) & Self::mask_word(words, len, low, i)
                }
            };
        }
        out
    }

    /// The candidate words of `range` when `W <= SMALL_WORDS`, else `None`.
    #[inline(always)]
    pub(crate) fn small_words(&self, range: &CellRange<D>) -> Option<SmallWords> {
        let w = self.words_per_mask();
        if w > SMALL_WORDS {
            return None;
        }
        let masks = self.storage.parts().masks;
        let mut words = [0u64; SMALL_WORDS];
        for (i, word) in words.iter_mut().enumerate().take(w) {
            *word = self.range_word(range, masks, w, i);
        }
        Some(SmallWords { words, len: w })
    }
}

/// Runs `visit` on every candidate slot of `range` (from slot `first_slot` on), turning its
/// `Break(b)` into the evaluator's `Break(())` and back.
#[inline(always)]
pub(crate) fn visit_slots<const D: usize, S: Storage, K: Kernel, B>(
    index: &BinaryMasks<D, S, K>,
    range: &CellRange<D>,
    first_slot: usize,
    mut visit: impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    if let Some(small) = index.small_words(range) {
        for (i, &word) in small.words().iter().enumerate() {
            let mut word = if i == first_slot / 64 {
                word & (!0u64 << (first_slot % 64))
            } else if i < first_slot / 64 {
                0
            } else {
                word
            };
            while word != 0 {
                visit(64 * i + word.trailing_zeros() as usize)?;
                word &= word - 1;
            }
        }
        return ControlFlow::Continue(());
    }
    let mut stopped = None;
    let mut on_slot = |slot: usize| match visit(slot) {
        ControlFlow::Continue(()) => ControlFlow::Continue(()),
        ControlFlow::Break(b) => {
            stopped = Some(b);
            ControlFlow::Break(())
        }
    };
    let plan = index.plan(range);
    let _ = index.run_plan(&plan, first_slot, &mut Visit(&mut on_slot));
    stopped.map_or(ControlFlow::Continue(()), ControlFlow::Break)
}

impl<'i, const D: usize, S: Storage, K: Kernel> Candidates<'i, D, S, K> {
    /// The candidates' ids, in increasing slot order (increasing id order unless curve ids
    /// are on).
    #[inline(always)]
    pub fn iter(&self) -> CandidateIds<'i, D, S, K> {
        CandidateIds::new(self.index, &self.range)
    }

    /// Calls `visit` with every candidate id, in the order of [`Candidates::iter`], until it
    /// returns `Break(b)`; returns that `Break(b)`, or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<B>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<B>) -> ControlFlow<B> {
        let index = self.index;
        visit_slots(index, &self.range, 0, |slot| visit(index.id_at(slot)))
    }

    /// Number of candidates.
    #[inline(always)]
    pub fn count(&self) -> usize {
        if let Some(small) = self.index.small_words(&self.range) {
            return small.words().iter().map(|w| w.count_ones() as usize).sum();
        }
        let mut count = Count(0);
        let _ = self
            .index
            .run_plan(&self.index.plan(&self.range), 0, &mut count);
        count.0 as usize
    }

    /// Whether there is any candidate; stops at the first non-zero word.
    #[inline]
    pub fn any(&self) -> bool {
        if let Some(small) = self.index.small_words(&self.range) {
            return small.words().iter().any(|&w| w != 0);
        }
        self.index
            .run_plan(&self.index.plan(&self.range), 0, &mut Any)
            .is_break()
    }

    /// Writes the candidate mask (`W` words) to `dst`: bit `i` is slot `i`, which is object
    /// `i` unless curve ids are on (then see [`BinaryMasks::id_of_slot`]). A `dst` of
    /// another length is an [`Error::BufferSize`], and `dst` is left as it was.
    #[inline]
    pub fn write_mask(&self, dst: &mut [u64]) -> Result<(), Error> {
        self.index.check_out_len(dst)?;
        if let Some(small) = self.index.small_words(&self.range) {
            dst.iter_mut().zip(small.words()).for_each(|(d, &w)| *d = w);
            return Ok(());
        }
        dst.fill(0);
        let plan = self.index.plan(&self.range);
        let _ = self.index.run_plan(&plan, 0, &mut CopyInto(dst));
        Ok(())
    }

    /// The box the candidates are for: the query box, or the cell's box.
    pub fn query(&self) -> Aabb<D> {
        self.query
            .unwrap_or_else(|| self.index.grid.cell_box(self.range.lo))
    }

    /// The slices of the query on every axis.
    pub fn slices(&self) -> CellRange<D> {
        self.range
    }

    /// The exact answer: the candidates whose box, as `boxes` holds it, overlaps the query
    /// (for a cell query, the cell's box). Objects `boxes` has no box for are left out.
    pub fn exact<B: BoxSource<D>>(self, boxes: B) -> ExactCandidates<'i, D, S, K, B> {
        ExactCandidates {
            query: self.query(),
            candidates: self,
            boxes,
        }
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel> IntoIterator for Candidates<'i, D, S, K> {
    type Item = ObjectId;
    type IntoIter = CandidateIds<'i, D, S, K>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel> IntoIterator for &Candidates<'i, D, S, K> {
    type Item = ObjectId;
    type IntoIter = CandidateIds<'i, D, S, K>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// The candidates whose exact box overlaps the query: see [`Candidates::exact`].
#[derive(Clone, Debug)]
pub struct ExactCandidates<'i, const D: usize, S: Storage, K: Kernel, B> {
    candidates: Candidates<'i, D, S, K>,
    query: Aabb<D>,
    boxes: B,
}

impl<'i, const D: usize, S: Storage, K: Kernel, B: BoxSource<D>> ExactCandidates<'i, D, S, K, B> {
    /// The ids, in the order of [`Candidates::iter`].
    pub fn iter(&self) -> impl Iterator<Item = ObjectId> + '_ {
        self.candidates
            .iter()
            .filter(move |&id| self.boxes.overlaps(id, &self.query))
    }

    /// Calls `visit` with every id until it returns `Break(b)`; returns that `Break(b)`,
    /// or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<R>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<R>) -> ControlFlow<R> {
        self.candidates.for_each(|id| {
            if self.boxes.overlaps(id, &self.query) {
                visit(id)
            } else {
                ControlFlow::Continue(())
            }
        })
    }

    /// Number of objects whose box overlaps the query.
    pub fn count(&self) -> usize {
        let mut n = 0usize;
        let _ = self.for_each(|_| -> ControlFlow<()> {
            n += 1;
            ControlFlow::Continue(())
        });
        n
    }

    /// Whether some object's box overlaps the query; stops at the first.
    pub fn any(&self) -> bool {
        self.for_each(|_| ControlFlow::Break(())).is_break()
    }

    /// Writes the mask of the exact answer (`W` words, bit `i` for slot `i`) to `dst`; a
    /// `dst` of another length is an [`Error::BufferSize`], and `dst` is left as it was.
    pub fn write_mask(&self, dst: &mut [u64]) -> Result<(), Error> {
        let index = self.candidates.index;
        index.check_out_len(dst)?;
        dst.fill(0);
        let _ = visit_slots(
            index,
            &self.candidates.range,
            0,
            |slot| -> ControlFlow<()> {
                if self.boxes.overlaps(index.id_at(slot), &self.query) {
                    set_bit(dst, slot, true);
                }
                ControlFlow::Continue(())
            },
        );
        Ok(())
    }
}

/// The ids of [`Candidates`], as an iterator. A small index (`W <= 4`) computes its few
/// candidate words up front; a larger one computes one result word at a time from the
/// masks when the previous one is used up (with summaries, only the words they allow).
#[derive(Clone, Debug)]
pub struct CandidateIds<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    /// The unvisited bits of the current result word, and the slot of its bit 0.
    word: u64,
    base: usize,
    /// A small index's candidate words, computed up front, and the next one to use
    /// (`small.len = 0` for a large index). Kept apart from `plan`, which the out-of-line
    /// refill borrows, so these stay in registers.
    small: SmallWords,
    next: usize,
    /// A large index's plan, evaluated word by word.
    plan: Option<PlanWords<'i, D, S, K>>,
}

#[derive(Clone, Debug)]
struct PlanWords<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    range: CellRange<D>,
    masks: &'i [u64],
    /// Words per mask.
    w: usize,
    /// The summaries, when the index keeps them and `W > 1` (else empty).
    summaries: &'i [u64],
    /// Summary words per mask (0 without summaries).
    sw: usize,
    /// The next word to compute: a mask word, or with summaries a summary word.
    next: usize,
    /// Surviving summary bits not yet expanded, and the word index of bit 0.
    pending: u64,
    pending_base: usize,
}

impl<const D: usize, S: Storage, K: Kernel> PlanWords<'_, D, S, K> {
    /// The next non-zero result word and its index, if any.
    #[inline]
    fn next_word(&mut self) -> Option<(u64, usize)> {
        loop {
            let i = if self.sw == 0 {
                if self.next >= self.w {
                    return None;
                }
                self.next += 1;
                self.next - 1
            } else {
                while self.pending == 0 {
                    if self.next >= self.sw {
                        return None;
                    }
                    self.pending =
                        self.index
                            .range_word(&self.range, self.summaries, self.sw, self.next);
                    self.pending_base = 64 * self.next;
                    self.next += 1;
                }
                let i = self.pending_base + self.pending.trailing_zeros() as usize;
                self.pending &= self.pending - 1;
                if i >= self.w {
                    continue;
                }
                i
            };
            let word = self.index.range_word(&self.range, self.masks, self.w, i);
            if word != 0 {
                return Some((word, i));
            }
        }
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel> CandidateIds<'i, D, S, K> {
    #[inline(always)]
    fn new(index: &'i BinaryMasks<D, S, K>, range: &CellRange<D>) -> Self {
        let (small, plan) = match index.small_words(range) {
            Some(words) => (words, None),
            None => {
                let w = index.words_per_mask();
                let parts = index.storage.parts();
                let (summaries, sw) = if index.options.summaries && w > 1 {
                    (parts.summaries, index.summary_words_per_mask())
                } else {
                    (&[][..], 0)
                };
                let plan = PlanWords {
                    index,
                    range: *range,
                    masks: parts.masks,
                    w,
                    summaries,
                    sw,
                    next: 0,
                    pending: 0,
                    pending_base: 0,
                };
                let none = SmallWords {
                    words: [0; SMALL_WORDS],
                    len: 0,
                };
                (none, Some(plan))
            }
        };
        Self {
            index,
            word: 0,
            base: 0,
            small,
            next: 0,
            plan,
        }
    }

    /// Loads the next non-zero result word; `false` when there is none.
    #[inline(always)]
    fn refill(&mut self) -> bool {
        // Bounded by SMALL_WORDS and `len`: the loop unrolls for a constant W.
        while self.next < self.small.len {
            let i = self.next;
            self.next += 1;
            let word = self.small.words.get(i).copied().unwrap_or(0);
            if word != 0 {
                self.word = word;
                self.base = 64 * i;
                return true;
            }
        }
        match self.plan.as_mut().and_then(next_plan_word) {
            Some((word, i)) => {
                self.word = word;
                self.base = 64 * i;
                true
            }
            None => false,
        }
    }
}

/// The next word of a large index's plan, out of line so the small path stays short.
#[inline(never)]
fn next_plan_word<const D: usize, S: Storage, K: Kernel>(
    plan: &mut PlanWords<'_, D, S, K>,
) -> Option<(u64, usize)> {
    plan.next_word()
}

impl<const D: usize, S: Storage, K: Kernel> Iterator for CandidateIds<'_, D, S, K> {
    type Item = ObjectId;

    #[inline(always)]
    fn next(&mut self) -> Option<ObjectId> {
        if self.word == 0 && !self.refill() {
            return None;
        }
        let slot = self.base + self.word.trailing_zeros() as usize;
        self.word &= self.word - 1;
        Some(self.index.id_at(slot))
    }
}

impl<const D: usize, S: Storage, K: Kernel> core::iter::FusedIterator
    for CandidateIds<'_, D, S, K>
{
}
