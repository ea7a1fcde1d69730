//! The tiled sweep: exact self pairs in `O(p + pairs)` when the slots are in tiled order.
//!
//! # The order
//! The axes other than the sweep axis `x` are cut into tiles at least as wide as the widest
//! box ([`Tiling`]), so a box covers at most two tiles on each of them and two overlapping
//! boxes have lower corners in the same or adjacent tiles. A *column* is one tile on every
//! non-sweep axis (all of `x`). [`IdOrder::Tiled`](crate::IdOrder::Tiled) numbers the
//! objects column by column (columns in mixed-radix order, the first non-sweep axis the
//! fastest), and within a column by the exact lower face on `x`.
//!
//! # The pairs
//! Object `a`'s partners `b` above it in slot order lie in `a`'s own column after it, with
//! `b.lo.x <= a.hi.x` (one contiguous run from `a + 1`), or in one of the neighbouring
//! columns that come later in column order (4 of the 8 neighbours in 3D, 1 of 2 in 2D). In
//! each such column they are one contiguous run too: from the first box whose lower face is
//! within the widest box width below `a.lo.x` (a forward cursor per neighbour column, moved
//! as `a` walks its own column, so no search per object) to the last one starting before
//! `a.hi.x`. With tiles one box wide a run holds `O(1)` boxes whatever `p`, so the whole
//! pass costs `O(p + pairs)`. Each pair is reported once: from the lower slot of its column
//! or, across columns, from the earlier column. The box test is the filter: the run's boxes
//! are read in slot order anyway (to find where it ends), and the six comparisons cost less
//! than reading the two other axes' mask words of a run this short (measured in the
//! `pairs` bench; see `benches/results/pairs.md`).
//!
//! # Why not cell by cell
//! A cell-by-cell formulation (every pair reported in the cell holding the lower corner of
//! the boxes' intersection) visits every cell of every box, `O(2^k)` cells per object
//! with the cell size of the tiles, each an AND over the cell's words, and needs cell lists
//! or masks per cell; the tiled sweep visits `(3^(k-1) + 1) / 2` runs per object and reads
//! only boxes. It was not built (see the crate README's broad-phase section).
//!
//! # What is trusted
//! Nothing: before any pair is reported the slots the pass will read are checked to be in
//! tiled order under the boxes the caller gave, every box finite, not inverted and no wider
//! than the tiling allows. If anything fails (boxes that are not the index's, a missing
//! box, slots freed by removals) the caller falls back to the region query per object.

use core::ops::{ControlFlow, Range};

use super::candidates::BoxSource;
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Grid, Storage};

/// Most tiles per axis: column numbers must fit the 32-bit sort key.
const MAX_TILES: u32 = 1 << 16;

/// Most boxes per column on average for a tiling to be chosen (see [`Tiling::new`]).
const MAX_PER_COLUMN: u64 = 256;

/// Later neighbour columns swept together (each object read once per batch): 4 in 3D, 1
/// in 2D with tiles one box wide.
const NEIGHBOUR_BATCH: usize = 16;

/// Most neighbour offsets a column may have (`(2·span + 1)` per non-sweep axis multiplied):
/// past that the boxes are too wide for tiles to help, and no tiling is chosen.
const MAX_OFFSETS: u32 = 729;

/// How the boxes of an index are cut into columns: per axis an origin and a scale (the
/// quantisation `q(x) = floor((x - origin) · scale)`, clamped to `0..cells`), and on every
/// axis but the sweep axis the tile is one quantisation cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tiling<const D: usize> {
    /// The sweep axis.
    pub(crate) sweep: usize,
    origin: [f32; D],
    scale: [f32; D],
    cells: [u32; D],
    /// Most cells any box covers minus one, per axis: the neighbour range on a non-sweep
    /// axis, the cursor's reach on the sweep axis.
    span: [u32; D],
    /// Column number stride per axis: 0 on the sweep axis.
    stride: [u64; D],
}

impl<const D: usize> Tiling<D> {
    /// The tiling for `count` boxes whose widest extent per axis is `widest`, swept along
    /// `sweep`: on the other axes tiles at least `widest` wide (no more tiles per axis than
    /// boxes, and column numbers below `u32::MAX`), on the sweep axis eight cells per
    /// widest box (the cursor's resolution). `None` when no tiling exists.
    pub(crate) fn new(grid: &Grid<D>, sweep: usize, widest: [f32; D], count: u64) -> Option<Self> {
        let domain = grid.domain();
        let mut origin = [0.0f32; D];
        // `f32` throughout: firmware without a double-precision FPU links no soft-float
        // code for this. A domain wider than `f32::MAX` has no tiling.
        let mut extents = [0.0f32; D];
        let mut cells = [1u32; D];
        let most = u32::try_from(count)
            .unwrap_or(MAX_TILES)
            .clamp(1, MAX_TILES);
        for axis in 0..D {
            let (lo, hi) = (*domain.lo.get(axis)?, *domain.hi.get(axis)?);
            let extent = hi - lo;
            let width = *widest.get(axis)?;
            if extent <= 0.0 || !extent.is_finite() || !width.is_finite() || width < 0.0 {
                return None;
            }
            let (per_box, most) = if axis == sweep {
                (8.0, MAX_TILES)
            } else {
                (1.0, most)
            };
            // A hair fewer cells than fit, so rounding never makes a box cover three;
            // `as` truncates (the floor of a positive number) and saturates.
            let fit = extent / width.max(extent * 1e-7) * per_box * (1.0 - 1e-6);
            *cells.get_mut(axis)? = (fit as u32).clamp(1, most);
            *origin.get_mut(axis)? = lo;
            *extents.get_mut(axis)? = extent;
        }
        // Column numbers must fit the 32-bit sort key: halve the finest axis until they do.
        let columns = |cells: &[u32; D]| {
            (0..D)
                .filter(|&a| a != sweep)
                .map(|a| u64::from(cells.get(a).copied().unwrap_or(1)))
                .fold(1u64, |n, c| n.saturating_mul(c))
        };
        while columns(&cells) >= u64::from(u32::MAX) {
            let finest = (0..D)
                .filter(|&a| a != sweep)
                .max_by_key(|&a| cells.get(a).copied().unwrap_or(0))?;
            let c = cells.get_mut(finest)?;
            *c = (*c / 2).max(1);
        }
        // A few wide boxes make tiles so coarse that a column holds a large part of the
        // scene: then the global sweep, whose masks skip 64 boxes a word, does better.
        if D > 1 && count > columns(&cells).saturating_mul(MAX_PER_COLUMN) {
            return None;
        }
        let mut scale = [0.0f32; D];
        let mut stride = [0u64; D];
        let mut next = 1u64;
        for axis in 0..D {
            let n = *cells.get(axis)?;
            *scale.get_mut(axis)? = n as f32 / *extents.get(axis)?;
            if axis != sweep {
                *stride.get_mut(axis)? = next;
                next = next.saturating_mul(u64::from(n));
            }
        }
        Some(Self {
            sweep,
            origin,
            scale,
            cells,
            span: [0; D],
            stride,
        })
    }

    /// This tiling with the spans measured over `boxes` (every box checked); `None` if a
    /// box is bad or the neighbourhoods would be too large.
    pub(crate) fn measured<'b>(mut self, boxes: impl Iterator<Item = &'b Aabb<D>>) -> Option<Self> {
        let mut span = [0u32; D];
        for b in boxes {
            b.check().ok()?;
            for (axis, s) in span.iter_mut().enumerate() {
                *s = (*s).max(self.cell_span(b, axis));
            }
        }
        self.span = span;
        let offsets = (0..D).filter(|&a| a != self.sweep).try_fold(1u32, |n, a| {
            let s = *self.span.get(a)?;
            n.checked_mul(s.checked_mul(2)?.checked_add(1)?)
        })?;
        (offsets <= MAX_OFFSETS).then_some(self)
    }

    /// Quantisation cell of coordinate `x` on `axis` (monotone in `x`).
    #[inline(always)]
    fn cell(&self, axis: usize, x: f32) -> u32 {
        let (Some(&o), Some(&s), Some(&n)) = (
            self.origin.get(axis),
            self.scale.get(axis),
            self.cells.get(axis),
        ) else {
            return 0;
        };
        // `as` saturates: below the origin is cell 0, past the end the last cell.
        (((x - o) * s) as u32).min(n.saturating_sub(1))
    }

    /// Cells box `b` covers on `axis`, minus one.
    #[inline(always)]
    fn cell_span(&self, b: &Aabb<D>, axis: usize) -> u32 {
        let (Some(&lo), Some(&hi)) = (b.lo.get(axis), b.hi.get(axis)) else {
            return 0;
        };
        self.cell(axis, hi).saturating_sub(self.cell(axis, lo))
    }

    /// The column number of box `b` (its lower corner's tiles).
    #[inline(always)]
    pub(crate) fn column(&self, b: &Aabb<D>) -> u64 {
        let mut c = 0u64;
        for (axis, (&lo, &stride)) in b.lo.iter().zip(&self.stride).enumerate() {
            if stride != 0 {
                c += u64::from(self.cell(axis, lo)) * stride;
            }
        }
        c
    }

    /// The sort key of box `b` within its column: its lower face on the sweep axis.
    #[inline(always)]
    pub(crate) fn sweep_face(&self, b: &Aabb<D>) -> f32 {
        b.lo.get(self.sweep).copied().unwrap_or(0.0)
    }

    /// Whether box `b` is one the tiling can hold (finite, not inverted, no wider than the
    /// measured spans), and if so its column.
    #[inline(always)]
    fn admit(&self, b: &Aabb<D>) -> Option<u64> {
        b.check().ok()?;
        let mut column = 0u64;
        for axis in 0..D {
            let (Some(&lo), Some(&hi), Some(&span), Some(&stride)) = (
                b.lo.get(axis),
                b.hi.get(axis),
                self.span.get(axis),
                self.stride.get(axis),
            ) else {
                return None;
            };
            let first = self.cell(axis, lo);
            if self.cell(axis, hi).saturating_sub(first) > span {
                return None;
            }
            column += u64::from(first) * stride;
        }
        Some(column)
    }

    /// Whether box `b` is one the tiling can hold.
    #[inline(always)]
    fn admits(&self, b: &Aabb<D>) -> bool {
        self.admit(b).is_some()
    }

    /// The largest column-number offset of a neighbour.
    fn max_offset(&self) -> u64 {
        self.stride
            .iter()
            .zip(&self.span)
            .map(|(&s, &n)| s * u64::from(n))
            .sum()
    }

    /// Calls `f` with every neighbour offset of column `column` that names an existing
    /// column later in column order (the column-number difference, positive).
    fn later_neighbours(&self, column: u64, mut f: impl FnMut(u64) -> ControlFlow<()>) {
        // Digits of the offset, `-span..=span` per non-sweep axis, as an odometer.
        let mut digit = [0i64; D];
        for (d, &s) in digit.iter_mut().zip(&self.span) {
            *d = -i64::from(s);
        }
        loop {
            let mut delta = 0i64;
            let mut valid = true;
            for axis in 0..D {
                let (Some(&stride), Some(&cells), Some(&d)) =
                    (self.stride.get(axis), self.cells.get(axis), digit.get(axis))
                else {
                    continue;
                };
                if stride == 0 {
                    continue;
                }
                let tile = ((column / stride) % u64::from(cells.max(1))) as i64;
                let moved = tile + d;
                valid &= (0..i64::from(cells)).contains(&moved);
                delta += d * stride as i64;
            }
            if valid && delta > 0 && f(delta as u64).is_break() {
                return;
            }
            // Next odometer position over the non-sweep axes.
            let mut axis = 0;
            loop {
                let (Some(d), Some(&s), Some(&stride)) = (
                    digit.get_mut(axis),
                    self.span.get(axis),
                    self.stride.get(axis),
                ) else {
                    return;
                };
                if stride != 0 && *d < i64::from(s) {
                    *d += 1;
                    break;
                }
                if stride != 0 {
                    *d = -i64::from(s);
                }
                axis += 1;
            }
        }
    }
}

/// Follows boxes in slot order to tell whether they are in tiled order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TileCheck<const D: usize> {
    tiling: Option<Tiling<D>>,
    previous: Option<(u64, f32)>,
}

impl<const D: usize> TileCheck<D> {
    /// A check of `tiling` (none without the `sweeps` feature: nothing would read it).
    pub(crate) fn new(tiling: Option<Tiling<D>>) -> Self {
        Self {
            tiling: tiling.filter(|_| cfg!(feature = "sweeps")),
            previous: None,
        }
    }

    /// The next slot's box.
    pub(crate) fn push(&mut self, b: &Aabb<D>) {
        let Some(t) = self.tiling else { return };
        let key = (t.column(b), t.sweep_face(b));
        let sorted = self
            .previous
            .is_none_or(|p| p.0 < key.0 || (p.0 == key.0 && p.1 <= key.1));
        if !sorted || !t.admits(b) {
            self.tiling = None;
        }
        self.previous = Some(key);
    }

    /// The tiling, if every box pushed kept it.
    pub(crate) fn result(&self) -> Option<Tiling<D>> {
        self.tiling
    }
}

/// One slot's box and column, as the check before the tiled pass reads them.
#[derive(Clone, Copy)]
struct Entry<const D: usize> {
    b: Aabb<D>,
    column: u64,
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The tiling of the slots, if `build` or `reorder` left them in tiled order (never
    /// without the `sweeps` feature).
    pub(crate) fn tiling(&self) -> Option<&Tiling<D>> {
        self.tiling.as_ref().filter(|_| cfg!(feature = "sweeps"))
    }

    /// The tiled sweep over the pairs whose lower slot lies in `slots`, or `None` (nothing
    /// visited) when the slots and `boxes` are not in tiled order.
    pub(crate) fn tiled_pairs<R, B: BoxSource<D>>(
        &self,
        slots: Range<usize>,
        boxes: &B,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> Option<ControlFlow<R>> {
        let t = self.tiling()?;
        let len = self.len;
        if !live_prefix(self.live_mask(), len) {
            return None;
        }
        let (r0, r1) = (slots.start.min(len), slots.end.min(len));
        if r0 >= r1 {
            return Some(ControlFlow::Continue(()));
        }
        let entry = |slot: usize| -> Option<Entry<D>> {
            let b = boxes.get(self.id_at(slot))?;
            let column = t.admit(&b)?;
            Some(Entry { b, column })
        };
        // The window the pass reads: from the first slot of `r0`'s column to the end of the
        // last column a neighbour of `r1 - 1`'s column can be. Check it all before
        // reporting anything.
        let first = entry(r0)?;
        let mut w0 = r0;
        let mut after = first;
        while let Some(before) = w0.checked_sub(1) {
            let e = entry(before)?;
            if e.column != first.column {
                break;
            }
            if e.b.lo.get(t.sweep) > after.b.lo.get(t.sweep) {
                return None;
            }
            after = e;
            w0 = before;
        }
        let mut w1 = len;
        let mut previous = (first.column, t.sweep_face(&first.b));
        let mut last_column = first.column;
        for slot in r0 + 1..len {
            let e = entry(slot)?;
            let key = (e.column, t.sweep_face(&e.b));
            if key.0 < previous.0 || (key.0 == previous.0 && key.1 < previous.1) {
                return None;
            }
            previous = key;
            if slot < r1 {
                last_column = e.column;
            } else if e.column > last_column.saturating_add(t.max_offset()) {
                w1 = slot;
                break;
            }
        }
        Some(self.tiled_pass(t, w0..w1, r0..r1, boxes, visit))
    }

    /// The pass itself over the checked `window`, for lower slots in `own`.
    fn tiled_pass<R, B: BoxSource<D>>(
        &self,
        t: &Tiling<D>,
        window: Range<usize>,
        own: Range<usize>,
        boxes: &B,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let sweep = t.sweep;
        let reach = t.span.get(sweep).copied().unwrap_or(0);
        // Every slot of the window was checked to have an admissible box.
        let (map, curve) = (self.ids_map(), self.options.curve_ids);
        let fetch = |slot: usize| {
            let id = if curve {
                map.id_at(slot)?
            } else {
                slot as ObjectId
            };
            boxes.get(id).map(|b| (id, b))
        };
        let column_of = |slot: usize| fetch(slot).map_or(u64::MAX, |(_, b)| t.column(&b));
        let mut start = window.start;
        while start < own.end {
            let column = column_of(start);
            let end = gallop(start, window.end, |s| column_of(s) > column);
            let (a0, a1) = (start.max(own.start), end.min(own.end));
            // The later neighbour columns' slot ranges, a batch at a time (one batch in
            // 2D and 3D), each with a forward cursor: `[start, cursor, end]`.
            let mut batch = [[0usize; 3]; NEIGHBOUR_BATCH];
            let mut filled = 0;
            let mut own_done = false;
            let mut from = end;
            let mut stopped = ControlFlow::Continue(());
            let mut sweep_batch = |batch: &mut [[usize; 3]], own_too: bool| {
                for a in a0..a1 {
                    let Some(ea) = fetch(a) else { continue };
                    if own_too {
                        run(&fetch, sweep, ea, a + 1..end, visit)?;
                    }
                    let low = t.cell(sweep, face(sweep, &ea.1)).saturating_sub(reach);
                    for [_, cursor, n1] in batch.iter_mut() {
                        while *cursor < *n1 {
                            match fetch(*cursor) {
                                Some((_, b)) if t.cell(sweep, face(sweep, &b)) < low => {
                                    *cursor += 1
                                }
                                _ => break,
                            }
                        }
                        run(&fetch, sweep, ea, *cursor..*n1, visit)?;
                    }
                }
                ControlFlow::Continue(())
            };
            t.later_neighbours(column, |delta| {
                let target = column + delta;
                let n0 = gallop(from, window.end, |s| column_of(s) >= target);
                let n1 = gallop(n0, window.end, |s| column_of(s) > target);
                from = n1;
                if n0 < n1 {
                    if let Some(slot) = batch.get_mut(filled) {
                        *slot = [n0, n0, n1];
                        filled += 1;
                    }
                }
                if filled == NEIGHBOUR_BATCH {
                    stopped = sweep_batch(&mut batch, !own_done);
                    own_done = true;
                    filled = 0;
                    if stopped.is_break() {
                        return ControlFlow::Break(());
                    }
                }
                ControlFlow::Continue(())
            });
            stopped?;
            sweep_batch(batch.get_mut(..filled).unwrap_or_default(), !own_done)?;
            start = end;
        }
        ControlFlow::Continue(())
    }
}

/// Lower face of `b` on `axis`.
#[inline(always)]
fn face<const D: usize>(axis: usize, b: &Aabb<D>) -> f32 {
    b.lo.get(axis).copied().unwrap_or(0.0)
}

/// Object `a`'s run in `slots` (sorted by lower face on `sweep`): the boxes starting no
/// later than `a` ends, each tested against `a`'s box.
#[inline(always)]
fn run<const D: usize, R>(
    fetch: &impl Fn(usize) -> Option<(ObjectId, Aabb<D>)>,
    sweep: usize,
    (ia, ba): (ObjectId, Aabb<D>),
    slots: Range<usize>,
    visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
) -> ControlFlow<R> {
    let end = ba.hi.get(sweep).copied().unwrap_or(0.0);
    for slot in slots {
        let Some((ib, bb)) = fetch(slot) else { break };
        if bb.lo.get(sweep).is_some_and(|&lo| lo > end) {
            break;
        }
        if bb.intersects(&ba) && ib != ia {
            visit(ia.min(ib), ia.max(ib))?;
        }
    }
    ControlFlow::Continue(())
}

/// The first position in `from..to` where `past` turns true (`past` false then true), by
/// galloping from `from`: `O(log d)` probes for an answer `d` positions on.
fn gallop(from: usize, to: usize, past: impl Fn(usize) -> bool) -> usize {
    if from >= to || past(from) {
        return from;
    }
    // `past(lo)` is false; find `hi` with `past(hi)` true or `hi == to`.
    let (mut lo, mut step) = (from, 1usize);
    let mut hi = loop {
        let probe = lo.saturating_add(step);
        if probe >= to {
            break to;
        }
        if past(probe) {
            break probe;
        }
        lo = probe;
        step = step.saturating_mul(2);
    };
    // Binary search in `(lo, hi]`.
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if past(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Whether exactly the first `len` slots are live.
fn live_prefix(live: &[u64], len: usize) -> bool {
    let (full, rest) = (len / 64, len % 64);
    let head = live.get(..full).is_some_and(|w| w.iter().all(|&x| x == !0));
    let partial = if rest == 0 { 0 } else { (1u64 << rest) - 1 };
    let next = live.get(full).copied().unwrap_or(0);
    let tail = live
        .get(full + 1..)
        .is_none_or(|w| w.iter().all(|&x| x == 0));
    head && next == partial && tail
}
