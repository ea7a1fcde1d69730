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

use super::{CellWalk, Hit, Ray, RayCell, RayStats};
use crate::index::{ObjectId, SliceFactors};
use crate::kernel::Kernel;
use crate::storage::RomStorage;
use crate::{Aabb, BinaryMasks, Error, Storage};

/// Words of level 1 for `w` mask words, and of level 2 for those.
#[inline]
const fn levels(w: usize) -> (usize, usize) {
    let l1 = w.div_ceil(64);
    (l1, l1.div_ceil(64))
}

/// Bit `i` of a word as a mask (`i < 64`).
#[inline(always)]
const fn bit(i: usize) -> u64 {
    1 << (i % 64)
}

/// A [`BinaryMasks`] index prepared for rays: the index (borrowed, so it cannot change
/// underneath) and, for every slice, its object set in a packed form: the two summary
/// levels, and only the non-zero words of the set (the AND of the slice's factors), in
/// order. A cell's candidate word `j` is then the AND of one packed word per axis, found by
/// a prefix count and a popcount, without touching the full `W`-word masks.
#[derive(Clone, Debug)]
pub struct RayMasks<'i, 'b, const D: usize, S: Storage, K: Kernel> {
    index: &'i BinaryMasks<D, S, K>,
    /// The packed slice sets, in the caller's buffer.
    packed: Packed<'b, D>,
    /// A box said to hold every object: the walk stops at it (see [`CellWalk::within`]).
    bounds: Option<Aabb<D>>,
}

/// The candidates of one cell word by word: what [`RayMasks::visit_cell`] needs of the
/// scratch, borrowed apart from the level-2 buffers.
struct Mailbox<'m> {
    /// Objects this ray has tested, `W` words.
    words: &'m mut [u64],
    /// Bit `j` of word `k`: mailbox word `64k + j` is dirty.
    dirty: &'m mut [u64],
    /// Bit `k` of word `k2`: dirty word `64·k2 + k` is non-zero.
    dirty_top: &'m mut [u64],
}

impl Mailbox<'_> {
    /// Marks mailbox word `j` dirty.
    #[inline(always)]
    fn mark(&mut self, j: usize) {
        let k = j / 64;
        if let Some(d) = self.dirty.get_mut(k) {
            *d |= bit(j);
        }
        if let Some(d) = self.dirty_top.get_mut(k / 64) {
            *d |= bit(k);
        }
    }

    /// Clears the words the last query touched.
    fn clear(&mut self) {
        for (i2, top) in self.dirty_top.iter_mut().enumerate() {
            let mut tops = core::mem::take(top);
            while tops != 0 {
                let i = 64 * i2 + tops.trailing_zeros() as usize;
                tops &= tops - 1;
                let Some(dirty) = self.dirty.get_mut(i) else {
                    continue;
                };
                let mut bits = core::mem::take(dirty);
                while bits != 0 {
                    let j = 64 * i + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if let Some(w) = self.words.get_mut(j) {
                        *w = 0;
                    }
                }
            }
        }
    }
}

impl<'i, 'b, const D: usize, S: Storage, K: Kernel> RayMasks<'i, 'b, D, S, K> {
    /// Words the buffer for `index` needs: `(2·ceil(W/64) + ceil(W/4096))` per slice plus
    /// the non-zero words of every slice's object set (this reads every mask once).
    /// Saturates at `usize::MAX` (no buffer is that long, so `new` then refuses).
    pub fn words_needed(index: &BinaryMasks<D, S, K>) -> usize {
        // Through a read-only view (as `new`): compiled once, not per storage type.
        packed_words(&index.read_view())
    }

    /// Builds the packed slice sets of `index` in `buf` ([`RayMasks::words_needed`] words).
    /// When every object lies inside the domain ([`BinaryMasks::objects_in_domain`]) rays
    /// are walked only inside it, as [`RayMasks::with_object_bounds`] with the domain would.
    pub fn new(index: &'i BinaryMasks<D, S, K>, buf: &'b mut [u64]) -> Result<Self, Error> {
        Ok(Self {
            index,
            packed: pack(&index.read_view(), buf)?,
            // Every object inside the domain (the index knows): no need to walk past it.
            bounds: index.in_domain.then(|| *index.grid.domain()),
        })
    }

    /// The same, with rays walked only inside `bounds` and the domain: pass a box that
    /// holds every object's box (for a scene, its bounds) to skip the edge cells a ray
    /// crosses after it has left every object behind. Without it (and with objects outside
    /// the domain) rays walk their whole range, which is exact for objects anywhere. A box
    /// with NaN, infinite or inverted coordinates is an error.
    pub fn with_object_bounds(mut self, bounds: Aabb<D>) -> Result<Self, Error> {
        bounds.check()?;
        self.bounds = Some(bounds);
        Ok(self)
    }

    /// The index.
    pub fn index(&self) -> &'i BinaryMasks<D, S, K> {
        self.index
    }

    /// Words a [`RayScratch`] for this index needs.
    pub fn scratch_words(&self) -> usize {
        RayScratch::words_needed(D, self.index.words_per_mask())
    }

    /// The row of `axis`'s slice `s` (`s` below that axis's slice count).
    #[inline(always)]
    fn row(&self, axis: usize, s: u32) -> usize {
        self.packed
            .row_base
            .get(axis)
            .map_or(0, |&b| b + s as usize)
    }

    /// Position of level-1 word `k` of `axis`'s slice `s` (its prefix word is at the same
    /// offset past `prefix_start`).
    #[inline(always)]
    fn level1_at(&self, axis: usize, s: u32, k: usize) -> usize {
        self.row(axis, s) * self.packed.l1 + k
    }

    /// The level-2 row of `axis`'s slice `s`.
    #[inline(always)]
    fn level2_row(&self, axis: usize, s: u32) -> &[u64] {
        let start = self.packed.l2_start + self.row(axis, s) * self.packed.l2;
        self.packed
            .words
            .get(start..start + self.packed.l2)
            .unwrap_or(&[])
    }

    /// Word 0 of the level-2 row (the whole row when `l2 == 1`).
    #[inline(always)]
    fn level2_word(&self, axis: usize, s: u32) -> u64 {
        self.level2_row(axis, s).first().copied().unwrap_or(0)
    }

    #[inline(always)]
    fn word(&self, at: usize) -> u64 {
        self.packed.words.get(at).copied().unwrap_or(0)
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
        scratch.stats.rays += 1;
        let RayScratch {
            mailbox,
            partial,
            current,
            stats,
            ..
        } = scratch;
        mailbox.clear();
        let walk = match &self.bounds {
            Some(bounds) => CellWalk::within(&self.index.grid, ray, bounds),
            None => CellWalk::new(&self.index.grid, ray),
        };
        let slack = walk.slack();
        let mut cache = Level2Cache::<D>::new();
        for cell in walk {
            if enter(&cell, slack).is_break() {
                return Ok(ControlFlow::Break(()));
            }
            stats.cells += 1;
            let tops = self.cell_level2(&cell, &mut cache, partial, current);
            if self
                .visit_cell(&cell, tops, mailbox, stats, &mut candidate)
                .is_break()
            {
                return Ok(ControlFlow::Break(()));
            }
        }
        Ok(ControlFlow::Continue(()))
    }

    /// Level 2 of `cell`: the AND of its slices' level-2 rows. The AND of the other axes
    /// is kept per axis and reused while the walk keeps stepping along the same axis.
    fn cell_level2<'x>(
        &self,
        cell: &RayCell<D>,
        cache: &'x mut Level2Cache<D>,
        partial: &'x mut [u64],
        current: &'x mut [u64],
    ) -> &'x [u64] {
        let (c, a) = (cell.cell, cell.changed);
        let reuse = cache.take(a);
        let slice = |b: usize| c.get(b).copied().unwrap_or(0);
        if self.packed.l2 == 1 {
            let others = |skip: usize| {
                (0..D)
                    .filter(|&b| b != skip)
                    .fold(!0, |acc, b| acc & self.level2_word(b, slice(b)))
            };
            let word = match cache.one.get_mut(a) {
                None => others(D),
                Some(part) => {
                    if !reuse {
                        *part = others(a);
                    }
                    *part & self.level2_word(a, slice(a))
                }
            };
            cache.top[0] = word;
            return &cache.top;
        }
        let l2 = self.packed.l2;
        match partial.get_mut(a * l2..(a + 1) * l2) {
            None => {
                current.fill(!0);
                for b in 0..D {
                    and_into(current, self.level2_row(b, slice(b)));
                }
            }
            Some(part) => {
                if !reuse {
                    part.fill(!0);
                    for b in (0..D).filter(|&b| b != a) {
                        and_into(part, self.level2_row(b, slice(b)));
                    }
                }
                for (cur, (&p, &r)) in current
                    .iter_mut()
                    .zip(part.iter().zip(self.level2_row(a, slice(a))))
                {
                    *cur = p & r;
                }
            }
        }
        current
    }

    /// The candidates of one cell from its level-2 words `tops`: each set bit names a
    /// level-1 word, visited by [`RayMasks::visit_level1`].
    fn visit_cell(
        &self,
        cell: &RayCell<D>,
        tops: &[u64],
        mailbox: &mut Mailbox<'_>,
        stats: &mut RayStats,
        candidate: &mut impl FnMut(ObjectId, &RayCell<D>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        for (k2, &top) in tops.iter().enumerate() {
            let mut top = top;
            while top != 0 {
                let k = 64 * k2 + top.trailing_zeros() as usize;
                top &= top - 1;
                self.visit_level1(cell, k, mailbox, stats, candidate)?;
            }
        }
        ControlFlow::Continue(())
    }

    /// Level-1 word `k` of `cell`: each bit of the AND names a mask word `j`, whose
    /// candidates (the AND of the packed words, minus the mailbox) are visited.
    fn visit_level1(
        &self,
        cell: &RayCell<D>,
        k: usize,
        mailbox: &mut Mailbox<'_>,
        stats: &mut RayStats,
        candidate: &mut impl FnMut(ObjectId, &RayCell<D>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let mut at = [0usize; D];
        let mut rows = [0u64; D];
        let mut mid = !0u64;
        for ((b, (at, row)), &s) in at.iter_mut().zip(&mut rows).enumerate().zip(&cell.cell) {
            *at = self.level1_at(b, s, k);
            *row = self.word(*at);
            mid &= *row;
        }
        while mid != 0 {
            let bit_index = mid.trailing_zeros();
            mid &= mid - 1;
            let j = 64 * k + bit_index as usize;
            let below = (1u64 << bit_index) - 1;
            let Some(seen) = mailbox.words.get_mut(j) else {
                continue;
            };
            let mut word = !*seen;
            for (&at, &row) in at.iter().zip(&rows) {
                let packed = self.word(self.packed.prefix_start + at) as usize
                    + (row & below).count_ones() as usize;
                word &= self.word(packed);
            }
            if word == 0 {
                continue;
            }
            *seen |= word;
            mailbox.mark(j);
            while word != 0 {
                // Bits are slots; with curve ids on, the index maps them.
                let slot = 64 * j + word.trailing_zeros() as usize;
                word &= word - 1;
                stats.candidates += 1;
                candidate(self.index.id_at(slot), cell)?;
            }
        }
        ControlFlow::Continue(())
    }
}

/// [`RayMasks::words_needed`] proper, over the read-only view of the index.
fn packed_words<const D: usize, K: Kernel>(index: &BinaryMasks<D, RomStorage<'_>, K>) -> usize {
    let (l1, l2) = levels(index.words_per_mask());
    let mut packed = 0usize;
    for (axis, &m) in index.grid.slices().iter().enumerate() {
        for s in 0..m {
            let factors = index.slice_factors(axis, s);
            for_each_set_word(index.kernel, &factors, index.words_per_mask(), |_, _| {
                packed = packed.saturating_add(1);
            });
        }
    }
    index
        .grid
        .total_slices()
        .saturating_mul(l1.saturating_mul(2).saturating_add(l2))
        .saturating_add(packed)
}

/// The packed slice sets [`RayMasks::new`] builds in `buf`, and where their parts start.
#[derive(Clone, Debug)]
struct Packed<'b, const D: usize> {
    /// Level-1 rows (`l1` words each), level-2 rows (`l2` words each), prefix rows (`l1`
    /// words each: the position in `words` of the first packed word of each level-1
    /// word's range), one row per slice, axis 0 first; then the packed words.
    words: &'b [u64],
    l1: usize,
    l2: usize,
    /// Row of slice 0 of each axis.
    row_base: [usize; D],
    l2_start: usize,
    prefix_start: usize,
}

/// [`RayMasks::new`] proper, over the read-only view of the index.
fn pack<'b, const D: usize, K: Kernel>(
    index: &BinaryMasks<D, RomStorage<'_>, K>,
    buf: &'b mut [u64],
) -> Result<Packed<'b, D>, Error> {
    let expected = packed_words(index);
    let w = index.words_per_mask();
    if buf.len() != expected || w == 0 {
        return Err(Error::BufferSize {
            expected,
            got: buf.len(),
        });
    }
    let (l1, l2) = levels(w);
    let total = index.grid.total_slices();
    // `words_needed` is at least these sums, so none of them overflows.
    let l2_start = total * l1;
    let prefix_start = l2_start + total * l2;
    let packed_start = prefix_start + total * l1;
    buf.fill(0);
    let bad = Error::BufferSize {
        expected,
        got: buf.len(),
    };
    let (level1, rest) = buf.split_at_mut_checked(l2_start).ok_or(bad)?;
    let (level2, rest) = rest.split_at_mut_checked(total * l2).ok_or(bad)?;
    let (prefix, packed) = rest.split_at_mut_checked(total * l1).ok_or(bad)?;
    // `l1, l2 >= 1` as `w >= 1`; `max(1)` says so to the compiler (a zero chunk panics).
    let mut rows = level1
        .chunks_exact_mut(l1.max(1))
        .zip(level2.chunks_exact_mut(l2.max(1)))
        .zip(prefix.chunks_exact_mut(l1.max(1)));
    let mut row_base = [0usize; D];
    let mut row = 0usize;
    let mut at = 0usize;
    for ((axis, base), &m) in row_base.iter_mut().enumerate().zip(&index.grid.slices()) {
        *base = row;
        for s in 0..m {
            let Some(((out, up), pre)) = rows.next() else {
                break;
            };
            let factors = index.slice_factors(axis, s);
            let first = packed_start + at;
            for_each_set_word(index.kernel, &factors, w, |j, word| {
                if let Some(o) = out.get_mut(j / 64) {
                    *o |= bit(j);
                }
                if let Some(slot) = packed.get_mut(at) {
                    *slot = word;
                }
                at += 1;
            });
            summarise_row(out, up, pre, first);
            row += 1;
        }
    }
    Ok(Packed {
        words: buf,
        l1,
        l2,
        row_base,
        l2_start,
        prefix_start,
    })
}

/// The level-2 products kept between cells for `l2 == 1` (in registers), and which axis's
/// product of the other axes is valid.
struct Level2Cache<const D: usize> {
    /// Per axis: the level-2 AND of the other axes (`l2 == 1`).
    one: [u64; D],
    /// The axis whose product is valid (`D`: none).
    valid: usize,
    /// The cell's level-2 word when `l2 == 1`.
    top: [u64; 1],
}

impl<const D: usize> Level2Cache<D> {
    fn new() -> Self {
        Self {
            one: [0; D],
            valid: D,
            top: [0],
        }
    }

    /// Whether the product for axis `a` is still valid, and records that after this cell
    /// only `a`'s is (the walk moved along `a`; `D` for the first cell: none).
    #[inline(always)]
    fn take(&mut self, a: usize) -> bool {
        let reuse = a < D && self.valid == a;
        self.valid = a;
        reuse
    }
}

/// Fills a slice's level-2 row `up` and prefix row `pre` from its level-1 row `out`, whose
/// packed words start at position `first` of the buffer.
fn summarise_row(out: &[u64], up: &mut [u64], pre: &mut [u64], first: usize) {
    let mut count = first;
    for (k, (&word, pre)) in out.iter().zip(pre.iter_mut()).enumerate() {
        *pre = count as u64;
        count += word.count_ones() as usize;
        if word != 0 {
            if let Some(u) = up.get_mut(k / 64) {
                *u |= bit(k);
            }
        }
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
        let Some(chunk) = buf.get_mut(..n) else {
            return;
        };
        if let [only] = factors {
            let src = only.get(start..start + n).unwrap_or(&[]);
            chunk.fill(0);
            chunk.iter_mut().zip(src).for_each(|(d, &s)| *d = s);
        } else {
            let mut srcs = SliceFactors::new();
            for m in factors {
                let _ = srcs.push(m.get(start..start + n).unwrap_or(&[]));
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
    mailbox: Mailbox<'s>,
    partial: &'s mut [u64],
    current: &'s mut [u64],
    stats: RayStats,
}

impl core::fmt::Debug for Mailbox<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Mailbox")
            .field("words", &self.words.len())
            .finish_non_exhaustive()
    }
}

impl<'s> RayScratch<'s> {
    /// Words a scratch needs for a `dims`-axis index of `w` words per mask:
    /// `w + ceil(w/64) + (dims + 2)·ceil(w/4096)`. Saturates at `usize::MAX` (no buffer is
    /// that long, so the constructors then refuse).
    pub const fn words_needed(dims: usize, w: usize) -> usize {
        let (l1, l2) = levels(w);
        w.saturating_add(l1)
            .saturating_add(dims.saturating_add(2).saturating_mul(l2))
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
        let bad = Error::BufferSize {
            expected,
            got: buf.len(),
        };
        // The length matched a sum that did not saturate, so no split fails.
        let (mailbox, rest) = buf.split_at_mut_checked(w).ok_or(bad)?;
        let (dirty, rest) = rest.split_at_mut_checked(l1).ok_or(bad)?;
        let (dirty_top, rest) = rest.split_at_mut_checked(l2).ok_or(bad)?;
        let (partial, current) = rest.split_at_mut_checked(dims * l2).ok_or(bad)?;
        Ok(Self {
            dims,
            w,
            mailbox: Mailbox {
                words: mailbox,
                dirty,
                dirty_top,
            },
            partial,
            current,
            stats: RayStats::default(),
        })
    }

    /// The work of every query made with this scratch so far.
    pub fn stats(&self) -> RayStats {
        self.stats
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
}
