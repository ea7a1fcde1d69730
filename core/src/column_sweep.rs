//! Self pairs by sweep and prune inside grid columns: `O(p + pairs)` for boxes of similar
//! size, allocation-free over two caller buffers.
//!
//! # The structure
//! One axis is the *sweep* axis (the one with the most box widths in the scene's extent);
//! the others are cut into tiles about three mean box widths wide. A *column* is one tile
//! on every non-sweep axis. Each box is entered in every column it overlaps (on average
//! under three in 3D with these tiles), and each column's entries are sorted by lower face
//! on the sweep axis, as structure-of-arrays `f32` lanes beside a word per entry (the
//! object id and, per non-sweep axis, whether the column holds the box's lower face).
//!
//! # The pairs
//! Within a column, entry `i` meets the entries after it that start on the sweep axis no
//! later than it ends: a short run, tested sixteen lanes at a time without a branch per lane
//! (the comparisons of a block make one bit mask). Two boxes that overlap share every
//! column holding the lower corner of their intersection, and exactly one column holds it:
//! the one where, on every non-sweep axis, at least one of the two boxes has its lower face
//! (the later lower face is the corner's). So each pair is reported once, with no
//! deduplication pass, and columns are independent (a parallel caller splits them).
//!
//! # Why not the mask index
//! [`BinaryMasks::pairs`](crate::BinaryMasks::pairs) answers from the slice masks, one
//! region query per object or a sweep over slots; both read words or boxes out of order and
//! branch on every candidate. Here every read is sequential and the test of a block is a
//! handful of vector comparisons: 3× parry3d's BVH traversal at 10^4 uniform boxes on the
//! machine of `benches/results/pairs.md`, where the mask paths are 3× slower than it.
//!
//! ```
//! use core::ops::ControlFlow;
//! use slicemask::column_sweep::ColumnPlan;
//! use slicemask::Aabb;
//!
//! let boxes = [
//!     Aabb::new([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
//!     Aabb::new([0.5, 0.5, 0.5], [2.0, 2.0, 2.0]),
//!     Aabb::new([3.0, 3.0, 3.0], [4.0, 4.0, 4.0]),
//! ];
//! let plan = ColumnPlan::new(&boxes)?;
//! let (mut floats, mut words) = ([0.0f32; 256], [0u32; 64]);
//! let floats = floats.get_mut(..plan.floats_len()).unwrap();
//! let words = words.get_mut(..plan.words_len()).unwrap();
//! let sweep = plan.fill(&boxes, floats, words)?;
//! let mut pairs = [(0, 0); 4];
//! let mut n = 0;
//! let _ = sweep.for_each_pair(|a, b| {
//!     pairs[n] = (a, b);
//!     n += 1;
//!     ControlFlow::<()>::Continue(())
//! });
//! assert_eq!(&pairs[..n], &[(0, 1)]);
//! # Ok::<(), slicemask::Error>(())
//! ```

use core::ops::{ControlFlow, Range};

use crate::index::ObjectId;
use crate::tiling::{Extent, Tiling};
use crate::{Aabb, Error, MAX_DIMS};
use wide::{f32x8, i32x8, CmpEq, CmpGe, CmpLe};

/// Lanes tested together: one bit mask per block of a run. 16 against 8 (AMD EPYC,
/// probe of the pass alone, one run): dragon res4 1.35×, gears 1.33×, SPD tetra 1.13×
/// faster, uniform 10^4 the same; 32 was slower on all four (longer blocks past the run).
const LANES: usize = 16;
const _: () = assert!(LANES.is_multiple_of(8), "whole vectors of 8");

/// Tile width on the non-sweep axes, in mean box widths: wider tiles enter fewer boxes
/// twice, narrower ones make shorter runs. 3 was the fastest of 1, 1.5, 2, 3 and 4 at
/// 10^4 and 10^5 uniform boxes (`benches/examples`-style probe, see the pairs bench).
const TILE_WIDTHS: f32 = 3.0;

/// Most entries per box on average: past that the tiles are coarsened (a few very large
/// boxes would otherwise be entered in a large part of the columns).
const ENTRIES_PER_BOX: usize = 4;

/// How a set of boxes is cut into columns, and the buffer lengths it needs. Made by
/// [`ColumnPlan::new`], which checks every box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnPlan<const D: usize> {
    /// The sweep axis.
    sweep: usize,
    /// The columns: tiles on every axis but the sweep axis (one tile there).
    tiling: Tiling<D>,
    columns: usize,
    entries: usize,
    objects: usize,
}

impl<const D: usize> ColumnPlan<D> {
    /// The plan for `boxes` (object `i` is `boxes[i]`). Errors: a box with a NaN or
    /// infinite coordinate ([`Error::NonFinite`]) or `lo > hi` ([`Error::InvertedBox`]),
    /// more objects than ids with `D - 1` flag bits can name ([`Error::CapacityExhausted`]).
    pub fn new(boxes: &[Aabb<D>]) -> Result<Self, Error> {
        const { assert!(D >= 1 && D <= MAX_DIMS, "1 to MAX_DIMS axes") };
        let objects = boxes.len();
        let most = max_objects::<D>();
        if objects > most {
            return Err(Error::CapacityExhausted { capacity: most });
        }
        let extent = Extent::of(boxes)?;
        // The sweep axis has the most widths in the extent (the runs along it are then
        // shortest); the others are tiled.
        let mut sweep = 0;
        let mut most = 0.0f32;
        for (axis, &r) in extent.resolution().iter().enumerate() {
            if r > most {
                (sweep, most) = (axis, r);
            }
        }
        let tiled = core::array::from_fn(|axis| axis != sweep);
        let (tiling, entries) = Tiling::new(boxes, &extent, tiled, TILE_WIDTHS, ENTRIES_PER_BOX);
        let plan = Self {
            sweep,
            tiling,
            columns: tiling.tile_count(),
            entries,
            objects,
        };
        // Entry numbers and column starts are `u32`.
        let most_entries = (u32::MAX as usize) - LANES;
        if plan.entries > most_entries {
            return Err(Error::CapacityExhausted {
                capacity: most_entries / ENTRIES_PER_BOX,
            });
        }
        Ok(plan)
    }

    /// The sweep axis.
    pub fn sweep_axis(&self) -> usize {
        self.sweep
    }

    /// Columns: tiles on every non-sweep axis multiplied.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Entries: the boxes counted once per column they overlap.
    pub fn entries(&self) -> usize {
        self.entries
    }

    /// The objects the plan was made for.
    pub fn objects(&self) -> usize {
        self.objects
    }

    /// Length of the `f32` buffer [`fill`](Self::fill) needs: `2·D` lanes of
    /// `entries + 8` floats.
    pub fn floats_len(&self) -> usize {
        self.stride().saturating_mul(2 * D)
    }

    /// Length of the `u32` buffer [`fill`](Self::fill) needs: a word per entry, 8 of
    /// padding, and the `columns + 1` column starts.
    pub fn words_len(&self) -> usize {
        self.stride().saturating_add(self.columns).saturating_add(1)
    }

    /// Floats per lane: the entries and a block of padding, so a block read never runs
    /// past the end.
    fn stride(&self) -> usize {
        self.entries.saturating_add(LANES)
    }

    /// Columns box `b` overlaps.
    fn entry_count(&self, b: &Aabb<D>) -> usize {
        self.tiling.span(b).tiles()
    }

    /// Calls `f(column, flags)` for every column box `b` overlaps (columns of boxes
    /// outside the planned extent are clamped to the edge tiles); bit `n` of `flags` says
    /// the column holds `b`'s lower face on the `n`-th non-sweep axis. Two overlapping
    /// boxes meet in exactly one column whose flags, OR'd, have all `D - 1` bits: the
    /// column holding the lower corner of their intersection (the rule that reports
    /// each pair once).
    pub fn for_each_column(&self, b: &Aabb<D>, mut f: impl FnMut(usize, u32)) {
        // The sweep axis's flag bit (always set: one tile there) is dropped.
        let below = (1u32 << self.sweep) - 1;
        self.tiling
            .for_each_tile(&self.tiling.span(b), |column, flags| {
                f(column, (flags & below) | (flags >> 1 & !below));
            });
    }

    /// Fills the buffers for `boxes` (the boxes this plan was made for) and returns the
    /// sweep over them. `floats` must be [`floats_len`](Self::floats_len) long and `words`
    /// [`words_len`](Self::words_len) ([`Error::BufferSize`] otherwise); `boxes` must be
    /// as many as the plan's objects ([`Error::BufferSize`]) and lie in the columns it
    /// counted ([`Error::BufferSize`] names the entries they would need otherwise).
    pub fn fill<'a>(
        &self,
        boxes: &[Aabb<D>],
        floats: &'a mut [f32],
        words: &'a mut [u32],
    ) -> Result<ColumnSweep<'a, D>, Error> {
        check_len(self.floats_len(), floats.len())?;
        check_len(self.words_len(), words.len())?;
        check_len(self.objects, boxes.len())?;
        let mut entries = 0usize;
        for b in boxes {
            b.check()?;
            entries = entries.saturating_add(self.entry_count(b));
        }
        check_len(self.entries, entries)?;
        let stride = self.stride();
        let got = words.len();
        let Some((ids, starts)) = words.split_at_mut_checked(stride) else {
            return Err(Error::BufferSize {
                expected: self.words_len(),
                got,
            });
        };
        // Column `c`'s count goes to `starts[c + 2]`; after the prefix sums `starts[c + 1]`
        // is where column `c` starts (the last column's count is not needed for that, and
        // has no slot).
        starts.fill(0);
        for b in boxes {
            self.for_each_column(b, |c, _| {
                if let Some(n) = starts.get_mut(c + 2) {
                    *n += 1;
                }
            });
        }
        let mut sum = 0u32;
        for n in starts.iter_mut().skip(2) {
            sum += *n;
            *n = sum;
        }
        // Scatter the words and the sweep-axis lower faces; `starts[c + 1]` advances to
        // column `c`'s end, which is where column `c + 1` starts.
        let got = floats.len();
        let Some((lanes, _)) = floats.split_at_mut_checked(stride) else {
            return Err(Error::BufferSize {
                expected: self.floats_len(),
                got,
            });
        };
        let shift = (D - 1) as u32;
        for (id, b) in boxes.iter().enumerate() {
            let word = (id as u32) << shift;
            let face = b.lo.get(self.sweep).copied().unwrap_or(0.0);
            self.for_each_column(b, |c, flags| {
                if let Some(at) = starts.get_mut(c + 1) {
                    let e = *at as usize;
                    *at += 1;
                    if let (Some(w), Some(l)) = (ids.get_mut(e), lanes.get_mut(e)) {
                        *w = word | flags;
                        *l = face;
                    }
                }
            });
        }
        // Each column by lower face.
        for bounds in starts.windows(2) {
            let [s0, s1] = [bounds.first(), bounds.last()].map(|s| s.map_or(0, |&s| s as usize));
            if let (Some(l), Some(w)) = (lanes.get_mut(s0..s1), ids.get_mut(s0..s1)) {
                sort_by_face(l, w);
            }
        }
        // Padding: never read as a candidate (the lane mask stops at the column's end).
        for w in ids.get_mut(self.entries..).unwrap_or_default() {
            *w = 0;
        }
        for l in lanes.get_mut(self.entries..).unwrap_or_default() {
            *l = f32::INFINITY;
        }
        // The other lanes: lane `0` is the sweep axis' lower face (done), then the other
        // axes' lower faces, then the upper faces with the sweep axis first. One pass over
        // the entries, each box read once.
        let order = self.axis_order();
        for e in 0..stride {
            let id = ids.get(e).map_or(0, |w| (w >> shift) as usize);
            let b = match boxes.get(id) {
                Some(b) if e < self.entries => *b,
                _ => Aabb::new([0.0; D], [0.0; D]),
            };
            for (lane, &axis) in order.iter().enumerate() {
                let (Some(&lo), Some(&hi)) = (b.lo.get(axis), b.hi.get(axis)) else {
                    continue;
                };
                if lane > 0 {
                    if let Some(x) = floats.get_mut(lane * stride + e) {
                        *x = lo;
                    }
                }
                if let Some(x) = floats.get_mut((D + lane) * stride + e) {
                    *x = hi;
                }
            }
        }
        self.sweep(floats, words)
    }

    /// The axes in lane order: the sweep axis first.
    fn axis_order(&self) -> [usize; D] {
        let mut order = [0usize; D];
        order[0] = self.sweep;
        for (slot, axis) in order
            .iter_mut()
            .skip(1)
            .zip((0..D).filter(|&a| a != self.sweep))
        {
            *slot = axis;
        }
        order
    }

    /// The sweep over buffers that [`fill`](Self::fill) filled for this plan (only their
    /// lengths are checked: other contents give wrong pairs, never a panic).
    pub fn sweep<'a>(
        &self,
        floats: &'a [f32],
        words: &'a [u32],
    ) -> Result<ColumnSweep<'a, D>, Error> {
        check_len(self.floats_len(), floats.len())?;
        check_len(self.words_len(), words.len())?;
        let (ids, starts) = words.split_at(self.stride());
        Ok(ColumnSweep {
            plan: *self,
            floats,
            ids,
            starts,
        })
    }
}

/// Most objects: ids share a word with `D - 1` flag bits.
const fn max_objects<const D: usize>() -> usize {
    (u32::MAX >> (D - 1)) as usize
}

fn check_len(expected: usize, got: usize) -> Result<(), Error> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::BufferSize { expected, got })
    }
}

/// Sorts `faces` ascending, moving `words` along: a quicksort (median of three; the
/// smaller side recursed into, the larger looped on, so the depth stays below `log2 n`)
/// down to runs of 16, which an insertion sort finishes. Every access is checked without
/// a panic path (the firmware link proves it).
fn sort_by_face(mut faces: &mut [f32], mut words: &mut [u32]) {
    loop {
        let n = faces.len().min(words.len());
        if n <= 16 {
            insertion_sort(faces, words);
            return;
        }
        let at = |faces: &[f32], i: usize| faces.get(i).copied().unwrap_or(f32::NAN);
        // Median of three to the front as the pivot.
        let (a, b, c) = (at(faces, 0), at(faces, n / 2), at(faces, n - 1));
        let mid = if (a <= b) == (b <= c) {
            n / 2
        } else if (b <= a) == (a <= c) {
            0
        } else {
            n - 1
        };
        swap2(faces, words, 0, mid);
        let pivot = at(faces, 0);
        // Hoare partition of `1..n`: afterwards `faces[1..i] <= pivot <= faces[i..]`.
        let (mut i, mut j) = (1, n - 1);
        loop {
            while i <= j && at(faces, i) < pivot {
                i += 1;
            }
            while i <= j && at(faces, j) > pivot {
                j -= 1;
            }
            if i >= j {
                break;
            }
            swap2(faces, words, i, j);
            i += 1;
            j -= 1;
        }
        // The pivot goes last in the left part; neither part holds it.
        let split = i - 1;
        swap2(faces, words, 0, split);
        let (Some((left_f, right_f)), Some((left_w, right_w))) = (
            core::mem::take(&mut faces).split_at_mut_checked(split),
            core::mem::take(&mut words).split_at_mut_checked(split),
        ) else {
            return;
        };
        let (Some(right_f), Some(right_w)) = (right_f.get_mut(1..), right_w.get_mut(1..)) else {
            return;
        };
        if left_f.len() < right_f.len() {
            sort_by_face(left_f, left_w);
            (faces, words) = (right_f, right_w);
        } else {
            sort_by_face(right_f, right_w);
            (faces, words) = (left_f, left_w);
        }
    }
}

/// Swaps entries `a` and `b` of both slices, if both are in range.
#[inline(always)]
fn swap2(faces: &mut [f32], words: &mut [u32], a: usize, b: usize) {
    let n = faces.len().min(words.len());
    if a < n && b < n {
        faces.swap(a, b);
        words.swap(a, b);
    }
}

/// Insertion sort of `faces`, moving `words` along (short runs).
fn insertion_sort(faces: &mut [f32], words: &mut [u32]) {
    let n = faces.len().min(words.len());
    for i in 1..n {
        let (Some(&f), Some(&w)) = (faces.get(i), words.get(i)) else {
            return;
        };
        let mut j = i;
        while let (Some(&pf), Some(&pw)) =
            (faces.get(j.wrapping_sub(1)), words.get(j.wrapping_sub(1)))
        {
            if pf <= f {
                break;
            }
            if let (Some(x), Some(y)) = (faces.get_mut(j), words.get_mut(j)) {
                (*x, *y) = (pf, pw);
            }
            j -= 1;
        }
        if let (Some(x), Some(y)) = (faces.get_mut(j), words.get_mut(j)) {
            (*x, *y) = (f, w);
        }
    }
}

/// The filled structure: [`for_each_pair`](Self::for_each_pair) reports every pair of
/// overlapping boxes (closed boxes: touching faces overlap) once, `a < b`.
#[derive(Clone, Copy, Debug)]
pub struct ColumnSweep<'a, const D: usize> {
    plan: ColumnPlan<D>,
    floats: &'a [f32],
    ids: &'a [u32],
    starts: &'a [u32],
}

impl<const D: usize> ColumnSweep<'_, D> {
    /// The plan it was filled for.
    pub fn plan(&self) -> &ColumnPlan<D> {
        &self.plan
    }

    /// Calls `visit(a, b)`, `a < b`, for every overlapping pair, until it breaks.
    pub fn for_each_pair<R>(
        &self,
        visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        self.for_each_pair_in(0..self.plan.columns, visit)
    }

    /// The pairs reported by the columns in `columns` (of `0..plan().columns()`): the
    /// columns partition the pairs, so disjoint ranges may run on different threads.
    pub fn for_each_pair_in<R>(
        &self,
        columns: Range<usize>,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let stride = self.plan.stride();
        let shift = (D - 1) as u32;
        let all = (1u32 << shift) - 1;
        let end = columns.end.min(self.plan.columns);
        for c in columns.start..end {
            let (Some(&s0), Some(&s1)) = (self.starts.get(c), self.starts.get(c + 1)) else {
                break;
            };
            let (s0, s1) = (s0 as usize, (s1 as usize).min(self.plan.entries));
            // The column's window, a block of padding included (the next column's entries
            // or the buffer's padding): every block read below stays inside it.
            let Some(window) = Window::<D>::of(self.floats, self.ids, stride, s0, s1) else {
                break;
            };
            window.for_each_pair(shift, all, &mut visit)?;
        }
        ControlFlow::Continue(())
    }
}

/// One column's lanes, from its first entry to a block past its last.
struct Window<'a, const D: usize> {
    /// Lower faces per lane axis (lane 0 the sweep axis), then upper faces.
    lo: [&'a [f32]; D],
    hi: [&'a [f32]; D],
    ids: &'a [u32],
    /// Entries of the column (the window holds `LANES` more).
    len: usize,
}

impl<'a, const D: usize> Window<'a, D> {
    fn of(floats: &'a [f32], ids: &'a [u32], stride: usize, s0: usize, s1: usize) -> Option<Self> {
        let span = s0..s1 + LANES;
        let lane = |n: usize| {
            floats
                .get(n * stride..(n + 1) * stride)
                .and_then(|l| l.get(span.clone()))
        };
        let mut lo: [&[f32]; D] = [&[]; D];
        let mut hi: [&[f32]; D] = [&[]; D];
        for axis in 0..D {
            lo[axis] = lane(axis)?;
            hi[axis] = lane(D + axis)?;
        }
        Some(Self {
            lo,
            hi,
            ids: ids.get(span)?,
            len: s1 - s0,
        })
    }

    fn for_each_pair<R>(
        &self,
        shift: u32,
        all: u32,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        for i in 0..self.len {
            let (Some(&wa), Some(a)) = (self.ids.get(i), self.entry(i)) else {
                break;
            };
            let mut from = i + 1;
            while from < self.len {
                let Some(mask) = self.block_mask(from, &a, wa, all) else {
                    break;
                };
                let left = self.len - from;
                let mut hits = if left < LANES {
                    mask & ((1u32 << left) - 1)
                } else {
                    mask
                };
                while hits != 0 {
                    let k = hits.trailing_zeros() as usize;
                    hits &= hits - 1;
                    let b = self.ids.get(from + k).map_or(0, |w| w >> shift);
                    let a = wa >> shift;
                    visit(a.min(b), a.max(b))?;
                }
                // The run goes on past this block only if its last lane still starts
                // before `a` ends.
                let last = self.lo[0]
                    .get(from + LANES - 1)
                    .copied()
                    .unwrap_or(f32::INFINITY);
                if left <= LANES || last > a.1[0] {
                    break;
                }
                from += LANES;
            }
        }
        ControlFlow::Continue(())
    }

    /// Entry `i`'s lower and upper faces, in lane order.
    #[inline(always)]
    fn entry(&self, i: usize) -> Option<([f32; D], [f32; D])> {
        let mut lo = [0.0f32; D];
        let mut hi = [0.0f32; D];
        for axis in 0..D {
            lo[axis] = *self.lo[axis].get(i)?;
            hi[axis] = *self.hi[axis].get(i)?;
        }
        Some((lo, hi))
    }

    /// Bit `k` set iff entry `from + k` overlaps box `a` (lane 0 the sweep axis, whose
    /// lower faces are sorted: only `lo <= a.hi` is tested there) and their column is the
    /// one that reports them (`flags` OR'd cover every non-sweep axis). `None` past the
    /// window.
    #[inline(always)]
    fn block_mask(&self, from: usize, a: &([f32; D], [f32; D]), wa: u32, all: u32) -> Option<u32> {
        // `wide` vectors of 8 (SSE2 or AVX on x86-64, NEON on aarch64, arrays elsewhere):
        // the same test over plain arrays compiled to a lane-by-lane mask fold.
        let lanes = |lane: &[f32], at: usize| -> Option<f32x8> {
            let eight: &[f32; 8] = lane.get(at..at + 8)?.try_into().ok()?;
            Some(f32x8::new(*eight))
        };
        let all_set = i32x8::splat(all as i32);
        let mut mask = 0u32;
        for half in 0..LANES / 8 {
            let at = from + half * 8;
            let words: &[u32; 8] = self.ids.get(at..at + 8)?.try_into().ok()?;
            let words = i32x8::new(words.map(|w| w as i32));
            let reported = ((words | i32x8::splat(wa as i32)) & all_set).cmp_eq(all_set);
            let mut overlap = lanes(self.lo[0], at)?.cmp_le(f32x8::splat(a.1[0]));
            for axis in 1..D {
                let lo = lanes(self.lo[axis], at)?;
                let hi = lanes(self.hi[axis], at)?;
                overlap &= lo.cmp_le(f32x8::splat(a.1[axis])) & hi.cmp_ge(f32x8::splat(a.0[axis]));
            }
            mask |= ((overlap.move_mask() & reported.move_mask()) as u32) << (half * 8);
        }
        Some(mask)
    }
}
