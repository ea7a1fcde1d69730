//! The one query shape: [`BinaryMasks::cell`] and [`BinaryMasks::overlapping`] give a
//! [`Candidates`] value, consumed by [`Candidates::iter`], [`Candidates::for_each`],
//! [`Candidates::count`], [`Candidates::any`] or [`Candidates::write_mask`], or first
//! narrowed to the exact answer by [`Candidates::exact`].

use core::ops::ControlFlow;

use super::boxes::StoredBoxes;
use super::plan::{Any, CopyInto, Count, Visit, VisitKept, WordBatch, ITER_BATCH};
use crate::index::{mask_word, set_bit, ObjectId};
use crate::kernel::{BitVisitor, Kernel};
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

    /// The boxes by slot, when the source is an index's own stored boxes
    /// ([`BinaryMasks::boxes`]): the exact tests then run on whole candidate words. `None`
    /// (the default) for boxes kept by id.
    #[inline(always)]
    fn stored(&self) -> Option<StoredBoxes<'_, D>> {
        None
    }

    /// The boxes as one slice indexed by id, when that is what the source is (`&[Aabb]`,
    /// `&[Aabb; N]`), so that a query can hand them on by value. `None` (the default)
    /// otherwise.
    #[inline(always)]
    fn by_id(&self) -> Option<&[Aabb<D>]> {
        None
    }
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

    #[inline(always)]
    fn by_id(&self) -> Option<&[Aabb<D>]> {
        Some(self)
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

    #[inline(always)]
    fn by_id(&self) -> Option<&[Aabb<D>]> {
        Some(self.as_slice())
    }
}

/// Indexes of at most this many words per mask take the fast path: the candidate words
/// are computed straight from the slice range into an array on the stack when the query is
/// made, without a plan, a kernel call or a visitor behind a pointer. With
/// [`ArrayStorage`](crate::storage::ArrayStorage) `W` is a constant, so the branch and the
/// word loops fold away at compile time.
pub(crate) const SMALL_WORDS: usize = 4;

/// Whether the small paths keep one copy of their code for every `W` of a storage whose
/// `W` is known only at run time, instead of one unrolled copy per `W` (four copies cost
/// the firmware test's `full` binary 12 KB), and run only where `W` is a constant
/// ([`Storage::fixed_words`]; another 17 KB): on bare metal, where flash is small.
const COMPACT: bool = cfg!(target_os = "none");

/// A small index's word count: a constant ([`Words`]) or one known at run time (`usize`,
/// at most [`SMALL_WORDS`]), so that one body serves both.
trait WordCount: Copy {
    fn get(self) -> usize;
}

/// The word count `N`, known at compile time.
#[derive(Clone, Copy)]
struct Words<const N: usize>;

impl<const N: usize> WordCount for Words<N> {
    #[inline(always)]
    fn get(self) -> usize {
        N
    }
}

impl WordCount for usize {
    #[inline(always)]
    fn get(self) -> usize {
        self.min(SMALL_WORDS)
    }
}

/// Past the small paths, indexes of up to this many words a mask compute a query's
/// candidate words on the stack when it is consumed, straight from the slice masks: no
/// query plan, sink or kernel call (those cost a box query at p = 1,024, 16 words a mask,
/// about 600 of its 1,000 instructions). Not on bare metal ([`COMPACT`]).
pub(crate) const MEDIUM_WORDS: usize = 16;

/// The most summary words a mask that [`BinaryMasks::for_each_summarized`] serves
/// (`W <= 256`).
pub(crate) const SUMMARIZED_WORDS: usize = 4;

/// The candidate words of a medium index (`SMALL_WORDS < W <= MEDIUM_WORDS`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MediumWords {
    words: [u64; MEDIUM_WORDS],
    len: usize,
}

impl MediumWords {
    #[inline(always)]
    fn words(&self) -> &[u64] {
        self.words.get(..self.len).unwrap_or(&self.words)
    }
}

/// The candidate words of a small index (`W <= SMALL_WORDS`), word `i` at `words[i]`;
/// the words past `W` are zero.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SmallWords {
    pub(crate) words: [u64; SMALL_WORDS],
    pub(crate) len: usize,
}

impl SmallWords {
    /// No words (an index of capacity 0).
    const EMPTY: Self = Self {
        words: [0; SMALL_WORDS],
        len: 0,
    };

    #[inline(always)]
    pub(crate) fn words(&self) -> &[u64] {
        self.words.get(..self.len).unwrap_or(&self.words)
    }

    /// `f` of [`Self::words`], with the length matched first so that each arm sees a
    /// slice of constant length and unrolls its loop (free when `W` is a constant; one
    /// body on bare metal, [`COMPACT`]).
    #[inline(always)]
    pub(crate) fn with_words<R>(&self, f: impl FnOnce(&[u64]) -> R) -> R {
        if COMPACT {
            return f(self.words());
        }
        match self.len {
            0 => f(&[]),
            1 => f(&self.words[..1]),
            2 => f(&self.words[..2]),
            3 => f(&self.words[..3]),
            _ => f(&self.words),
        }
    }

    /// Number of set bits (over the first `len` words only: without a popcount
    /// instruction each word's count is a dozen operations).
    #[inline(always)]
    pub(crate) fn count(&self) -> usize {
        self.with_words(|words| words.iter().map(|w| w.count_ones() as usize).sum())
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The number of candidates in `range`, by a query plan (large indexes).
    #[inline(never)]
    pub(crate) fn count_planned(&self, range: &CellRange<D>) -> usize {
        let mut count = Count(0);
        let _ = self.run_plan(&self.plan(range), 0, &mut count);
        count.0 as usize
    }

    /// Whether the small paths answer: `W <= SMALL_WORDS` (and on bare metal a constant
    /// `W`, [`COMPACT`]).
    #[inline(always)]
    pub(crate) fn is_small(&self) -> bool {
        self.words_per_mask() <= SMALL_WORDS && (!COMPACT || self.storage.fixed_words())
    }

    /// The masks and `W`, when the small paths answer, else `None`.
    #[inline(always)]
    fn small_masks(&self) -> Option<(&[u64], usize)> {
        self.is_small()
            .then(|| (self.storage.parts().masks, self.words_per_mask()))
    }

    /// The candidate words of `range` when `W <= SMALL_WORDS`, else `None`. A runtime `W`
    /// is matched once, so each arm runs with a constant word count (otherwise every word
    /// loop and its bounds checks stayed: a growable index's query at p = 64 took 1.6x the
    /// time of the same index over `ArrayStorage`); on bare metal one body serves every `W`
    /// ([`COMPACT`]).
    #[inline(always)]
    pub(crate) fn small_words(&self, range: &CellRange<D>) -> Option<SmallWords> {
        let (masks, w) = self.small_masks()?;
        if COMPACT {
            return Some(self.small_words_of(masks, w, range));
        }
        Some(match w {
            0 => SmallWords::EMPTY,
            1 => self.small_words_of(masks, Words::<1>, range),
            2 => self.small_words_of(masks, Words::<2>, range),
            3 => self.small_words_of(masks, Words::<3>, range),
            _ => self.small_words_of(masks, Words::<SMALL_WORDS>, range),
        })
    }

    /// [`Self::small_words`] for `W = n`. The layout is matched once, not per word; a
    /// one-slice axis (every axis of a cell) reads one mask.
    #[inline(always)]
    fn small_words_of(&self, masks: &[u64], n: impl WordCount, range: &CellRange<D>) -> SmallWords {
        SmallWords {
            words: self.words_of(masks, n, range),
            len: n.get(),
        }
    }

    /// The candidate words of `range` when `SMALL_WORDS < W <= MEDIUM_WORDS` (not on bare
    /// metal), else `None`.
    #[inline(always)]
    pub(crate) fn medium_words(&self, range: &CellRange<D>) -> Option<MediumWords> {
        let w = self.words_per_mask();
        if COMPACT || w <= SMALL_WORDS || w > MEDIUM_WORDS {
            return None;
        }
        let masks = self.storage.parts().masks;
        if w == MEDIUM_WORDS {
            return Some(MediumWords {
                words: self.full_medium_words(masks, range),
                len: w,
            });
        }
        // Each mask's row taken once (one bounds check a row, not a word) and combined in
        // loops of fixed length where `W` fills the array, which become vector code.
        let row = |m: usize| {
            let start = m.saturating_mul(w);
            masks
                .get(start..start.saturating_add(w))
                .unwrap_or_default()
        };
        let combine = |acc: &mut [u64; MEDIUM_WORDS], row: &[u64], and: bool| {
            let op = |a: &mut u64, x: u64| *a = if and { *a & x } else { *a | x };
            match <&[u64; MEDIUM_WORDS]>::try_from(row) {
                Ok(row) => acc.iter_mut().zip(row).for_each(|(a, &x)| op(a, x)),
                Err(_) => acc.iter_mut().zip(row).for_each(|(a, &x)| op(a, x)),
            }
            if and && row.len() < w {
                acc.fill(0); // a short row: only a corrupt index has one
            }
        };
        // All ones; the words past `w` are never read (`MediumWords::words`).
        let mut words = [!0u64; MEDIUM_WORDS];
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            match self.options.layout {
                // One slice (every axis of a cell, most of a small box): its mask alone.
                Layout::Slices if lo == hi => {
                    combine(&mut words, row(self.low_mask_index(axis, lo)), true);
                }
                Layout::Slices => {
                    let mut any = [0u64; MEDIUM_WORDS];
                    let first = self.low_mask_index(axis, lo);
                    for m in first..=self.low_mask_index(axis, hi) {
                        combine(&mut any, row(m), false);
                    }
                    combine(&mut words, &any, true);
                }
                Layout::PrefixSuffix => {
                    combine(&mut words, row(self.high_mask_index(axis, lo)), true);
                    combine(&mut words, row(self.low_mask_index(axis, hi)), true);
                }
            }
        }
        Some(MediumWords { words, len: w })
    }

    /// [`Self::medium_words`] when `W = MEDIUM_WORDS`: every row a reference to a full
    /// array, so the words are indexed by constants only and stay in registers (through
    /// the general form's copies they were loaded and stored back for every row: 300 of a
    /// p = 1,024 box query's 700 instructions).
    #[inline(always)]
    fn full_medium_words(&self, masks: &[u64], range: &CellRange<D>) -> [u64; MEDIUM_WORDS] {
        let row = |m: usize| -> Option<&[u64; MEDIUM_WORDS]> {
            let start = m.wrapping_mul(MEDIUM_WORDS);
            masks
                .get(start..start.wrapping_add(MEDIUM_WORDS))?
                .try_into()
                .ok()
        };
        let mut words = [!0u64; MEDIUM_WORDS];
        let mut and = |row: Option<&[u64; MEDIUM_WORDS]>| match row {
            Some(row) => words.iter_mut().zip(row).for_each(|(a, &x)| *a &= x),
            None => words = [0; MEDIUM_WORDS], // a missing row: only a corrupt index
        };
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            match self.options.layout {
                Layout::PrefixSuffix => {
                    and(row(self.high_mask_index(axis, lo)));
                    and(row(self.low_mask_index(axis, hi)));
                }
                Layout::Slices if lo == hi => and(row(self.low_mask_index(axis, lo))),
                Layout::Slices => {
                    let mut any = [0u64; MEDIUM_WORDS];
                    for m in self.low_mask_index(axis, lo)..=self.low_mask_index(axis, hi) {
                        if let Some(row) = row(m) {
                            any.iter_mut().zip(row).for_each(|(a, &x)| *a |= x);
                        }
                    }
                    and(Some(&any));
                }
            }
        }
        words
    }

    /// Calls `f` with every non-zero candidate word of `range` from word `first_word` on
    /// and its index, in order, when the index is past the medium path (`W > MEDIUM_WORDS`) with one level of
    /// summaries of at most `SUMMARIZED_WORDS` words a mask (`W <= 256`, up to 16,384
    /// objects): the summary words say which mask words can be non-zero, and each of those
    /// is computed straight from the masks, with no plan, sink or kernel call (at p =
    /// 4,096 on the chooser's index those took about 900 of a box query's 1,140
    /// instructions). `None` (nothing called) otherwise, and on bare metal.
    #[inline(always)]
    pub(crate) fn for_each_summarized<B>(
        &self,
        range: &CellRange<D>,
        first_word: usize,
        mut f: impl FnMut(u64, usize) -> ControlFlow<B>,
    ) -> Option<ControlFlow<B>> {
        let (w, sw) = (self.words_per_mask(), self.summary_words_per_mask());
        if COMPACT || w <= MEDIUM_WORDS || sw == 0 || sw > SUMMARIZED_WORDS {
            return None;
        }
        if self.coarse_words_per_mask() > 0 {
            return None;
        }
        let parts = self.storage.parts();
        let (masks, summaries) = (parts.masks, parts.summaries);
        for k in 0..sw {
            // Bit `j` of summary word `k` stands for mask word `64·k + j`.
            let mut named = self.level_word(summaries, sw, range, k);
            while named != 0 {
                let i = 64 * k + named.trailing_zeros() as usize;
                named &= named - 1;
                if i >= w {
                    break;
                }
                if i < first_word {
                    continue; // before where the caller resumes: not computed
                }
                let word = self.level_word(masks, w, range, i);
                if word != 0 {
                    if let ControlFlow::Break(b) = f(word, i) {
                        return Some(ControlFlow::Break(b));
                    }
                }
            }
        }
        Some(ControlFlow::Continue(()))
    }

    /// Word `i` of `range`'s candidates on one level of words (`wl` a mask): the masks'
    /// words, or their summaries' (an OR of summaries stands for the OR of their masks,
    /// an AND of them for a superset of the AND's non-zero words).
    #[inline(always)]
    fn level_word(&self, level: &[u64], wl: usize, range: &CellRange<D>, i: usize) -> u64 {
        let word = |m: usize| mask_word(level, wl, m, i);
        let mut acc = !0u64;
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            acc &= match self.options.layout {
                Layout::Slices => {
                    let (first, last) =
                        (self.low_mask_index(axis, lo), self.low_mask_index(axis, hi));
                    (first + 1..=last).fold(word(first), |any, m| any | word(m))
                }
                Layout::PrefixSuffix => {
                    word(self.high_mask_index(axis, lo)) & word(self.low_mask_index(axis, hi))
                }
            };
        }
        acc
    }

    /// The first `n` candidate words of `range` (the rest of the `N` zero), read straight
    /// from the masks.
    #[inline(always)]
    fn words_of<const N: usize>(
        &self,
        masks: &[u64],
        n: impl WordCount,
        range: &CellRange<D>,
    ) -> [u64; N] {
        let word = |m: usize, i: usize| mask_word(masks, n.get(), m, i);
        // All ones in the first `n` words, zeros after: a fixed-length loop (one over a
        // runtime `W` became a `memset` call whose wide stores the first AND then waited on).
        let mut words = [0u64; N];
        for (i, x) in words.iter_mut().enumerate() {
            *x = u64::from(i < n.get()).wrapping_neg();
        }
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            match self.options.layout {
                Layout::Slices => {
                    let first = self.low_mask_index(axis, lo);
                    let last = self.low_mask_index(axis, hi);
                    for (i, x) in words.iter_mut().enumerate().take(n.get()) {
                        // The two ends unconditionally, then the slices between: a box
                        // of about one slice covers one or two, and the loop below then
                        // never runs, so its branch is always predicted.
                        let mut any = word(first, i) | word(last, i);
                        for m in first + 1..last {
                            any |= word(m, i);
                        }
                        *x &= any;
                    }
                }
                Layout::PrefixSuffix => {
                    let (high, low) = (
                        self.high_mask_index(axis, lo),
                        self.low_mask_index(axis, hi),
                    );
                    for (i, x) in words.iter_mut().enumerate().take(n.get()) {
                        *x &= word(high, i) & word(low, i);
                    }
                }
            }
        }
        words
    }

    /// [`Self::small_words`] for one cell (`cell` in the grid).
    #[inline(always)]
    pub(crate) fn small_cell_words(&self, cell: &[u32; D]) -> Option<SmallWords> {
        let (masks, w) = self.small_masks()?;
        if COMPACT {
            return Some(self.small_cell_words_of(masks, w, cell));
        }
        Some(match w {
            0 => SmallWords::EMPTY,
            1 => self.small_cell_words_of(masks, Words::<1>, cell),
            2 => self.small_cell_words_of(masks, Words::<2>, cell),
            3 => self.small_cell_words_of(masks, Words::<3>, cell),
            _ => self.small_cell_words_of(masks, Words::<SMALL_WORDS>, cell),
        })
    }

    /// [`Self::small_cell_words`] for `W = n`: one mask per axis (two in the
    /// prefix/suffix layout), no loop over a slice run.
    #[inline(always)]
    fn small_cell_words_of(&self, masks: &[u64], n: impl WordCount, cell: &[u32; D]) -> SmallWords {
        let word = |m: usize, i: usize| mask_word(masks, n.get(), m, i);
        let mut words = [0u64; SMALL_WORDS];
        for (i, x) in words.iter_mut().enumerate().take(n.get()) {
            *x = match self.options.layout {
                Layout::Slices => (0..D).fold(!0u64, |acc, axis| {
                    acc & word(self.low_mask_index(axis, cell[axis]), i)
                }),
                Layout::PrefixSuffix => (0..D).fold(!0u64, |acc, axis| {
                    let s = cell[axis];
                    acc & word(self.high_mask_index(axis, s), i)
                        & word(self.low_mask_index(axis, s), i)
                }),
            };
        }
        SmallWords {
            words,
            len: n.get(),
        }
    }
}

/// The candidates of one cell or box: every object whose slices meet the query's slices on
/// every axis (the AND of the slice masks). A small index (`W <= 4`) computes its few
/// candidate words when the query is made, so every way of consuming them is a loop over
/// at most four words; a larger one reads the masks once, when it is consumed.
#[derive(Debug)]
pub struct Candidates<'i, const D: usize, S: Storage, K: Kernel> {
    pub(super) index: &'i BinaryMasks<D, S, K>,
    /// The slices of the query on every axis (all in the grid): the two faces of a
    /// [`CellRange`] as fields of their own, not one, so that a cell query stores each
    /// as it was given (a `CellRange` value built and then copied into place was read
    /// back across its 4-byte stores, stalling store forwarding: a growable index's cell
    /// count measured 7.7 ns against 3 ns).
    pub(super) lo: [u32; D],
    pub(super) hi: [u32; D],
    /// The query box; `None` for a cell, whose box is computed only if asked for.
    pub(super) query: Option<Aabb<D>>,
    /// The candidate words, for a small index.
    pub(super) small: Option<SmallWords>,
}

// By hand: a derive would ask `S: Clone`, and only a reference to the index is held.
impl<const D: usize, S: Storage, K: Kernel> Clone for Candidates<'_, D, S, K> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<const D: usize, S: Storage, K: Kernel> Copy for Candidates<'_, D, S, K> {}

impl<'i, const D: usize, S: Storage, K: Kernel> Candidates<'i, D, S, K> {
    /// The slices of the query.
    #[inline(always)]
    fn range(&self) -> CellRange<D> {
        CellRange {
            lo: self.lo,
            hi: self.hi,
        }
    }

    /// The candidates of box `query`, whose slices `range` are in the grid.
    #[inline(always)]
    pub(super) fn of_box(
        index: &'i BinaryMasks<D, S, K>,
        range: CellRange<D>,
        query: Aabb<D>,
    ) -> Self {
        Self {
            index,
            lo: range.lo,
            hi: range.hi,
            query: Some(query),
            small: index.small_words(&range),
        }
    }

    /// The candidates of `cell`, which is in the grid.
    #[inline(always)]
    pub(super) fn of_cell(index: &'i BinaryMasks<D, S, K>, cell: [u32; D]) -> Self {
        Self {
            index,
            lo: cell,
            hi: cell,
            query: None,
            small: index.small_cell_words(&cell),
        }
    }
}

/// Runs `visit` on every set bit of `words` (word `i` holding slots `64·i..`) from slot
/// `first_slot` on.
#[inline(always)]
pub(crate) fn visit_small<B>(
    words: &SmallWords,
    first_slot: usize,
    visit: impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    words.with_words(|words| visit_words(words, first_slot, visit))
}

/// Runs `visit` on every set bit of `words` (word `i` holding slots `64·i..`) from slot
/// `first_slot` on.
#[inline(always)]
fn visit_words<B>(
    words: &[u64],
    first_slot: usize,
    mut visit: impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    for (i, &word) in words.iter().enumerate() {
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
    ControlFlow::Continue(())
}

/// Runs `visit` on every candidate slot of `range` (from slot `first_slot` on), turning its
/// `Break(b)` into the evaluator's `Break(())` and back. `small` is `range`'s small words,
/// if the index is small.
#[inline(always)]
pub(crate) fn visit_slots<const D: usize, S: Storage, K: Kernel, B>(
    index: &BinaryMasks<D, S, K>,
    range: &CellRange<D>,
    small: Option<&SmallWords>,
    first_slot: usize,
    mut visit: impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    if let Some(small) = small {
        return visit_small(small, first_slot, visit);
    }
    if let Some(medium) = index.medium_words(range) {
        return visit_words(medium.words(), first_slot, visit);
    }
    let first_word = first_slot / 64;
    // The words before `first_word` are skipped there; the first one is cut here.
    let summarized = index.for_each_summarized(range, first_word, |word, i| {
        let mut word = if i == first_word {
            word & (!0u64 << (first_slot % 64))
        } else {
            word
        };
        while word != 0 {
            visit(64 * i + word.trailing_zeros() as usize)?;
            word &= word - 1;
        }
        ControlFlow::Continue(())
    });
    if let Some(flow) = summarized {
        return flow;
    }
    visit_plan(index, range, first_slot, &mut visit)
}

/// The large-index half of [`visit_slots`]: the plan and the evaluator.
#[inline(never)]
fn visit_plan<const D: usize, S: Storage, K: Kernel, B>(
    index: &BinaryMasks<D, S, K>,
    range: &CellRange<D>,
    first_slot: usize,
    visit: &mut impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    carrying_break(visit, |on_slot| {
        let _ = index.run_plan(&index.plan(range), first_slot, &mut Visit(on_slot));
    })
}

/// Runs `evaluate` with a slot visitor that calls `visit` and turns its `Break(b)` into
/// the evaluator's `Break(())`; returns that `Break(b)`, or `Continue(())`.
#[inline(always)]
fn carrying_break<B>(
    visit: &mut impl FnMut(usize) -> ControlFlow<B>,
    evaluate: impl FnOnce(&mut BitVisitor<'_>),
) -> ControlFlow<B> {
    let mut stopped = None;
    let mut on_slot = |slot: usize| match visit(slot) {
        ControlFlow::Continue(()) => ControlFlow::Continue(()),
        ControlFlow::Break(b) => {
            stopped = Some(b);
            ControlFlow::Break(())
        }
    };
    evaluate(&mut on_slot);
    stopped.map_or(ControlFlow::Continue(()), ControlFlow::Break)
}

/// The large-index half of [`ExactCandidates`]' visits: the plan evaluated into
/// [`VisitKept`], which narrows each result word by `keep` before its slots are visited.
#[inline(never)]
fn visit_kept_plan<const D: usize, S: Storage, K: Kernel, B>(
    index: &BinaryMasks<D, S, K>,
    range: &CellRange<D>,
    keep: &mut dyn FnMut(u64, usize) -> u64,
    visit: &mut impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    carrying_break(visit, |on_slot| {
        let mut sink = VisitKept {
            keep,
            visit: on_slot,
            batch: WordBatch::DONE,
        };
        let _ = index
            .run_plan(&index.plan(range), 0, &mut sink)
            .is_continue()
            && sink.flush().is_continue();
    })
}

impl<'i, const D: usize, S: Storage, K: Kernel> Candidates<'i, D, S, K> {
    /// The candidates' ids, in increasing slot order (increasing id order unless curve ids
    /// are on).
    #[inline(always)]
    pub fn iter(&self) -> CandidateIds<'i, D, S, K> {
        CandidateIds::new(self.index, self.lo, self.hi, self.small)
    }

    /// Calls `visit` with every candidate id, in the order of [`Candidates::iter`], until it
    /// returns `Break(b)`; returns that `Break(b)`, or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<B>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<B>) -> ControlFlow<B> {
        let index = self.index;
        visit_slots(index, &self.range(), self.small.as_ref(), 0, |slot| {
            visit(index.id_at(slot))
        })
    }

    /// Number of candidates.
    #[inline(always)]
    pub fn count(&self) -> usize {
        if let Some(small) = &self.small {
            return small.count();
        }
        let range = self.range();
        if let Some(medium) = self.index.medium_words(&range) {
            // By the kernel: a dispatched one counts with the CPU's popcount instruction.
            return self.index.kernel.popcount(medium.words()) as usize;
        }
        let mut n = 0;
        let summarized = self.index.for_each_summarized(&range, 0, |word, _| {
            n += word.count_ones() as usize;
            ControlFlow::<()>::Continue(())
        });
        match summarized {
            Some(_) => n,
            None => self.index.count_planned(&range),
        }
    }

    /// Whether there is any candidate; stops at the first non-zero word.
    #[inline]
    pub fn any(&self) -> bool {
        if let Some(small) = &self.small {
            return small.words.iter().any(|&w| w != 0);
        }
        self.index
            .run_plan(&self.index.plan(&self.range()), 0, &mut Any)
            .is_break()
    }

    /// Writes the candidate mask (`W` words) to `dst`: bit `i` is slot `i`, which is object
    /// `i` unless curve ids are on (then see [`BinaryMasks::id_of_slot`]). A `dst` of
    /// another length is an [`Error::BufferSize`], and `dst` is left as it was.
    #[inline]
    pub fn write_mask(&self, dst: &mut [u64]) -> Result<(), Error> {
        self.index.check_out_len(dst)?;
        if let Some(small) = &self.small {
            dst.iter_mut().zip(small.words()).for_each(|(d, &w)| *d = w);
            return Ok(());
        }
        dst.fill(0);
        let plan = self.index.plan(&self.range());
        let _ = self.index.run_plan(&plan, 0, &mut CopyInto(dst));
        Ok(())
    }

    /// The box the candidates are for: the query box, or the cell's box.
    pub fn query(&self) -> Aabb<D> {
        self.query
            .unwrap_or_else(|| self.index.grid.cell_box(self.lo))
    }

    /// The slices of the query on every axis.
    pub fn slices(&self) -> CellRange<D> {
        self.range()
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

impl SmallWords {
    /// These candidate words narrowed by the exact test against `boxes` (an index's
    /// stored boxes), word by word.
    #[inline(always)]
    fn filtered<const D: usize>(&self, boxes: &StoredBoxes<'_, D>, query: &Aabb<D>) -> SmallWords {
        let mut out = *self;
        for (i, w) in out.words.iter_mut().enumerate().take(self.len) {
            *w = boxes.filter_word(*w, i, query);
        }
        out
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel, B: BoxSource<D>> ExactCandidates<'i, D, S, K, B> {
    /// The exact answer's words, when the index is small and the boxes are its stored
    /// ones: the exact test done word by word, before anything is visited.
    #[inline(always)]
    fn stored_words(&self) -> Option<SmallWords> {
        let small = self.candidates.small.as_ref()?;
        Some(small.filtered(&self.boxes.stored()?, &self.query))
    }

    /// The bits of candidate word `word` (word `i`: slots `64 · i ..`) in the exact
    /// answer ([`keep_word`]).
    #[inline(always)]
    fn keep_word(&self, word: u64, i: usize) -> u64 {
        keep_word(self.candidates.index, &self.boxes, &self.query, word, i)
    }

    /// Runs `visit` on every slot of the exact answer: a small index's words narrowed one
    /// at a time, a large index's a batch of words at a time ([`Self::keep_word`]).
    #[inline(always)]
    fn visit_kept<R>(&self, mut visit: impl FnMut(usize) -> ControlFlow<R>) -> ControlFlow<R> {
        let index = self.candidates.index;
        if let Some(words) = self.stored_words() {
            return visit_small(&words, 0, visit);
        }
        if let Some(small) = self.candidates.small.as_ref() {
            // Each word narrowed, then visited: in place, not into a copy of `small` (that
            // copy reads the just-stored words back with wider loads, which stall), and
            // written out here, not as a closure handed to `visit_small` (which some
            // callers left out of line). Tested one by one between visits instead, the
            // small bench measured 45 -> 57 ns for the growable index at p = 64.
            // The query read once, here, before any store through a pointer the compiler
            // cannot place (the visitor's): read inside the loop instead, it came back
            // from the just-written `self` by a load spanning two stores, a store-
            // forwarding stall that took 13% of a growable index's box-query samples at
            // p = 64 (its `self` is in memory: the plan path below takes its address).
            let query = self.query;
            return small.with_words(|words| {
                for (i, &word) in words.iter().enumerate() {
                    let mut bits = keep_word(index, &self.boxes, &query, word, i);
                    while bits != 0 {
                        visit(64 * i + bits.trailing_zeros() as usize)?;
                        bits &= bits - 1;
                    }
                }
                ControlFlow::Continue(())
            });
        }
        if let Some(medium) = index.medium_words(&self.candidates.range()) {
            // As the small words, from words computed now: the non-zero ones are few (a
            // query meets a few of the index's objects), so each is narrowed and visited.
            let query = self.query;
            for (i, &word) in medium.words().iter().enumerate() {
                if word == 0 {
                    continue;
                }
                let mut bits = keep_word(index, &self.boxes, &query, word, i);
                while bits != 0 {
                    visit(64 * i + bits.trailing_zeros() as usize)?;
                    bits &= bits - 1;
                }
            }
            return ControlFlow::Continue(());
        }
        let (range, query) = (self.candidates.range(), self.query);
        let summarized = index.for_each_summarized(&range, 0, |word, i| {
            let mut bits = keep_word(index, &self.boxes, &query, word, i);
            while bits != 0 {
                visit(64 * i + bits.trailing_zeros() as usize)?;
                bits &= bits - 1;
            }
            ControlFlow::Continue(())
        });
        if let Some(flow) = summarized {
            return flow;
        }
        // The closure takes copies of the boxes' handle and the query where it can, not a
        // pointer into `self`: a `self` whose address is taken is kept in memory on the
        // small path too (a growable index's box query at p = 64 spent 23 instructions
        // writing it out).
        if let Some(boxes) = self.boxes.by_id() {
            let mut keep = |w, i| keep_word(index, &boxes, &query, w, i);
            return visit_kept_plan(index, &range, &mut keep, &mut visit);
        }
        if let Some(stored) = self.boxes.stored() {
            let mut keep = |w, i| keep_word(index, &stored, &query, w, i);
            return visit_kept_plan(index, &range, &mut keep, &mut visit);
        }
        visit_kept_plan(index, &range, &mut |w, i| self.keep_word(w, i), &mut visit)
    }

    /// The ids, in the order of [`Candidates::iter`]. (Each candidate is tested as the
    /// iterator reaches it: narrowing a large index's words a batch at a time, as
    /// [`Self::for_each`] does, measured slower for an iterator at 4,096 objects.)
    pub fn iter(&self) -> impl Iterator<Item = ObjectId> + '_ {
        let (index, lo, hi) = (
            self.candidates.index,
            self.candidates.lo,
            self.candidates.hi,
        );
        let (ids, test) = match self.stored_words() {
            Some(words) => (CandidateIds::new(index, lo, hi, Some(words)), false),
            None => (self.candidates.iter(), true),
        };
        ids.filter(move |&id| !test || self.boxes.overlaps(id, &self.query))
    }

    /// Calls `visit` with every id until it returns `Break(b)`; returns that `Break(b)`,
    /// or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<R>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<R>) -> ControlFlow<R> {
        let index = self.candidates.index;
        self.visit_kept(|slot| visit(index.id_at(slot)))
    }

    /// Number of objects whose box overlaps the query.
    #[inline(always)]
    pub fn count(&self) -> usize {
        if let Some(words) = self.stored_words() {
            return words.count();
        }
        if let Some(small) = self.candidates.small.as_ref() {
            // The kept words counted where they are made, with no visitor: a counter
            // behind the visitor's closures stayed in memory (a growable index at p = 64).
            let (index, query) = (self.candidates.index, self.query);
            return small.with_words(|words| {
                let mut n = 0usize;
                for (i, &word) in words.iter().enumerate() {
                    // Bit by bit: few are kept, and without a popcount instruction
                    // `count_ones` is a dozen operations.
                    let mut bits = keep_word(index, &self.boxes, &query, word, i);
                    while bits != 0 {
                        n += 1;
                        bits &= bits - 1;
                    }
                }
                n
            });
        }
        let mut n = 0usize;
        let _ = self.for_each(|_| -> ControlFlow<()> {
            n += 1;
            ControlFlow::Continue(())
        });
        n
    }

    /// Whether some object's box overlaps the query; stops at the first.
    pub fn any(&self) -> bool {
        if let Some(words) = self.stored_words() {
            return words.words.iter().any(|&w| w != 0);
        }
        self.for_each(|_| ControlFlow::Break(())).is_break()
    }

    /// Writes the mask of the exact answer (`W` words, bit `i` for slot `i`) to `dst`; a
    /// `dst` of another length is an [`Error::BufferSize`], and `dst` is left as it was.
    pub fn write_mask(&self, dst: &mut [u64]) -> Result<(), Error> {
        let index = self.candidates.index;
        index.check_out_len(dst)?;
        if let Some(words) = self.stored_words() {
            dst.iter_mut().zip(words.words()).for_each(|(d, &w)| *d = w);
            return Ok(());
        }
        dst.fill(0);
        let _ = self.visit_kept(|slot| -> ControlFlow<()> {
            set_bit(dst, slot, true);
            ControlFlow::Continue(())
        });
        Ok(())
    }
}

/// The bits of candidate word `word` (word `i`: slots `64 · i ..`) whose box in `boxes`
/// overlaps `query`. Every candidate is tested before the result is used, without a branch
/// on any outcome, so their box loads (cache misses, in a large scene) overlap.
#[inline(always)]
fn keep_word<const D: usize, S: Storage, K: Kernel, B: BoxSource<D>>(
    index: &BinaryMasks<D, S, K>,
    boxes: &B,
    query: &Aabb<D>,
    word: u64,
    i: usize,
) -> u64 {
    if let Some(stored) = boxes.stored() {
        return stored.filter_word(word, i, query);
    }
    let (mut out, mut bits) = (0u64, word);
    while bits != 0 {
        let bit = bits.trailing_zeros() as usize;
        let hit = boxes.overlaps(index.id_at(64 * i + bit), query);
        out |= u64::from(hit) << bit;
        bits &= bits - 1;
    }
    out
}

/// The ids of [`Candidates`], as an iterator. A small index (`W <= 4`) carries its few
/// candidate words along and shifts the next one in when the current one is used up, so
/// the state stays in registers; a larger one takes the non-zero result words a batch at
/// a time from the evaluation the visitor runs (kernel, chunks, summaries).
#[derive(Clone, Debug)]
pub struct CandidateIds<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    /// The unvisited bits of the current result word, and the slot of its bit 0.
    word: u64,
    base: usize,
    /// A small index's candidate words after the current one, in order, and how many of
    /// them there are (0 for a large index).
    rest: [u64; SMALL_WORDS - 1],
    rest_len: usize,
    /// A medium index's candidate words (computed when the iterator is made, as the
    /// visitor computes them) and the next one to look at.
    medium: Option<(MediumWords, usize)>,
    /// A large index's result words, a batch at a time.
    plan: Option<PlanWords<'i, D, S, K>>,
}

/// A large index's result words, a batch at a time (see [`WordBatch`]), for the query
/// whose slices are `lo..=hi`: the faces kept apart, as [`Candidates`] keeps them (one
/// `CellRange` built, copied in and handed on, was read back by loads wider than its
/// stores, two store-forwarding stalls that took a quarter of a growable index's
/// iterator samples at p = 1,024).
#[derive(Debug)]
struct PlanWords<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    lo: [u32; D],
    hi: [u32; D],
    batch: WordBatch<ITER_BATCH>,
}

// By hand: a derive would ask `S: Copy` and `K: Copy`, and only references are held.
impl<const D: usize, S: Storage, K: Kernel> Clone for PlanWords<'_, D, S, K> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<const D: usize, S: Storage, K: Kernel> Copy for PlanWords<'_, D, S, K> {}

impl<'i, const D: usize, S: Storage, K: Kernel> CandidateIds<'i, D, S, K> {
    #[inline(always)]
    fn new(
        index: &'i BinaryMasks<D, S, K>,
        lo: [u32; D],
        hi: [u32; D],
        small: Option<SmallWords>,
    ) -> Self {
        if let Some(small) = small {
            let [first, rest @ ..] = small.words;
            return Self {
                index,
                word: first,
                base: 0,
                rest,
                rest_len: small.len.saturating_sub(1),
                medium: None,
                plan: None,
            };
        }
        // A medium index over a storage whose `W` is a constant of its type holds its
        // words, not recomputing them a batch at a time out of line (at p = 1,024 that
        // made the iterator 1.8x the visitor). Not where `W` is known only at run time:
        // there the larger state, indexed at run time, kept a small index's iterator in
        // memory too (cell ids at p = 64: 9 -> 13 ns).
        let medium = index
            .storage
            .fixed_words()
            .then(|| index.medium_words(&CellRange { lo, hi }))
            .flatten();
        if let Some(medium) = medium {
            return Self {
                index,
                word: 0,
                base: 0,
                rest: [0; SMALL_WORDS - 1],
                rest_len: 0,
                medium: Some((medium, 0)),
                plan: None,
            };
        }
        let plan = PlanWords {
            index,
            lo,
            hi,
            batch: WordBatch::START,
        };
        Self {
            index,
            word: 0,
            base: 0,
            rest: [0; SMALL_WORDS - 1],
            rest_len: 0,
            medium: None,
            plan: Some(plan),
        }
    }

    /// Loads the next non-zero result word; `false` when there is none.
    #[inline(always)]
    fn refill(&mut self) -> bool {
        // A shift of a fixed array, never an index by a variable: the words stay in
        // registers, and for a constant W the loop unrolls.
        while self.rest_len > 0 {
            let [next, a, b] = self.rest;
            self.rest = [a, b, 0];
            self.rest_len -= 1;
            self.base += 64;
            if next != 0 {
                self.word = next;
                return true;
            }
        }
        if let Some((medium, next)) = &mut self.medium {
            // A local cursor, stored once: the iterator lives in memory, and a store a
            // word scanned made the scan 7 instructions a word instead of 5.
            let words = medium.words();
            let mut i = *next;
            while let Some(&word) = words.get(i) {
                i += 1;
                if word != 0 {
                    *next = i;
                    self.word = word;
                    self.base = 64 * (i - 1);
                    return true;
                }
            }
            *next = i;
            return false;
        }
        let Some(plan) = &mut self.plan else {
            return false;
        };
        loop {
            if let Some((word, i)) = plan.batch.take() {
                self.word = word;
                self.base = 64 * i;
                return true;
            }
            let Some(from) = plan.batch.resume else {
                return false;
            };
            // By value: a pointer into `self` handed to an out-of-line call would pin the
            // whole iterator to memory, the small path included (a fixed index's cell ids
            // by the iterator at p = 64: 5.7 -> 7.4 ns with the batch filled in place).
            plan.batch = next_batch(plan.index, plan.lo, plan.hi, from);
        }
    }
}

/// The next batch of a large index's result words from word `from` on, by the plan
/// evaluation the visitor uses; out of line so the small path stays short.
#[inline(never)]
fn next_batch<const D: usize, S: Storage, K: Kernel>(
    index: &BinaryMasks<D, S, K>,
    lo: [u32; D],
    hi: [u32; D],
    from: usize,
) -> WordBatch<ITER_BATCH> {
    let range = CellRange { lo, hi };
    let mut batch = WordBatch::DONE;
    if let Some(medium) = index.medium_words(&range) {
        // A full batch stops here and says where to resume.
        let mut words = medium.words().iter().enumerate().skip(from);
        let _ = words.try_for_each(|(i, &word)| batch.push(word, i));
        return batch;
    }
    let summarized = index.for_each_summarized(&range, from, |word, i| batch.push(word, i));
    if summarized.is_none() {
        let _ = index.run_plan(&index.plan(&range), 64 * from, &mut batch);
    }
    batch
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
