//! The Binary Masks index: bit masks over the objects for the slices of every axis. This
//! file holds its state and accessors; the updates are in `update.rs`, the id map of
//! curve-ordered ids in `id_map.rs`, the queries in [`crate::query`].

mod id_map;
mod stored_boxes;
mod update;

pub(crate) use id_map::{high, low, IdMap, NONE};

use crate::kernel::{Kernel, Scalar};
use crate::layout::{Layout, Options};
use crate::storage::{block, RomStorage, Storage, StorageMut, MAX_WORDS};
use crate::{CellRange, Error, Grid};

/// An object id: the bit position of the object in every mask.
pub type ObjectId = u32;

/// The one or two masks whose AND is one slice's object set (see `slice_factors`).
pub(crate) type SliceFactors<'a> = heapless::Vec<&'a [u64], 2>;

/// The most axes an index may have (a query ANDs at most `2·D` masks, kept on the stack).
pub const MAX_DIMS: usize = 8;

/// Skala's Binary Masks over `D` axes, with words in `S` and AND/popcount work done by `K`.
///
/// In the plain [`Layout::Slices`], bit `i` of slice `s` of axis `a` is set iff object
/// `i`'s box covers slice `s` of axis `a` (by the [boundary rule](crate::grid)). Memory is
/// `W · total slices` words of masks plus `W` words of live mask, whatever the number of
/// cells; see [`Options`] for the prefix/suffix layout and summaries.
#[derive(Clone, Debug)]
pub struct BinaryMasks<const D: usize, S: Storage, K: Kernel = Scalar> {
    pub(crate) grid: Grid<D>,
    pub(crate) options: Options,
    /// Index of the first mask of each axis.
    pub(crate) axis_base: [usize; D],
    pub(crate) len: usize,
    /// With curve ids: every id below this one is in use (a lower bound of the lowest free
    /// id, so inserts in a row find theirs without rescanning the map; 0 is always sound).
    pub(crate) free_id_floor: usize,
    /// The axis along which live slots are sorted by first slice, if known (the broad
    /// phase's fast path). A byte (axes are below `MAX_DIMS`): the index stays small
    /// enough that a microcontroller moves it without a `memcpy` call.
    pub(crate) sweep_axis: Option<u8>,
    /// Whether the slots are also sorted by the exact lower face on the sweep axis of the
    /// boxes they were built from (cleared by any move or insert).
    pub(crate) sweep_exact: bool,
    /// The tiling the slots follow, if `build` or `reorder` left them in tiled order
    /// (cleared by any insert, move or removal).
    pub(crate) tiling: Option<crate::query::tiled::Tiling<D>>,
    /// Whether every live object's box lies inside the grid's domain, so that a ray need
    /// not walk the edge cells past it ([`RayMasks`](crate::query::RayMasks) then stops at
    /// the domain). `false` when not known (words opened as they are); an insert or move
    /// of a box sticking out clears it, and only emptying or rebuilding sets it again.
    pub(crate) in_domain: bool,
    pub(crate) storage: S,
    pub(crate) kernel: K,
}

/// Two indexes are equal when they hold the same objects in the same slots: equal grid,
/// options, object count and storage words. The kernel and the internal search hints
/// (lowest-free-id floor, known sweep order) are not compared: they change how fast an
/// answer comes, never what it is.
impl<const D: usize, S: Storage + PartialEq, K: Kernel> PartialEq for BinaryMasks<D, S, K> {
    fn eq(&self, other: &Self) -> bool {
        self.grid == other.grid
            && self.options == other.options
            && self.len == other.len
            && self.storage == other.storage
    }
}

impl<const D: usize, S: StorageMut> BinaryMasks<D, S, Scalar> {
    /// An empty index over `grid` in `storage` (whose words are zeroed), in the plain
    /// layout, with the scalar kernel; see [`BinaryMasks::with_kernel`] for another.
    /// Pass `&mut storage` to build the index in place: the words are never moved.
    pub fn new(grid: Grid<D>, storage: S) -> Result<Self, Error> {
        Self::with_options(grid, storage, Options::PLAIN)
    }

    /// An empty index with the given layout and summaries.
    pub fn with_options(grid: Grid<D>, storage: S, options: Options) -> Result<Self, Error> {
        // Cleared inside the result, which is returned as it is: no move of the index out
        // of a `Result` and back into another (a `memcpy` call on a microcontroller).
        let mut result = Self::open(grid, storage, options);
        if let Ok(index) = &mut result {
            index.clear();
        }
        result
    }
}

impl<const D: usize, S: Storage> BinaryMasks<D, S, Scalar> {
    /// Re-opens `storage` that already holds an index over `grid` with `options` (say a
    /// buffer kept across a reset), trusting its words; call [`BinaryMasks::validate`].
    pub fn open(grid: Grid<D>, storage: S, options: Options) -> Result<Self, Error> {
        const { assert!(D >= 1 && D <= MAX_DIMS, "an index has 1 to MAX_DIMS axes") };
        let w = storage.words_per_mask();
        let parts = storage.parts();
        if w == 0 || w > MAX_WORDS {
            return Err(Error::WordsPerMask { words: w });
        }
        if parts.live.len() != w {
            return Err(Error::LiveMaskLength {
                expected: w,
                got: parts.live.len(),
            });
        }
        let mut axis_base = [0usize; D];
        let mut used = 0usize;
        let room = parts.masks.len() / w;
        for (axis, &m) in grid.slices().iter().enumerate() {
            let needed = options.masks_per_axis(m);
            if needed > room - used {
                return Err(Error::TooManySubdivisions {
                    axis,
                    requested: m as usize,
                    max: ((room - used) * m as usize)
                        .checked_div(needed)
                        .unwrap_or(0),
                });
            }
            axis_base[axis] = used;
            used += needed;
        }
        let summary_words = if options.summaries {
            w.div_ceil(64) * used
        } else {
            0
        };
        if parts.summaries.len() < summary_words {
            return Err(Error::SummaryWords {
                needed: summary_words,
                got: parts.summaries.len(),
            });
        }
        let id_words = if options.curve_ids { 64 * w } else { 0 };
        if parts.id_map.len() < id_words {
            return Err(Error::IdMapWords {
                needed: id_words,
                got: parts.id_map.len(),
            });
        }
        Self::check_box_room(&storage, options)?;
        let len = parts.live.iter().map(|x| x.count_ones() as usize).sum();
        Ok(Self {
            grid,
            options,
            axis_base,
            len,
            free_id_floor: 0,
            sweep_axis: None,
            sweep_exact: false,
            tiling: None,
            in_domain: false,
            storage,
            kernel: Scalar,
        })
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The same index, with its AND/popcount work done by `kernel`.
    pub fn with_kernel<K2: Kernel>(self, kernel: K2) -> BinaryMasks<D, S, K2> {
        BinaryMasks {
            grid: self.grid,
            options: self.options,
            axis_base: self.axis_base,
            len: self.len,
            free_id_floor: self.free_id_floor,
            sweep_axis: self.sweep_axis,
            sweep_exact: self.sweep_exact,
            tiling: self.tiling,
            in_domain: self.in_domain,
            storage: self.storage,
            kernel,
        }
    }

    /// This index over a read-only view of its words (the same words, borrowed): operations
    /// that are not hot paths go through it to be compiled once for every storage type. The
    /// search hints (free-id floor, sweep order, tiling) are left out: nothing that goes
    /// through the view reads them.
    pub(crate) fn read_view(&self) -> BinaryMasks<D, RomStorage<'_>, K> {
        BinaryMasks {
            grid: self.grid,
            options: self.options,
            axis_base: self.axis_base,
            len: self.len,
            free_id_floor: 0,
            sweep_axis: None,
            sweep_exact: false,
            tiling: None,
            in_domain: self.in_domain,
            storage: RomStorage::view(self.storage.parts(), self.storage.boxes()),
            kernel: self.kernel,
        }
    }

    /// Whether every object is known to lie inside the grid's domain: rays then walk only
    /// the domain ([`RayMasks::new`](crate::query::RayMasks::new)), not the edge cells past
    /// it. `false` after an insert or move of a box sticking out of the domain, until the
    /// index is emptied or rebuilt, and for words opened as they are (as a growable index
    /// that grew reopens its words: its rays then walk their whole range, as exact, and
    /// [`RayMasks::with_object_bounds`](crate::query::RayMasks::with_object_bounds) bounds
    /// them again).
    pub fn objects_in_domain(&self) -> bool {
        self.in_domain
    }

    /// The storage, read-only.
    pub fn as_storage(&self) -> &S {
        &self.storage
    }

    /// Gives the storage back.
    pub fn into_storage(self) -> S {
        self.storage
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The layout and summary options.
    pub fn options(&self) -> Options {
        self.options
    }

    /// The kernel in use.
    pub fn kernel(&self) -> K {
        self.kernel
    }

    /// Live objects.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no live objects.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `W`, words per mask.
    #[inline(always)]
    pub fn words_per_mask(&self) -> usize {
        self.storage.words_per_mask()
    }

    /// The most objects the index holds, `64 · W`.
    pub fn capacity(&self) -> usize {
        64 * self.words_per_mask()
    }

    /// Number of masks in use (`k·M`, or `2·k·M` in the prefix/suffix layout).
    pub fn mask_count(&self) -> usize {
        self.options.masks(&self.grid)
    }

    /// Whether `id` names a live object.
    pub fn contains(&self, id: ObjectId) -> bool {
        self.slot_of(id).is_some()
    }

    /// The slot (bit position in the masks) of object `id`, if live. Without curve ids the
    /// slot is the id itself.
    pub fn slot_of(&self, id: ObjectId) -> Option<usize> {
        if !self.options.curve_ids {
            return bit(self.live_mask(), id as usize).then_some(id as usize);
        }
        let slot = self.ids_map().slot_of(id)?;
        bit(self.live_mask(), slot).then_some(slot)
    }

    /// The object in slot `slot` (bit `slot` of a result mask), if any.
    pub fn id_of_slot(&self, slot: usize) -> Option<ObjectId> {
        bit(self.live_mask(), slot).then(|| self.id_at(slot))
    }

    /// The id of live slot `slot`.
    #[inline(always)]
    pub(crate) fn id_at(&self, slot: usize) -> ObjectId {
        if self.options.curve_ids {
            self.ids_map().id_at(slot).unwrap_or(NONE)
        } else {
            slot as ObjectId
        }
    }

    /// Whether ids are curve-ordered. `open` turns `curve_ids` on only with an id map of
    /// `64·W > 0` words, so the second test never changes the answer; it lets the compiler
    /// drop the curve-id paths of `build` and `reorder` for a storage type that has no id
    /// map (an `ArrayStorage` with `IW = 0`, as firmware uses).
    #[inline(always)]
    pub(crate) fn curve_ids(&self) -> bool {
        self.options.curve_ids && !self.id_map().is_empty()
    }

    #[inline(always)]
    pub(crate) fn id_map(&self) -> &[u64] {
        self.storage.parts().id_map
    }

    /// The id map over the capacity's slots (empty without curve ids).
    #[inline(always)]
    pub(crate) fn ids_map(&self) -> IdMap<'_> {
        let cap = if self.options.curve_ids {
            self.capacity()
        } else {
            0
        };
        let words = self.id_map();
        IdMap::new(words.get(..cap).unwrap_or(words))
    }

    /// The live ids, in increasing order.
    pub fn ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        let cap = if self.options.curve_ids {
            self.capacity()
        } else {
            0
        };
        let mapped = self.ids_map().ids();
        let direct = self
            .slots()
            .filter(move |_| cap == 0)
            .map(|s| s as ObjectId);
        mapped.chain(direct)
    }

    /// The live slots, in increasing order.
    pub(crate) fn slots(&self) -> impl Iterator<Item = usize> + '_ {
        self.live_mask().iter().enumerate().flat_map(|(i, &word)| {
            let mut word = word;
            core::iter::from_fn(move || {
                (word != 0).then(|| {
                    let b = word.trailing_zeros() as usize;
                    word &= word - 1;
                    64 * i + b
                })
            })
        })
    }

    /// The live-object mask, `W` words.
    pub fn live_mask(&self) -> &[u64] {
        self.storage.parts().live
    }

    /// All mask words in use, mask after mask (for snapshots and checks).
    pub fn mask_words(&self) -> &[u64] {
        let used = self.mask_count().saturating_mul(self.words_per_mask());
        block(self.storage.parts().masks, 0, used)
    }

    /// All summary words in use (empty without summaries).
    pub fn summary_words(&self) -> &[u64] {
        let used = self
            .mask_count()
            .saturating_mul(self.summary_words_per_mask());
        block(self.storage.parts().summaries, 0, used)
    }

    /// The mask of slice `slice` on `axis` in the plain layout; `None` if either is out of
    /// range or the layout keeps no per-slice masks.
    pub fn slice_mask(&self, axis: usize, slice: u32) -> Option<&[u64]> {
        if axis >= D || slice >= self.grid.slices()[axis] || self.options.layout != Layout::Slices {
            return None;
        }
        Some(self.mask(self.axis_base[axis] + slice as usize))
    }

    /// Summary words per mask: `ceil(W/64)`, or 0 without summaries.
    #[inline(always)]
    pub(crate) fn summary_words_per_mask(&self) -> usize {
        if self.options.summaries {
            self.words_per_mask().div_ceil(64)
        } else {
            0
        }
    }

    /// Coarse summary words per mask: [`crate::storage::coarse_words_per_mask`] when the
    /// storage keeps coarse summaries for every mask, else 0 (none are read or written).
    /// Always 0 on bare metal: only `slicemask-std`'s storage keeps them, and without the
    /// paths for them the firmware test's `full` binary is 9.5 KB smaller.
    #[inline]
    pub(crate) fn coarse_words_per_mask(&self) -> usize {
        if cfg!(target_os = "none") {
            return 0;
        }
        let cw = crate::storage::coarse_words_per_mask(self.summary_words_per_mask());
        if cw == 0 {
            return 0; // before the mask count: moves of small indexes ask on every run
        }
        let needed = self.mask_count().saturating_mul(cw);
        if self.storage.parts().coarse.len() >= needed {
            cw
        } else {
            0
        }
    }

    /// The words of mask `m`.
    #[inline(always)]
    pub(crate) fn mask(&self, m: usize) -> &[u64] {
        block(self.storage.parts().masks, m, self.words_per_mask())
    }

    /// The summary words of mask `m`.
    #[inline(always)]
    pub(crate) fn summary(&self, m: usize) -> &[u64] {
        block(
            self.storage.parts().summaries,
            m,
            self.summary_words_per_mask(),
        )
    }

    /// Mask `L[s]` (prefix layout) or `S[s]` (plain) of `axis`.
    #[inline(always)]
    pub(crate) fn low_mask_index(&self, axis: usize, s: u32) -> usize {
        // Total in `axis` (callers pass `axis < D`; where the compiler cannot see it, as in
        // closures left out of line, this is a select, not a panic path).
        self.axis_base.get(axis).copied().unwrap_or(0) + s as usize
    }

    /// Mask `H[s]` of `axis` (prefix/suffix layout only).
    #[inline(always)]
    pub(crate) fn high_mask_index(&self, axis: usize, s: u32) -> usize {
        let m = self.grid.slices_on(axis);
        self.axis_base.get(axis).copied().unwrap_or(0) + (m + s) as usize
    }

    /// The masks whose AND is the set of objects covering slice `s` of `axis` (both in
    /// range): one mask in the plain layout, two (`H[s]`, `L[s]`) in the prefix/suffix one.
    #[inline]
    pub(crate) fn slice_factors(&self, axis: usize, s: u32) -> SliceFactors<'_> {
        let mut out = SliceFactors::new();
        if self.options.layout == Layout::PrefixSuffix {
            let _ = out.push(self.mask(self.high_mask_index(axis, s)));
        }
        let _ = out.push(self.mask(self.low_mask_index(axis, s)));
        out
    }

    fn check_live(&self, id: ObjectId) -> Result<usize, Error> {
        self.slot_of(id).ok_or(Error::UnknownId { id })
    }

    /// The slices object `id` covers on each axis, read from the masks (`id` live). An axis
    /// where a corrupt index has no bit for it reads as slice 0.
    pub(crate) fn cells_of_live(&self, id: ObjectId) -> CellRange<D> {
        // The way of reading is chosen once, outside the loop over the axes, so that each
        // loop is small enough to unroll: every axis then has its own branches to predict
        // (one shared search loop measured 1.9x slower than session 1's unrolled one).
        // Each axis's pair is packed in one word: building the range from 4-byte stores
        // and copying it out in 8-byte loads stalled store forwarding.
        let mut packed = [0u64; D];
        let pack = |(lo, hi): (u32, u32)| u64::from(lo) | u64::from(hi) << 32;
        match self.column_read() {
            ColumnRead::Gather => {
                for (axis, pair) in packed.iter_mut().enumerate() {
                    *pair = pack(self.gather_slices(axis, id));
                }
            }
            ColumnRead::Search => {
                for (axis, pair) in packed.iter_mut().enumerate() {
                    *pair = pack(self.search_slices(axis, id));
                }
            }
            ColumnRead::Bisect => {
                for (axis, pair) in packed.iter_mut().enumerate() {
                    *pair = pack(self.bisect_slices(axis, id));
                }
            }
        }
        CellRange {
            lo: packed.map(|x| x as u32),
            hi: packed.map(|x| (x >> 32) as u32),
        }
    }

    /// The first and last slice object `id` covers on `axis` (see `cells_of_live`).
    #[inline]
    pub(crate) fn slices_of_live(&self, axis: usize, id: ObjectId) -> (u32, u32) {
        match self.column_read() {
            ColumnRead::Gather => self.gather_slices(axis, id),
            ColumnRead::Search => self.search_slices(axis, id),
            ColumnRead::Bisect => self.bisect_slices(axis, id),
        }
    }

    /// How `cells_of_live` reads an object's slices. Small masks (all of them in a few
    /// cache lines): every slice's bit gathered into one word without branches, then two
    /// bit scans, no early exits to mispredict. Larger masks lie a cache line or more
    /// apart per slice, and the search stops after the object's last slice (the compare
    /// bench measured the gather 1.3-1.7× slower for `cells_of` there). The prefix/suffix
    /// layout's masks are monotone in the slice: binary searches.
    #[inline(always)]
    fn column_read(&self) -> ColumnRead {
        match self.options.layout {
            Layout::PrefixSuffix => ColumnRead::Bisect,
            Layout::Slices
                if self.words_per_mask() <= GATHER_WORDS
                    && self.grid.slices().iter().all(|&m| m <= 64) =>
            {
                ColumnRead::Gather
            }
            Layout::Slices => ColumnRead::Search,
        }
    }

    /// The `S` (or `L`) masks of `axis` (`m` masks, `w` words each; empty past the end).
    #[inline(always)]
    fn axis_masks(&self, axis: usize) -> (&[u64], u32) {
        let (w, m) = (self.words_per_mask(), self.grid.slices().get(axis).copied());
        let m = m.unwrap_or(0);
        let start = self.low_mask_index(axis, 0).saturating_mul(w);
        let end = start.saturating_add((m as usize).saturating_mul(w));
        (self.storage.parts().masks.get(start..end).unwrap_or(&[]), m)
    }

    /// `ColumnRead::Gather` (plain layout, `m <= 64`, `W <= GATHER_WORDS`).
    #[inline(always)]
    fn gather_slices(&self, axis: usize, id: ObjectId) -> (u32, u32) {
        let (w, id) = (self.words_per_mask(), id as usize);
        let (word, shift) = (id / 64, id % 64);
        let (masks, _) = self.axis_masks(axis);
        // `s < m <= 64`, so `s & 63 == s`.
        let gather = |acc: u64, (s, x): (usize, &u64)| acc | (x >> shift & 1) << (s & 63);
        let bits = if w == 1 {
            masks.iter().enumerate().fold(0u64, gather)
        } else {
            let column = masks.get(word..).unwrap_or(&[]);
            column
                .iter()
                .step_by(w.max(1))
                .enumerate()
                .fold(0u64, gather)
        };
        first_run(bits)
    }

    /// `ColumnRead::Search` (plain layout): the object's bit of each mask, every `w`-th
    /// word from its own, read until its run of slices ends.
    #[inline(always)]
    fn search_slices(&self, axis: usize, id: ObjectId) -> (u32, u32) {
        let (w, id) = (self.words_per_mask(), id as usize);
        let (word, shift) = (id / 64, id % 64);
        let (masks, m) = self.axis_masks(axis);
        let column = masks.get(word..).unwrap_or(&[]);
        // Plain loops: the iterator adapters' folds were left out of line here.
        let has = |s: u32| {
            let x = column.get((s as usize).wrapping_mul(w));
            x.is_some_and(|x| x >> shift & 1 == 1)
        };
        let mut s = 0;
        while s < m && !has(s) {
            s += 1;
        }
        if s == m {
            return (0, 0);
        }
        let lo = s;
        while s + 1 < m && has(s + 1) {
            s += 1;
        }
        (lo, s)
    }

    /// `ColumnRead::Bisect` (prefix/suffix layout): `L[s]` holds the object iff
    /// `s >= lo`, `H[s]` iff `s <= hi`.
    #[inline(always)]
    fn bisect_slices(&self, axis: usize, id: ObjectId) -> (u32, u32) {
        let id = id as usize;
        let m = self.grid.slices_on(axis);
        let in_low = |s: u32| bit(self.mask(self.low_mask_index(axis, s)), id);
        let in_high = |s: u32| bit(self.mask(self.high_mask_index(axis, s)), id);
        let lo = partition_point(m, |s| !in_low(s)).min(m.saturating_sub(1));
        let hi = partition_point(m, in_high).saturating_sub(1);
        // Garbage reopened storage can put the last slice before the first: never hand
        // out an inverted range (validate() reports the damage).
        (lo, hi.max(lo))
    }
}
/// The first `s` in `0..n` where `pred` turns false (`pred` true then false), or `n`.
fn partition_point(n: u32, pred: impl Fn(u32) -> bool) -> u32 {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Word `i` of mask `m` (masks of `w` words each): one bounds check per word read; a bad
/// mask number (never for a sound index) reads as zero.
#[inline(always)]
pub(crate) fn mask_word(masks: &[u64], w: usize, m: usize, i: usize) -> u64 {
    masks
        .get(m.wrapping_mul(w).wrapping_add(i))
        .copied()
        .unwrap_or(0)
}

#[inline(always)]
pub(crate) fn bit(words: &[u64], i: usize) -> bool {
    words.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
}

#[inline(always)]
pub(crate) fn set_bit(words: &mut [u64], i: usize, on: bool) {
    if let Some(w) = words.get_mut(i / 64) {
        let m = 1u64 << (i % 64);
        if on {
            *w |= m;
        } else {
            *w &= !m;
        }
    }
}

/// The first and last slice of the first run of set bits in `bits` (bit `s`: the object
/// is in slice `s`'s mask); `(0, 0)` when none is set.
#[inline(always)]
pub(crate) fn first_run(bits: u64) -> (u32, u32) {
    if bits == 0 {
        return (0, 0);
    }
    let lo = bits.trailing_zeros();
    let run = (bits >> lo).trailing_ones();
    (lo, lo.saturating_add(run).saturating_sub(1))
}

/// How `cells_of_live` reads an object's slices (see `BinaryMasks::column_read`).
#[derive(Clone, Copy)]
enum ColumnRead {
    Gather,
    Search,
    Bisect,
}

/// Most words per mask for which `cells_of_live` gathers every slice's bit (the small-mask
/// fast path's limit too).
pub(crate) const GATHER_WORDS: usize = 4;
