//! Self candidate pairs, the broad-phase question: every pair of objects whose slice
//! ranges overlap on every axis, each pair once. [`BinaryMasks::pairs`] gives a [`Pairs`]
//! value; the algorithm behind it is the private [`BinaryMasks::visit_pairs`] and
//! [`BinaryMasks::count_pair_slots`], so it can be replaced without touching the API.

use core::ops::ControlFlow;

use super::candidates::visit_slots;
use super::candidates::BoxSource;
use super::plan::Count;
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Storage};

/// The candidate pairs of an index: every two live objects whose slices meet on every axis,
/// each pair once as `(a, b)` with `a < b`.
#[derive(Clone, Copy, Debug)]
pub struct Pairs<'i, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The candidate pairs (the broad phase).
    pub fn pairs(&self) -> Pairs<'_, D, S, K> {
        Pairs { index: self }
    }

    /// For each object `a`: a box query over `a`'s own slices restricted to slots above
    /// `a`'s, so every pair is found once. Stops at the first `Break`.
    fn visit_pairs(
        &self,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if let Some(done) = self.small_pairs(None::<&&[Aabb<D>]>, &mut |a, b| visit(a, b)) {
            return done;
        }
        if self.known_sweep_axis().is_some() {
            let mut visit = |a, b| visit(a, b);
            return self.sweep_or_region_pairs(0..self.capacity(), None::<&&[Aabb<D>]>, &mut visit);
        }
        for a in self.slots() {
            let range = self.cells_of_live(a as ObjectId);
            let id_a = self.id_at(a);
            let small = self.small_words(&range);
            visit_slots(self, &range, small.as_ref(), a + 1, |b| {
                match self.id_at(b) {
                    // Two slots with one id: only a corrupt reopened map does that.
                    id_b if id_b == id_a => ControlFlow::Continue(()),
                    id_b => visit(id_a.min(id_b), id_a.max(id_b)),
                }
            })?;
        }
        ControlFlow::Continue(())
    }

    /// Number of candidate pairs, by popcount where slots are ids.
    fn count_pair_slots(&self) -> usize {
        if let Some(n) = self.small_pair_count(None::<&&[Aabb<D>]>) {
            return n;
        }
        if self.options.curve_ids || self.known_sweep_axis().is_some() {
            // Through the ids, so a corrupt map counts exactly what `visit_pairs` visits.
            let mut n = 0;
            let _ = self.visit_pairs(&mut |_, _| {
                n += 1;
                ControlFlow::Continue(())
            });
            return n;
        }
        let mut count = Count(0);
        for a in self.slots() {
            let range = self.cells_of_live(a as ObjectId);
            if let Some(small) = self.small_words(&range) {
                // Only the slots above `a`: its word's higher bits and the later words.
                let (word, bit) = (a / 64, a % 64);
                for (i, &w) in small.words().iter().enumerate().skip(word) {
                    let w = if i == word { w & (!1u64 << bit) } else { w };
                    count.0 += u64::from(w.count_ones());
                }
                continue;
            }
            let _ = self.run_plan(&self.plan(&range), a + 1, &mut count);
        }
        count.0 as usize
    }
}

impl<'i, const D: usize, S: Storage, K: Kernel> Pairs<'i, D, S, K> {
    /// Calls `visit(a, b)` with `a < b` for every candidate pair until it returns
    /// `Break(r)`; returns that `Break(r)`, or `Continue(())` after the last pair.
    pub fn for_each<R>(
        &self,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let mut stopped = None;
        let _ = self.index.visit_pairs(&mut |a, b| match visit(a, b) {
            ControlFlow::Continue(()) => ControlFlow::Continue(()),
            ControlFlow::Break(r) => {
                stopped = Some(r);
                ControlFlow::Break(())
            }
        });
        stopped.map_or(ControlFlow::Continue(()), ControlFlow::Break)
    }

    /// Number of candidate pairs.
    pub fn count(&self) -> usize {
        self.index.count_pair_slots()
    }

    /// The part of the pairs whose lower slot lies in `slots` (the unit of parallel work:
    /// disjoint slot ranges give disjoint pair sets whose union is every pair), until
    /// `Break(r)`.
    pub fn for_each_from_slots<R>(
        &self,
        slots: core::ops::Range<usize>,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        self.index
            .sweep_or_region_pairs(slots, None::<&&[Aabb<D>]>, &mut visit)
    }

    /// The pairs whose boxes, as `boxes` holds them, really overlap (the narrow phase).
    /// Pairs with an object `boxes` has no box for are left out.
    pub fn exact<B: BoxSource<D>>(self, boxes: B) -> ExactPairs<'i, D, S, K, B> {
        ExactPairs { pairs: self, boxes }
    }
}

/// The candidate pairs whose exact boxes overlap: see [`Pairs::exact`].
#[derive(Clone, Copy, Debug)]
pub struct ExactPairs<'i, const D: usize, S: Storage, K: Kernel, B> {
    pairs: Pairs<'i, D, S, K>,
    boxes: B,
}

impl<const D: usize, S: Storage, K: Kernel, B: BoxSource<D>> ExactPairs<'_, D, S, K, B> {
    /// The part of the overlapping pairs whose lower slot lies in `slots` (see
    /// [`Pairs::for_each_from_slots`]), until `Break(r)`.
    pub fn for_each_from_slots<R>(
        &self,
        slots: core::ops::Range<usize>,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        self.pairs
            .index
            .sweep_or_region_pairs(slots, Some(&self.boxes), &mut visit)
    }

    /// Calls `visit(a, b)` with `a < b` for every overlapping pair until `Break(r)`. In
    /// sweep order (see [`crate::query::broad_phase`]) the exact test is fused into the
    /// sweep, which reads only the words that can hold partners. In tiled order
    /// ([`BinaryMasks::is_tiled`]) the tiled sweep reads only `boxes`: pass the boxes the
    /// index was built from (they are checked to be in its order first; if they are not,
    /// the region query per object answers).
    pub fn for_each<R>(
        &self,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let index = self.pairs.index;
        if let Some(done) = index.small_pairs(Some(&self.boxes), &mut visit) {
            return done;
        }
        if index.known_sweep_axis().is_some() || index.tiling().is_some() {
            return index.sweep_or_region_pairs(0..index.capacity(), Some(&self.boxes), &mut visit);
        }
        self.pairs.for_each(|a, b| {
            let overlap = self
                .boxes
                .get(a)
                .is_some_and(|box_a| self.boxes.overlaps(b, &box_a));
            if overlap {
                visit(a, b)
            } else {
                ControlFlow::Continue(())
            }
        })
    }

    /// Number of overlapping pairs.
    pub fn count(&self) -> usize {
        if let Some(n) = self.pairs.index.small_pair_count(Some(&self.boxes)) {
            return n;
        }
        let mut n = 0usize;
        let _ = self.for_each(|_, _| -> ControlFlow<()> {
            n += 1;
            ControlFlow::Continue(())
        });
        n
    }
}
