//! The one query shape: [`BinaryMasks::cell`] and [`BinaryMasks::overlapping`] give a
//! [`Candidates`] value, consumed by [`Candidates::iter`], [`Candidates::for_each`],
//! [`Candidates::count`], [`Candidates::any`] or [`Candidates::write_mask`], or first
//! narrowed to the exact answer by [`Candidates::exact`].

use core::ops::ControlFlow;

use super::plan::{plan_word, Any, CopyInto, Count, Plan, Visit};
use crate::index::{set_bit, ObjectId};
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Error, Storage};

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

/// The candidates of one cell or box: every object whose slices meet the query's slices on
/// every axis (the AND of the slice masks). Nothing is computed until it is consumed, and
/// every way of consuming it reads the masks once.
#[derive(Clone, Debug)]
pub struct Candidates<'i, const D: usize, S: Storage, K: Kernel> {
    pub(super) index: &'i BinaryMasks<D, S, K>,
    pub(super) plan: Plan,
    pub(super) query: Aabb<D>,
}

/// Runs `visit` on every candidate slot of `plan`, turning its `Break(b)` into the
/// evaluator's `Break(())` and back.
#[inline(always)]
fn visit_slots<const D: usize, S: Storage, K: Kernel, B>(
    index: &BinaryMasks<D, S, K>,
    plan: &Plan,
    first_slot: usize,
    mut visit: impl FnMut(usize) -> ControlFlow<B>,
) -> ControlFlow<B> {
    let mut stopped = None;
    let mut on_slot = |slot: usize| match visit(slot) {
        ControlFlow::Continue(()) => ControlFlow::Continue(()),
        ControlFlow::Break(b) => {
            stopped = Some(b);
            ControlFlow::Break(())
        }
    };
    let _ = index.run_plan(plan, first_slot, &mut Visit(&mut on_slot));
    stopped.map_or(ControlFlow::Continue(()), ControlFlow::Break)
}

impl<'i, const D: usize, S: Storage, K: Kernel> Candidates<'i, D, S, K> {
    /// The candidates' ids, in increasing slot order (increasing id order unless curve ids
    /// are on).
    pub fn iter(&self) -> CandidateIds<'i, D, S, K> {
        CandidateIds::new(self.index, self.plan.clone())
    }

    /// Calls `visit` with every candidate id, in the order of [`Candidates::iter`], until it
    /// returns `Break(b)`; returns that `Break(b)`, or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<B>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<B>) -> ControlFlow<B> {
        let index = self.index;
        visit_slots(index, &self.plan, 0, |slot| visit(index.id_at(slot)))
    }

    /// Number of candidates.
    #[inline]
    pub fn count(&self) -> usize {
        let mut count = Count(0);
        let _ = self.index.run_plan(&self.plan, 0, &mut count);
        count.0 as usize
    }

    /// Whether there is any candidate; stops at the first non-zero word.
    #[inline]
    pub fn any(&self) -> bool {
        self.index.run_plan(&self.plan, 0, &mut Any).is_break()
    }

    /// Writes the candidate mask (`W` words) to `dst`: bit `i` is slot `i`, which is object
    /// `i` unless curve ids are on (then see [`BinaryMasks::id_of_slot`]). A `dst` of
    /// another length is an [`Error::BufferSize`], and `dst` is left as it was.
    pub fn write_mask(&self, dst: &mut [u64]) -> Result<(), Error> {
        self.index.check_out_len(dst)?;
        dst.fill(0);
        let _ = self.index.run_plan(&self.plan, 0, &mut CopyInto(dst));
        Ok(())
    }

    /// The box the candidates are for: the query box, or the cell's box.
    pub fn query(&self) -> &Aabb<D> {
        &self.query
    }

    /// The exact answer: the candidates whose box, as `boxes` holds it, overlaps the query
    /// (for a cell query, the cell's box). Objects `boxes` has no box for are left out.
    pub fn exact<B: BoxSource<D>>(self, boxes: B) -> ExactCandidates<'i, D, S, K, B> {
        ExactCandidates {
            candidates: self,
            boxes,
        }
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel> IntoIterator for Candidates<'i, D, S, K> {
    type Item = ObjectId;
    type IntoIter = CandidateIds<'i, D, S, K>;

    fn into_iter(self) -> Self::IntoIter {
        CandidateIds::new(self.index, self.plan)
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
    boxes: B,
}

impl<'i, const D: usize, S: Storage, K: Kernel, B: BoxSource<D>> ExactCandidates<'i, D, S, K, B> {
    /// The ids, in the order of [`Candidates::iter`].
    pub fn iter(&self) -> impl Iterator<Item = ObjectId> + '_ {
        let query = self.candidates.query;
        self.candidates
            .iter()
            .filter(move |&id| self.boxes.overlaps(id, &query))
    }

    /// Calls `visit` with every id until it returns `Break(b)`; returns that `Break(b)`,
    /// or `Continue(())` after the last one.
    #[inline]
    pub fn for_each<R>(&self, mut visit: impl FnMut(ObjectId) -> ControlFlow<R>) -> ControlFlow<R> {
        let query = &self.candidates.query;
        self.candidates.for_each(|id| {
            if self.boxes.overlaps(id, query) {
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
        let query = &self.candidates.query;
        let _ = visit_slots(index, &self.candidates.plan, 0, |slot| -> ControlFlow<()> {
            if self.boxes.overlaps(index.id_at(slot), query) {
                set_bit(dst, slot, true);
            }
            ControlFlow::Continue(())
        });
        Ok(())
    }
}

/// The ids of [`Candidates`], as an iterator: one result word at a time, computed from the
/// masks when the previous one is used up (with summaries, only the words they allow).
#[derive(Clone, Debug)]
pub struct CandidateIds<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    plan: Plan,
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
    /// The unvisited bits of the current result word, and the slot of its bit 0.
    word: u64,
    base: usize,
}

impl<'i, const D: usize, S: Storage, K: Kernel> CandidateIds<'i, D, S, K> {
    fn new(index: &'i BinaryMasks<D, S, K>, plan: Plan) -> Self {
        let w = index.words_per_mask();
        let parts = index.storage.parts();
        let (summaries, sw) = if index.options.summaries && w > 1 {
            (parts.summaries, index.summary_words_per_mask())
        } else {
            (&[][..], 0)
        };
        Self {
            index,
            plan,
            masks: parts.masks,
            w,
            summaries,
            sw,
            next: 0,
            pending: 0,
            pending_base: 0,
            word: 0,
            base: 0,
        }
    }

    /// Loads the next non-zero result word; `false` when there is none.
    #[inline]
    fn refill(&mut self) -> bool {
        while self.word == 0 {
            let i = if self.sw == 0 {
                if self.next >= self.w {
                    return false;
                }
                self.next += 1;
                self.next - 1
            } else {
                while self.pending == 0 {
                    if self.next >= self.sw {
                        return false;
                    }
                    self.pending = plan_word(&self.plan, self.summaries, self.sw, self.next);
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
            self.word = plan_word(&self.plan, self.masks, self.w, i);
            self.base = 64 * i;
        }
        true
    }
}

impl<const D: usize, S: Storage, K: Kernel> Iterator for CandidateIds<'_, D, S, K> {
    type Item = ObjectId;

    #[inline]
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
