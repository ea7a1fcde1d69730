//! The broad phase: self pairs in `O(p + pairs)` words when the slots are in sweep order.
//!
//! # The algorithm
//! When the live slots are sorted by the first slice they cover along one axis `x` (the
//! *sweep axis*; [`IdOrder::Sweep`](crate::IdOrder::Sweep) numbers objects that way, and a
//! caller may simply build from boxes sorted by their lower `x` face), the partners `b > a`
//! of object `a` at slice granularity are exactly the slots after `a` whose first `x`
//! slice is at most `a`'s last one: one contiguous run of slots starting right after `a`.
//! So for each object the broad phase reads only the words of that run, ANDs the object's
//! masks on the other axes into them (the `x` masks only tell where the run ends: the first
//! live slot missing from `a`'s `x` masks), and, with the caller's boxes, applies the exact
//! box test to every surviving bit at once. Each pair is found once, from its lower slot;
//! no scratch is needed at all.
//!
//! The run holds the objects whose lower face lies within the object's extent on the
//! sweep axis, `p·w` of them for boxes of width `w`, read 64 per word. That is far less
//! than the old per-object region query over every word above the object (`O(p²/64)`
//! words in all), but it is not `O(p + pairs)` in 2 or 3 dimensions: at constant overlap
//! `w` shrinks only as `p^(-1/k)`, so the run grows as `p^(1 - 1/k)` (measured in the
//! `pairs` bench: the time per pair and object rises about 10× from 10^3 to 10^6 boxes in
//! 3D). With the caller's boxes in exact sweep order the run ends at the first box that
//! starts after the object ends, and the sweep axis's masks are not read at all.
//!
//! # Why sweep order and not Morton order or cells
//! Morton-ordered ids with summaries (the region query per object over the slots above it,
//! which is also the fallback below) is measured beside the sweep in the `pairs` bench
//! (`benches/results/pairs.md`): the partners lie in few words there too, but nothing short
//! of the summaries says which, and the summary level alone is `p/4096` words per mask and
//! object, so the cost stays quadratic with a small constant. A cell-by-cell formulation
//! with a reference-point rule (report a pair only in the cell holding the maximum of both
//! boxes' first slices) was not built: it visits all `M^k` cells, each an AND over `W`
//! words, `O(M^k·W)` before a single pair, where the sweep run is contiguous, needs no
//! summaries and no per-cell work.
//!
//! # The tiled sweep
//! [`IdOrder::Tiled`](crate::IdOrder::Tiled) orders the slots by column (tiles one widest
//! box wide on the other axes) and then by lower face, and exact pairs then take the tiled
//! sweep (`query/tiled.rs`): `O(1)` boxes per object and neighbour column, `O(p + pairs)`
//! in all, boxes read instead of mask words. Which of the two is faster depends on the
//! scene: the `pairs` bench measures both side by side (`benches/results/pairs.md`). When a
//! few very wide boxes make the tiles coarse, `IdOrder::Tiled` numbers the objects in the
//! global sweep order instead.
//!
//! Without sweep order (after inserts, or moves that changed an object's first slice on
//! the sweep axis past a neighbour's) the index falls back to one region query per object
//! over the slots above it, and [`BinaryMasks::reorder`] restores the order.

use core::ops::{ControlFlow, Range};

use super::candidates::BoxSource;
use super::plan::Visit;
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::layout::Layout;
use crate::{Aabb, BinaryMasks, CellRange, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The axis along which the live slots are sorted by their first covered slice, if they
    /// are: then self pairs read only `O(p + pairs)` words. Set by `build` and `reorder`,
    /// kept by removals and by moves and inserts that keep the order. Always `None`
    /// without the `sweeps` feature (which the sweep belongs to).
    pub fn sweep_axis(&self) -> Option<usize> {
        self.known_sweep_axis()
    }

    /// The sweep axis, if known (never without the `sweeps` feature), as an axis number.
    #[inline]
    pub(crate) fn known_sweep_axis(&self) -> Option<usize> {
        self.sweep_axis
            .filter(|_| cfg!(feature = "sweeps"))
            .map(usize::from)
    }

    /// Records the sweep axis (kept in a byte; an axis past a byte is none).
    #[inline]
    pub(crate) fn set_sweep_axis(&mut self, axis: Option<usize>) {
        self.sweep_axis = axis.and_then(|a| u8::try_from(a).ok());
    }

    /// Whether the slots are in tiled order (see [`IdOrder::Tiled`](crate::IdOrder::Tiled)
    /// and [`crate::query::broad_phase`]): exact self pairs then take the tiled sweep,
    /// `O(p + pairs)`. Set by `build` and `reorder` with ids in `IdOrder::Tiled`, and by
    /// [`BinaryMasks::build_for_pairs`] with plain ids and boxes given in tiled order;
    /// cleared by any insert, move or removal. Always `false` without the `sweeps` feature.
    pub fn is_tiled(&self) -> bool {
        self.tiling().is_some()
    }

    /// The pairs whose lower slot lies in `slots`: with `boxes`, those whose boxes
    /// overlap exactly; without, every candidate pair. Sweep when the order allows it,
    /// else one region query per object.
    pub(crate) fn sweep_or_region_pairs<R, B: BoxSource<D>>(
        &self,
        slots: Range<usize>,
        boxes: Option<&B>,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let slots = slots.start.min(self.capacity())..slots.end.min(self.capacity());
        if let (Some(boxes), Some(_)) = (boxes, self.tiling()) {
            if let Some(flow) = self.tiled_pairs(slots.clone(), boxes, visit) {
                return flow;
            }
        }
        match self.known_sweep_axis().filter(|&axis| axis < D) {
            Some(axis) => self.sweep_pairs(axis, slots, boxes, visit),
            None => self.region_pairs(slots, boxes, visit),
        }
    }

    /// The slices live slot `a` covers: from its box when the caller gave boxes (`O(1)`),
    /// else read from the masks. `None`: the caller has no usable box for it.
    #[inline]
    fn pair_range<B: BoxSource<D>>(
        &self,
        id: ObjectId,
        slot: usize,
        boxes: Option<&B>,
    ) -> Option<(CellRange<D>, Option<Aabb<D>>)> {
        match boxes {
            Some(boxes) => {
                let b = boxes.get(id)?;
                Some((self.grid.cover(&b).ok()?, Some(b)))
            }
            None => Some((self.cells_of_live(slot as ObjectId), None)),
        }
    }

    /// The sweep formulation (slots sorted by first slice along `axis`).
    fn sweep_pairs<R, B: BoxSource<D>>(
        &self,
        axis: usize,
        slots: Range<usize>,
        boxes: Option<&B>,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let w = self.words_per_mask();
        let parts = self.storage.parts();
        let (live, masks) = (parts.live, parts.masks);
        // With boxes in exact sweep order the exact test decides the sweep axis and the
        // boxes where the run ends, so the sweep masks are not read.
        let exact_order = self.sweep_exact && boxes.is_some();
        for a in self.slots_in(slots) {
            let id_a = self.id_at(a);
            let Some((range, box_a)) = self.pair_range(id_a, a, boxes) else {
                continue;
            };
            let terms = SweepTerms::new(self, &range, axis, masks);
            // Bits strictly above `a` in its own word.
            let mut above = !1u64 << (a % 64);
            for i in a / 64..w {
                let run = if exact_order { !0 } else { terms.sweep_word(i) };
                let mut hits = terms.other_words(i) & run & above;
                while hits != 0 {
                    let b = 64 * i + hits.trailing_zeros() as usize;
                    hits &= hits - 1;
                    let id_b = self.id_at(b);
                    if id_b == id_a {
                        continue; // two slots with one id: only a corrupt reopened map
                    }
                    let overlaps = match (&box_a, boxes) {
                        (Some(box_a), Some(boxes)) => boxes.overlaps(id_b, box_a),
                        _ => true,
                    };
                    if overlaps {
                        visit(id_a.min(id_b), id_a.max(id_b))?;
                    }
                }
                let later = live.get(i).copied().unwrap_or(0) & above;
                above = !0;
                if later == 0 {
                    continue;
                }
                if let (Some(box_a), Some(boxes), true) = (&box_a, boxes, exact_order) {
                    // Sorted by the exact face: the run ends at the first slot starting
                    // after `a` ends; the last live slot of this word tells.
                    let last = 64 * i + 63 - later.leading_zeros() as usize;
                    if let Some(b) = boxes.get(self.id_at(last)) {
                        if b.lo[axis] > box_a.hi[axis] {
                            break;
                        }
                        continue;
                    }
                }
                // A live slot after `a` outside `a`'s sweep slices starts after them, and so
                // does every later slot: the run ends in this word.
                if later & !run != 0 {
                    break;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// Without sweep order: one region query per object over the slots above it.
    fn region_pairs<R, B: BoxSource<D>>(
        &self,
        slots: Range<usize>,
        boxes: Option<&B>,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let mut stopped = None;
        for a in self.slots_in(slots) {
            let id_a = self.id_at(a);
            let Some((range, box_a)) = self.pair_range(id_a, a, boxes) else {
                continue;
            };
            let plan = self.plan(&range);
            let mut visit_b = |b: usize| {
                let id_b = self.id_at(b);
                let overlaps = match (&box_a, boxes) {
                    (Some(box_a), Some(boxes)) => boxes.overlaps(id_b, box_a),
                    _ => true,
                };
                if id_b == id_a || !overlaps {
                    return ControlFlow::Continue(());
                }
                match visit(id_a.min(id_b), id_a.max(id_b)) {
                    ControlFlow::Continue(()) => ControlFlow::Continue(()),
                    ControlFlow::Break(b) => {
                        stopped = Some(b);
                        ControlFlow::Break(())
                    }
                }
            };
            let _ = self.run_plan(&plan, a + 1, &mut Visit(&mut visit_b));
            if let Some(b) = stopped.take() {
                return ControlFlow::Break(b);
            }
        }
        ControlFlow::Continue(())
    }

    /// The live slots in `range`, in increasing order.
    fn slots_in(&self, range: Range<usize>) -> impl Iterator<Item = usize> + '_ {
        let live = self.live_mask();
        let (start, stop) = (range.start, range.end);
        let (first, end) = (start / 64, stop.div_ceil(64).min(live.len()));
        let words = live.get(first..end).unwrap_or(&[]);
        words.iter().enumerate().flat_map(move |(k, &word)| {
            let i = first + k;
            let mut word = word;
            core::iter::from_fn(move || loop {
                if word == 0 {
                    return None;
                }
                let slot = 64 * i + word.trailing_zeros() as usize;
                word &= word - 1;
                if start <= slot && slot < stop {
                    return Some(slot);
                }
            })
        })
    }
}

/// One object's masks for the sweep: per axis the run of masks whose OR (plain layout) or
/// the two masks whose AND (prefix/suffix) is the set of objects sharing a slice with it.
struct SweepTerms<'a, const D: usize> {
    layout: Layout,
    w: usize,
    /// The sweep axis's masks.
    sweep: &'a [u64],
    /// The other axes' masks, one entry per axis (empty for the sweep axis).
    others: [&'a [u64]; D],
}

impl<'a, const D: usize> SweepTerms<'a, D> {
    fn new<S: Storage, K: Kernel>(
        index: &BinaryMasks<D, S, K>,
        range: &CellRange<D>,
        sweep_axis: usize,
        masks: &'a [u64],
    ) -> Self {
        let w = index.words_per_mask();
        let layout = index.options.layout;
        let axis_masks = |axis: usize| -> &'a [u64] {
            let (Some(&lo), Some(&hi)) = (range.lo.get(axis), range.hi.get(axis)) else {
                return &[];
            };
            let (first, count) = match layout {
                Layout::Slices => (index.low_mask_index(axis, lo), (hi - lo) as usize + 1),
                // H[lo] then L[hi]: two masks `M` apart, kept as the run between them and
                // read at its two ends.
                Layout::PrefixSuffix => {
                    let (low, high) = (
                        index.low_mask_index(axis, hi),
                        index.high_mask_index(axis, lo),
                    );
                    (low, high - low + 1)
                }
            };
            masks.get(first * w..(first + count) * w).unwrap_or(&[])
        };
        let mut others = [&[][..]; D];
        for (axis, slot) in others.iter_mut().enumerate() {
            if axis != sweep_axis {
                *slot = axis_masks(axis);
            }
        }
        Self {
            layout,
            w,
            sweep: axis_masks(sweep_axis),
            others,
        }
    }

    /// Word `i` of the set of objects sharing a slice with the object on one axis.
    #[inline(always)]
    fn axis_word(&self, run: &[u64], i: usize) -> u64 {
        match self.layout {
            Layout::Slices => {
                let (mut acc, mut k) = (0, i);
                while let Some(&m) = run.get(k) {
                    acc |= m;
                    k += self.w;
                }
                acc
            }
            Layout::PrefixSuffix => {
                let low = run.get(i).copied().unwrap_or(0);
                let high = run
                    .len()
                    .checked_sub(self.w)
                    .and_then(|last| run.get(last + i))
                    .copied()
                    .unwrap_or(0);
                low & high
            }
        }
    }

    /// Word `i` of the sweep axis's set.
    #[inline(always)]
    fn sweep_word(&self, i: usize) -> u64 {
        self.axis_word(self.sweep, i)
    }

    /// Word `i` of the AND of the other axes' sets.
    #[inline(always)]
    fn other_words(&self, i: usize) -> u64 {
        self.others
            .iter()
            .filter(|run| !run.is_empty())
            .fold(!0, |acc, run| acc & self.axis_word(run, i))
    }
}

/// Follows slice ranges in slot order to tell on which axes the first slice never
/// decreases, and which axis a sweep should use.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SweepTracker<const D: usize> {
    previous: Option<[u32; D]>,
    previous_face: Option<[f32; D]>,
    sorted: [bool; D],
    exactly: [bool; D],
    lowest: [u32; D],
    highest: [u32; D],
    width_sum: [u64; D],
    widest: [f32; D],
    count: u64,
}

impl<const D: usize> SweepTracker<D> {
    pub(crate) fn new() -> Self {
        Self {
            previous: None,
            previous_face: None,
            sorted: [true; D],
            exactly: [true; D],
            lowest: [u32::MAX; D],
            highest: [0; D],
            width_sum: [0; D],
            widest: [0.0; D],
            count: 0,
        }
    }

    /// The next slot's slices and box.
    pub(crate) fn push(&mut self, range: &CellRange<D>, b: &Aabb<D>) {
        for axis in 0..D {
            let lo = range.lo[axis];
            if let Some(previous) = self.previous {
                self.sorted[axis] &= previous[axis] <= lo;
            }
            if let Some(previous) = self.previous_face {
                self.exactly[axis] &= previous[axis] <= b.lo[axis];
            }
            self.lowest[axis] = self.lowest[axis].min(lo);
            self.highest[axis] = self.highest[axis].max(lo);
            let width = u64::from(range.hi[axis].saturating_sub(lo)) + 1;
            self.width_sum[axis] = self.width_sum[axis].saturating_add(width);
            self.widest[axis] = self.widest[axis].max(b.hi[axis] - b.lo[axis]);
        }
        self.previous = Some(range.lo);
        self.previous_face = Some(b.lo);
        self.count += 1;
    }

    /// How many box widths the first slices span on `axis` (the larger, the fewer objects a
    /// sweep along it meets per object): `span / mean width = span · count / widths`, kept
    /// as the pair `(span, widths)`; `count` is the same on every axis, so [`Self::wider`]
    /// compares spreads exactly, in integers (no floating point).
    fn spread(&self, axis: usize) -> (u128, u128) {
        let (Some(&high), Some(&low), Some(&widths)) = (
            self.highest.get(axis),
            self.lowest.get(axis),
            self.width_sum.get(axis),
        ) else {
            return (0, 1);
        };
        if self.count == 0 || widths == 0 {
            return (0, 1);
        }
        (u128::from(high.saturating_sub(low)) + 1, u128::from(widths))
    }

    /// Whether the spread on axis `a` is larger than on axis `b`: `span_a / widths_a >
    /// span_b / widths_b`, cross-multiplied (spans are at most 2^32, widths below 2^64, so
    /// the products fit a `u128`).
    fn wider(&self, a: usize, b: usize) -> bool {
        let ((span_a, widths_a), (span_b, widths_b)) = (self.spread(a), self.spread(b));
        span_a * widths_b > span_b * widths_a
    }

    /// The axis a sweep order should sort along: the largest [`Self::spread`].
    pub(crate) fn best_axis(&self) -> usize {
        (0..D).fold(
            0,
            |best, axis| {
                if self.wider(axis, best) {
                    axis
                } else {
                    best
                }
            },
        )
    }

    /// The widest box seen, per axis.
    pub(crate) fn widest(&self) -> [f32; D] {
        self.widest
    }

    /// How many boxes were seen.
    pub(crate) fn count(&self) -> u64 {
        self.count
    }

    /// Whether the slots seen are sorted by the boxes' exact lower faces on `axis`.
    pub(crate) fn exactly_sorted(&self, axis: Option<usize>) -> bool {
        axis.and_then(|a| self.exactly.get(a))
            .copied()
            .unwrap_or(false)
    }

    /// The best axis on which the slots seen are sorted, if any.
    pub(crate) fn sorted_axis(&self) -> Option<usize> {
        (0..D)
            .filter(|&axis| self.sorted[axis])
            .fold(None, |best, axis| match best {
                Some(b) if !self.wider(axis, b) => Some(b),
                _ => Some(axis),
            })
    }
}

/// An order-preserving `u32` key of a finite `f32` (for sorting by a coordinate).
pub(crate) fn coordinate_key(x: f32) -> u32 {
    let bits = x.to_bits();
    if bits >> 31 == 1 {
        !bits
    } else {
        bits | 1 << 31
    }
}

#[cfg(test)]
mod tests {
    use core::ops::ControlFlow;

    use crate::storage::ArrayStorage;
    use crate::{Aabb, BinaryMasks, Grid, ObjectId};

    /// 320 objects: 5 words per mask, past the small indexes' bit-parallel pairs (260,
    /// still 5 words, under Miri, which runs the quadratic brute force slowly).
    const N: usize = if cfg!(miri) { 260 } else { 320 };

    /// Boxes of side 0.05 to 0.1 in the unit cube, sorted by their lower x face (so `build`
    /// finds the sweep order along x), from a fixed seed.
    fn sorted_boxes() -> [Aabb<3>; N] {
        let mut state = 0x2012_u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); N];
        for b in boxes.iter_mut() {
            let lo = [next() * 0.9, next() * 0.9, next() * 0.9];
            *b = Aabb::new(lo, lo.map(|x| x + 0.05 + next() * 0.05));
        }
        boxes.sort_unstable_by(|a, b| a.lo[0].total_cmp(&b.lo[0]));
        boxes
    }

    /// Exact self pairs, their count and the candidate count are the same whether the sweep
    /// answers (the `sweeps` feature, which alone makes the order known) or one region
    /// query per object does: both equal brute force.
    #[test]
    fn pairs_with_or_without_the_sweep_equal_brute_force() {
        let boxes = sorted_boxes();
        let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 16).expect("valid grid");
        let mut storage = ArrayStorage::<3, 16, 5, 0, 0, 0>::new();
        let mut index = BinaryMasks::new(grid, &mut storage).expect("room for the grid");
        index.build(&boxes).expect("finite boxes");
        assert_eq!(index.sweep_axis().is_some(), cfg!(feature = "sweeps"));

        let (mut found, mut sum) = (0usize, 0u64);
        let mix = |a: ObjectId, b: ObjectId| u64::from(a) * 1_000_003 + u64::from(b);
        let _ = index.pairs().exact(&boxes[..]).for_each(|a, b| {
            assert!(a < b, "each pair once, lower id first");
            (found, sum) = (found + 1, sum.wrapping_add(mix(a, b)));
            ControlFlow::<()>::Continue(())
        });
        let (mut brute, mut brute_sum, mut candidates) = (0usize, 0u64, 0usize);
        let ranges = boxes.map(|b| grid.cover(&b).expect("in the grid"));
        for (a, (box_a, range_a)) in boxes.iter().zip(&ranges).enumerate() {
            for (b, (box_b, range_b)) in boxes.iter().zip(&ranges).enumerate().skip(a + 1) {
                candidates += usize::from(
                    (0..3)
                        .all(|k| range_a.lo[k] <= range_b.hi[k] && range_b.lo[k] <= range_a.hi[k]),
                );
                if box_a.intersects(box_b) {
                    brute += 1;
                    brute_sum = brute_sum.wrapping_add(mix(a as ObjectId, b as ObjectId));
                }
            }
        }
        assert!(brute > 100, "the scene has pairs to find: {brute}");
        assert_eq!((found, sum), (brute, brute_sum));
        // Two slot ranges (the unit of parallel work) give the same pairs between them.
        let (mut parts, mut parts_sum) = (0usize, 0u64);
        for slots in [0..N / 2, N / 2..N] {
            let exact = index.pairs().exact(&boxes[..]);
            let _ = exact.for_each_from_slots(slots, |a, b| {
                (parts, parts_sum) = (parts + 1, parts_sum.wrapping_add(mix(a, b)));
                ControlFlow::<()>::Continue(())
            });
        }
        assert_eq!((parts, parts_sum), (brute, brute_sum));
        assert_eq!(index.pairs().exact(&boxes[..]).count(), brute);
        assert_eq!(index.pairs().count(), candidates);
    }
}
