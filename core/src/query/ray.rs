//! Ray queries over a [`BinaryMasks`] index: the cells a ray crosses, nearest first, and in
//! each the candidate mask, the AND of the cell's slice masks minus the objects this ray
//! has already tested (a mailbox mask, so each object is tested at most once per ray).
//!
//! A ray crosses `O(M)` cells, and one cell's AND over `W` words costs `O(W)`: for a big
//! scene nearly all of those words are zero. [`RayMasks`] therefore reads every slice's
//! object set once (through the index's slice factors, whatever its layout) and keeps it
//! packed: two summary levels (bit `j` of level 1: word `j` of the set is non-zero; bit
//! `k` of level 2: level-1 word `k` is) and only the non-zero words, in order, with a
//! prefix count per level-1 word. A cell ANDs the level-2 words of its slices (one word up
//! to 262,144 objects), then only the level-1 words and packed words those bits point at
//! (a popcount finds a packed word). With spatially coherent ids (say sorted along a
//! space-filling curve) a cell touches a handful of words whatever `W`, and the packed
//! sets are a fraction of the masks' size, so they stay in cache.
//!
//! Between two cells one axis changes; the level-2 AND of the other axes is kept per axis
//! and reused while the walk keeps stepping along the same axis. The mailbox is cleared
//! word-sparsely at the next query (a dirty bit per mailbox word, and one per dirty word),
//! so a query costs nothing per `W`.
//!
//! Everything is allocation-free: the summaries live in a caller's buffer of
//! [`RayMasks::words_needed`] words, the per-ray state in a [`RayScratch`] over a buffer of
//! [`RayMasks::scratch_words`] words (one per thread).
//!
//! ```
//! use slicemask::{Aabb, BinaryMasks, Grid, storage::ArrayStorage};
//! use slicemask::ray::{test_slice, Ray, Sphere};
//! use slicemask::query::{RayMasks, RayScratch};
//!
//! let grid = Grid::uniform(Aabb::new([0.0; 3], [10.0; 3]), 8)?;
//! let spheres = [
//!     Sphere { center: [5.0, 5.0, 8.0], radius: 1.0 },
//!     Sphere { center: [5.0, 5.0, 3.0], radius: 1.0 },
//! ];
//! let boxes: Vec<Aabb<3>> = spheres
//!     .iter()
//!     .map(|s| Aabb::new(s.center.map(|c| c - 1.0), s.center.map(|c| c + 1.0)))
//!     .collect();
//! let mut index = BinaryMasks::new(grid, ArrayStorage::<3, 8, 1>::new())?;
//! index.build(&boxes)?;
//!
//! let mut summary = vec![0u64; RayMasks::words_needed(&index)];
//! let rays = RayMasks::new(&index, &mut summary)?;
//! let mut words = vec![0u64; rays.scratch_words()];
//! let mut scratch = RayScratch::new(&mut words, &rays)?;
//!
//! let ray = Ray::new([5.0, 5.0, -5.0], [0.0, 0.0, 1.0]).unwrap();
//! let hit = rays.closest_hit(&ray, &mut scratch, test_slice(&spheres))?.unwrap();
//! assert_eq!((hit.id, hit.t), (1, 7.0));
//! assert!(scratch.stats().candidates <= 2);
//! # Ok::<(), slicemask::Error>(())
//! ```

use core::cell::Cell;
use core::ops::ControlFlow;

use crate::index::{ObjectId, SliceFactors};
use crate::kernel::Kernel;
use crate::ray::{CellWalk, Hit, Ray, RayCell, RayStats};
use crate::{BinaryMasks, Error, Storage};

/// Words of level 1 for `w` mask words, and of level 2 for those.
#[inline]
const fn levels(w: usize) -> (usize, usize) {
    let l1 = w.div_ceil(64);
    (l1, l1.div_ceil(64))
}

/// A [`BinaryMasks`] index prepared for rays: the index (borrowed, so it cannot change
/// underneath) and, for every slice, its object set in a packed form: the two summary
/// levels, and only the non-zero words of the set (the AND of the slice's factors), in
/// order. A cell's candidate word `j` is then the AND of one packed word per axis, found by
/// a prefix count and a popcount, without touching the full `W`-word masks.
#[derive(Clone, Debug)]
pub struct RayMasks<'i, 'b, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    /// Level-1 rows (`l1` words each), level-2 rows (`l2` words each), prefix rows (`l1`
    /// words each: the position in `packed` of the first non-zero word of each level-1
    /// word's range), one row per slice, axis 0 first; then the packed words.
    words: &'b [u64],
    l1: usize,
    l2: usize,
    /// Row of slice 0 of each axis.
    row_base: [usize; D],
    l2_start: usize,
    prefix_start: usize,
}

impl<'i, 'b, const D: usize, S: Storage, K: Kernel> RayMasks<'i, 'b, D, S, K> {
    /// Words the buffer for `index` needs: `(2·ceil(W/64) + ceil(W/4096))` per slice plus
    /// the non-zero words of every slice's object set (this reads every mask once).
    pub fn words_needed(index: &BinaryMasks<D, S, K>) -> usize {
        let (l1, l2) = levels(index.words_per_mask());
        let mut packed = 0;
        for axis in 0..D {
            for s in 0..index.grid.slices()[axis] {
                let factors = index.slice_factors(axis, s);
                for_each_set_word(index.kernel, &factors, index.words_per_mask(), |_, _| {
                    packed += 1;
                });
            }
        }
        index.grid.total_slices() * (2 * l1 + l2) + packed
    }

    /// Builds the packed slice sets of `index` in `buf` ([`RayMasks::words_needed`] words).
    pub fn new(index: &'i BinaryMasks<D, S, K>, buf: &'b mut [u64]) -> Result<Self, Error> {
        let expected = Self::words_needed(index);
        if buf.len() != expected {
            return Err(Error::BufferSize {
                expected,
                got: buf.len(),
            });
        }
        let w = index.words_per_mask();
        let (l1, l2) = levels(w);
        let total = index.grid.total_slices();
        let l2_start = total * l1;
        let prefix_start = l2_start + total * l2;
        let packed_start = prefix_start + total * l1;
        let mut row_base = [0usize; D];
        let mut row = 0;
        buf.fill(0);
        let (level1, rest) = buf.split_at_mut(l2_start);
        let (level2, rest) = rest.split_at_mut(total * l2);
        let (prefix, packed) = rest.split_at_mut(total * l1);
        let mut at = 0usize;
        for (axis, base) in row_base.iter_mut().enumerate() {
            *base = row;
            for s in 0..index.grid.slices()[axis] {
                let factors = index.slice_factors(axis, s);
                let out = &mut level1[row * l1..(row + 1) * l1];
                for_each_set_word(index.kernel, &factors, w, |j, word| {
                    out[j / 64] |= 1 << (j % 64);
                    if let Some(slot) = packed.get_mut(at) {
                        *slot = word;
                    }
                    at += 1;
                });
                let up = &mut level2[row * l2..(row + 1) * l2];
                let pre = &mut prefix[row * l1..(row + 1) * l1];
                let mut count =
                    packed_start + at - out.iter().map(|x| x.count_ones() as usize).sum::<usize>();
                for (k, &word) in out.iter().enumerate() {
                    pre[k] = count as u64;
                    count += word.count_ones() as usize;
                    if word != 0 {
                        up[k / 64] |= 1 << (k % 64);
                    }
                }
                row += 1;
            }
        }
        Ok(Self {
            index,
            words: buf,
            l1,
            l2,
            row_base,
            l2_start,
            prefix_start,
        })
    }

    /// The index.
    pub fn index(&self) -> &'i BinaryMasks<D, S, K> {
        self.index
    }

    /// Words a [`RayScratch`] for this index needs.
    pub fn scratch_words(&self) -> usize {
        RayScratch::words_needed(D, self.index.words_per_mask())
    }

    /// Index of the level-1 word `k` of `axis`'s slice `s` (and of its prefix word).
    #[inline(always)]
    fn level1_at(&self, axis: usize, s: u32, k: usize) -> usize {
        (self.row_base[axis] + s as usize) * self.l1 + k
    }

    /// Word 0 of the level-2 row (the whole row when `l2 == 1`).
    #[inline(always)]
    fn level2_word(&self, axis: usize, s: u32) -> u64 {
        self.words[self.l2_start + (self.row_base[axis] + s as usize) * self.l2]
    }

    #[inline(always)]
    fn level2_row(&self, axis: usize, s: u32) -> &[u64] {
        let start = self.l2_start + (self.row_base[axis] + s as usize) * self.l2;
        &self.words[start..start + self.l2]
    }

    /// The nearest hit in the ray's range, by the exact test `test` (the `t` it returns
    /// for object `id`, or `None`); ties go to the lower id. The walk stops at the first
    /// cell entered beyond the best hit found so far.
    pub fn closest_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut RayScratch<'_>,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
    ) -> Result<Option<Hit>, Error> {
        let best: Cell<Option<Hit>> = Cell::new(None);
        let _ = self.traverse(
            ray,
            scratch,
            |cell, slack| match best.get() {
                Some(b) if cell.t_enter > b.t + slack => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            },
            |id, _| {
                if let Some(t) = test(id, ray).filter(|&t| ray.accepts(t)) {
                    let mut b = best.get();
                    Hit { id, t }.keep_closer(&mut b);
                    best.set(b);
                }
                ControlFlow::Continue(())
            },
        )?;
        Ok(best.get())
    }

    /// Some hit in the ray's range (the first found, not necessarily the nearest): a
    /// shadow ray. Stops at once.
    pub fn any_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut RayScratch<'_>,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
    ) -> Result<Option<Hit>, Error> {
        let mut found = None;
        let _ = self.traverse(
            ray,
            scratch,
            |_, _| ControlFlow::Continue(()),
            |id, _| match test(id, ray).filter(|&t| ray.accepts(t)) {
                Some(t) => {
                    found = Some(Hit { id, t });
                    ControlFlow::Break(())
                }
                None => ControlFlow::Continue(()),
            },
        )?;
        Ok(found)
    }

    /// Every hit in the ray's range, each object once, in the order of the cells where
    /// they were found (not sorted by `t`), until `visit` breaks.
    pub fn for_each_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut RayScratch<'_>,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
        mut visit: impl FnMut(Hit) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        self.traverse(
            ray,
            scratch,
            |_, _| ControlFlow::Continue(()),
            |id, _| match test(id, ray).filter(|&t| ray.accepts(t)) {
                Some(t) => visit(Hit { id, t }),
                None => ControlFlow::Continue(()),
            },
        )
    }

    /// The raw traversal: every candidate with the cell it was first found in, cells in
    /// ray order, each object once per ray (mailboxed), until `visit` breaks.
    pub fn for_each_candidate(
        &self,
        ray: &Ray<D>,
        scratch: &mut RayScratch<'_>,
        visit: impl FnMut(ObjectId, &RayCell<D>) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        self.traverse(ray, scratch, |_, _| ControlFlow::Continue(()), visit)
    }

    /// The walk. `enter(cell, slack)` sees every cell first and may stop the walk;
    /// `candidate` sees the cell's untested candidates in increasing id order.
    fn traverse(
        &self,
        ray: &Ray<D>,
        scratch: &mut RayScratch<'_>,
        mut enter: impl FnMut(&RayCell<D>, f32) -> ControlFlow<()>,
        mut candidate: impl FnMut(ObjectId, &RayCell<D>) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        scratch.check(D, self.index.words_per_mask())?;
        scratch.clear_mailbox();
        scratch.stats.rays += 1;
        let l2 = self.l2;
        let walk = CellWalk::new(&self.index.grid, ray);
        let slack = walk.slack();
        // Per axis: the level-2 AND of the other axes, valid while only that axis steps.
        let mut partial_ok = [false; D];
        let mut partial_one = [0u64; D];
        let mut top_one = [0u64; 1];
        let RayScratch {
            mailbox,
            dirty,
            dirty_top,
            partial,
            current,
            stats,
            ..
        } = scratch;
        for cell in walk {
            if enter(&cell, slack).is_break() {
                return Ok(ControlFlow::Break(()));
            }
            stats.cells += 1;
            let c = cell.cell;
            let a = cell.changed;
            // Level 2 of the cell.
            let tops: &[u64] = if l2 == 1 {
                top_one[0] = if a >= D {
                    (0..D).fold(!0, |acc, b| acc & self.level2_word(b, c[b]))
                } else {
                    if !partial_ok[a] {
                        partial_one[a] = (0..D)
                            .filter(|&b| b != a)
                            .fold(!0, |acc, b| acc & self.level2_word(b, c[b]));
                    }
                    partial_one[a] & self.level2_word(a, c[a])
                };
                &top_one
            } else {
                if a >= D {
                    current.copy_from_slice(self.level2_row(0, c[0]));
                    for b in 1..D {
                        and_into(current, self.level2_row(b, c[b]));
                    }
                } else {
                    let part = &mut partial[a * l2..(a + 1) * l2];
                    if !partial_ok[a] {
                        part.fill(!0);
                        for b in (0..D).filter(|&b| b != a) {
                            and_into(part, self.level2_row(b, c[b]));
                        }
                    }
                    for (cur, (&p, &r)) in current
                        .iter_mut()
                        .zip(part.iter().zip(self.level2_row(a, c[a])))
                    {
                        *cur = p & r;
                    }
                }
                current
            };
            partial_ok = [false; D];
            if a < D {
                partial_ok[a] = true;
            }
            for (k2, &top) in tops.iter().enumerate() {
                let mut top = top;
                while top != 0 {
                    let k = 64 * k2 + top.trailing_zeros() as usize;
                    top &= top - 1;
                    let mut at = [0usize; D];
                    let mut rows = [0u64; D];
                    let mut mid = !0u64;
                    for b in 0..D {
                        at[b] = self.level1_at(b, c[b], k);
                        rows[b] = self.words[at[b]];
                        mid &= rows[b];
                    }
                    if mid == 0 {
                        continue;
                    }
                    let mut touched = false;
                    while mid != 0 {
                        let bit = mid.trailing_zeros();
                        mid &= mid - 1;
                        let j = 64 * k + bit as usize;
                        let below = (1u64 << bit) - 1;
                        let mut word = !mailbox[j];
                        for b in 0..D {
                            let p = self.words[self.prefix_start + at[b]] as usize
                                + (rows[b] & below).count_ones() as usize;
                            word &= self.words[p];
                        }
                        if word == 0 {
                            continue;
                        }
                        mailbox[j] |= word;
                        dirty[k] |= 1 << bit;
                        touched = true;
                        while word != 0 {
                            // Bits are slots; with curve ids on, the index maps them.
                            let slot = 64 * j + word.trailing_zeros() as usize;
                            word &= word - 1;
                            stats.candidates += 1;
                            if candidate(self.index.id_at(slot), &cell).is_break() {
                                dirty_top[k2] |= 1 << (k % 64);
                                return Ok(ControlFlow::Break(()));
                            }
                        }
                    }
                    if touched {
                        dirty_top[k2] |= 1 << (k % 64);
                    }
                }
            }
        }
        Ok(ControlFlow::Continue(()))
    }
}

/// Calls `f(j, word)` for every non-zero word `j` of the AND of `factors` (`w` words), in
/// order.
fn for_each_set_word<K: Kernel>(
    kernel: K,
    factors: &[&[u64]],
    w: usize,
    mut f: impl FnMut(usize, u64),
) {
    const CHUNK: usize = 64;
    let mut buf = [0u64; CHUNK];
    let mut start = 0;
    while start < w {
        let n = CHUNK.min(w - start);
        let chunk = &mut buf[..n];
        if let [only] = factors {
            chunk.copy_from_slice(&only[start..start + n]);
        } else {
            let mut srcs = SliceFactors::new();
            for m in factors {
                let _ = srcs.push(&m[start..start + n]);
            }
            kernel.and_many_into(chunk, &srcs);
        }
        for (i, &word) in chunk.iter().enumerate() {
            if word != 0 {
                f(start + i, word);
            }
        }
        start += n;
    }
}

#[inline(always)]
fn and_into(dst: &mut [u64], src: &[u64]) {
    dst.iter_mut().zip(src).for_each(|(d, s)| *d &= s);
}

/// The per-ray state of a ray query, over a caller's words: the mailbox (`W` words), a
/// dirty bit per mailbox word, and the cached level-2 products. One per thread; it also
/// sums the [`RayStats`] of the queries made with it.
#[derive(Debug)]
pub struct RayScratch<'s> {
    dims: usize,
    w: usize,
    mailbox: &'s mut [u64],
    dirty: &'s mut [u64],
    dirty_top: &'s mut [u64],
    partial: &'s mut [u64],
    current: &'s mut [u64],
    stats: RayStats,
}

impl<'s> RayScratch<'s> {
    /// Words a scratch needs for a `dims`-axis index of `w` words per mask:
    /// `w + ceil(w/64) + (dims + 2)·ceil(w/4096)`.
    pub const fn words_needed(dims: usize, w: usize) -> usize {
        let (l1, l2) = levels(w);
        w + l1 + (dims + 2) * l2
    }

    /// A scratch for queries on `rays` in `buf` ([`RayMasks::scratch_words`] words).
    pub fn new<const D: usize, S: Storage, K: Kernel>(
        buf: &'s mut [u64],
        rays: &RayMasks<'_, '_, D, S, K>,
    ) -> Result<Self, Error> {
        Self::with_shape(buf, D, rays.index.words_per_mask())
    }

    /// A scratch for a `dims`-axis index of `w` words per mask, in `buf`
    /// ([`RayScratch::words_needed`] words).
    pub fn with_shape(buf: &'s mut [u64], dims: usize, w: usize) -> Result<Self, Error> {
        let expected = Self::words_needed(dims, w);
        if buf.len() != expected || w == 0 {
            return Err(Error::BufferSize {
                expected,
                got: buf.len(),
            });
        }
        let (l1, l2) = levels(w);
        buf.fill(0);
        let (mailbox, rest) = buf.split_at_mut(w);
        let (dirty, rest) = rest.split_at_mut(l1);
        let (dirty_top, rest) = rest.split_at_mut(l2);
        let (partial, current) = rest.split_at_mut(dims * l2);
        Ok(Self {
            dims,
            w,
            mailbox,
            dirty,
            dirty_top,
            partial,
            current,
            stats: RayStats::default(),
        })
    }

    /// The work of every query made with this scratch so far.
    pub fn stats(&self) -> RayStats {
        self.stats
    }

    /// Zeroes the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = RayStats::default();
    }

    fn check(&self, dims: usize, w: usize) -> Result<(), Error> {
        if self.dims == dims && self.w == w {
            Ok(())
        } else {
            Err(Error::BufferSize {
                expected: Self::words_needed(dims, w),
                got: Self::words_needed(self.dims, self.w),
            })
        }
    }

    /// Clears the mailbox words the last query touched.
    fn clear_mailbox(&mut self) {
        for (i2, top) in self.dirty_top.iter_mut().enumerate() {
            let mut tops = *top;
            while tops != 0 {
                let i = 64 * i2 + tops.trailing_zeros() as usize;
                tops &= tops - 1;
                let mut bits = self.dirty[i];
                while bits != 0 {
                    self.mailbox[64 * i + bits.trailing_zeros() as usize] = 0;
                    bits &= bits - 1;
                }
                self.dirty[i] = 0;
            }
            *top = 0;
        }
    }
}
