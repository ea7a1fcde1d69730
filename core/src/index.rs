//! The Binary Masks index: bit masks over the objects for the slices of every axis. This
//! file holds its state and the updates; the queries are in [`crate::query`].

use crate::kernel::{Kernel, Scalar};
use crate::layout::{IdOrder, Layout, Options};
use crate::query::broad_phase::{coordinate_key, SweepTracker};
use crate::storage::{Storage, MAX_WORDS};
use crate::{Aabb, CellRange, Error, Grid};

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
    /// The axis along which live slots are sorted by first slice, if known (the broad
    /// phase's fast path).
    pub(crate) sweep_axis: Option<usize>,
    pub(crate) storage: S,
    pub(crate) kernel: K,
}

impl<const D: usize, S: Storage> BinaryMasks<D, S, Scalar> {
    /// An empty index over `grid` in `storage` (whose words are zeroed), in the plain
    /// layout, with the scalar kernel; see [`BinaryMasks::with_kernel`] for another.
    pub fn new(grid: Grid<D>, storage: S) -> Result<Self, Error> {
        Self::with_options(grid, storage, Options::PLAIN)
    }

    /// An empty index with the given layout and summaries.
    pub fn with_options(grid: Grid<D>, storage: S, options: Options) -> Result<Self, Error> {
        let mut index = Self::open(grid, storage, options)?;
        index.clear();
        Ok(index)
    }

    /// Re-opens `storage` that already holds an index over `grid` with `options` (say a
    /// buffer kept across a reset), trusting its words; call [`BinaryMasks::validate`].
    pub fn open(grid: Grid<D>, storage: S, options: Options) -> Result<Self, Error> {
        const { assert!(D >= 1 && D <= MAX_DIMS, "an index has 1 to MAX_DIMS axes") };
        let w = storage.words_per_mask();
        let parts = storage.parts();
        if w == 0 || w > MAX_WORDS || parts.live.len() != w {
            return Err(Error::BufferSize {
                expected: w.clamp(1, MAX_WORDS),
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
                    max: (room - used) * m as usize / needed,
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
            return Err(Error::BufferSize {
                expected: summary_words,
                got: parts.summaries.len(),
            });
        }
        let id_words = if options.curve_ids { 64 * w } else { 0 };
        if parts.id_map.len() < id_words {
            return Err(Error::BufferSize {
                expected: id_words,
                got: parts.id_map.len(),
            });
        }
        let len = parts.live.iter().map(|x| x.count_ones() as usize).sum();
        Ok(Self {
            grid,
            options,
            axis_base,
            len,
            sweep_axis: None,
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
            sweep_axis: self.sweep_axis,
            storage: self.storage,
            kernel,
        }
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
        // Checked both ways, so a map reopened from corrupt words still answers sanely.
        let (map, cap) = (self.id_map(), self.capacity());
        let id = id as usize;
        let slot = high(*map.get(id).filter(|_| id < cap)?) as usize;
        let names_back = map.get(slot).is_some_and(|&w| low(w) as usize == id);
        (slot < cap && names_back && bit(self.live_mask(), slot)).then_some(slot)
    }

    /// The object in slot `slot` (bit `slot` of a result mask), if any.
    pub fn id_of_slot(&self, slot: usize) -> Option<ObjectId> {
        bit(self.live_mask(), slot).then(|| self.id_at(slot))
    }

    /// The id of live slot `slot`.
    #[inline(always)]
    pub(crate) fn id_at(&self, slot: usize) -> ObjectId {
        if self.options.curve_ids {
            low(self.id_map()[slot])
        } else {
            slot as ObjectId
        }
    }

    #[inline(always)]
    pub(crate) fn id_map(&self) -> &[u64] {
        self.storage.parts().id_map
    }

    /// The live ids, in increasing order.
    pub fn ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        let cap = if self.options.curve_ids {
            self.capacity()
        } else {
            0
        };
        let mapped = self.id_map()[..cap]
            .iter()
            .enumerate()
            .filter(|(_, &w)| high(w) != NONE)
            .map(|(id, _)| id as ObjectId);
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
        &self.storage.parts().masks[..self.mask_count() * self.words_per_mask()]
    }

    /// All summary words in use (empty without summaries).
    pub fn summary_words(&self) -> &[u64] {
        &self.storage.parts().summaries[..self.mask_count() * self.summary_words_per_mask()]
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

    /// The words of mask `m`.
    #[inline(always)]
    pub(crate) fn mask(&self, m: usize) -> &[u64] {
        let w = self.words_per_mask();
        &self.storage.parts().masks[m * w..(m + 1) * w]
    }

    /// The summary words of mask `m`.
    #[inline(always)]
    pub(crate) fn summary(&self, m: usize) -> &[u64] {
        let sw = self.summary_words_per_mask();
        &self.storage.parts().summaries[m * sw..(m + 1) * sw]
    }

    /// Mask `L[s]` (prefix layout) or `S[s]` (plain) of `axis`.
    #[inline(always)]
    pub(crate) fn low_mask_index(&self, axis: usize, s: u32) -> usize {
        self.axis_base[axis] + s as usize
    }

    /// Mask `H[s]` of `axis` (prefix/suffix layout only).
    #[inline(always)]
    pub(crate) fn high_mask_index(&self, axis: usize, s: u32) -> usize {
        self.axis_base[axis] + (self.grid.slices()[axis] + s) as usize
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

    /// Adds an object with box `b` and returns its id: the lowest free one.
    pub fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let range = self.grid.cover(b)?;
        let slot = self.first_free()?;
        self.occupy(slot, &range);
        self.keep_sweep_order(slot as usize);
        if !self.options.curve_ids {
            return Ok(slot);
        }
        // As many ids as slots are free, so a free id exists below the capacity.
        let id = self.id_map()[..self.capacity()]
            .iter()
            .position(|&w| high(w) == NONE)
            .unwrap_or(0);
        self.map(slot as usize, id);
        Ok(id as ObjectId)
    }

    /// Records that slot `slot` holds object `id`.
    fn map(&mut self, slot: usize, id: usize) {
        let map = self.storage.parts_mut().id_map;
        map[slot] = (map[slot] & !LOW) | id as u64;
        map[id] = (map[id] & LOW) | ((slot as u64) << 32);
    }

    fn first_free(&self) -> Result<ObjectId, Error> {
        let live = self.live_mask();
        live.iter()
            .position(|&w| w != !0)
            .map(|i| (i * 64) as u32 + live[i].trailing_ones())
            .ok_or(Error::CapacityExhausted {
                capacity: self.capacity(),
            })
    }

    /// Marks free slot `id` live, covering `range`.
    pub(crate) fn occupy(&mut self, id: ObjectId, range: &CellRange<D>) {
        set_bit(self.storage.parts_mut().live, id as usize, true);
        for axis in 0..D {
            self.update_axis(axis, id, None, Some((range.lo[axis], range.hi[axis])));
        }
        self.len += 1;
    }

    /// Removes object `id`; its id becomes free for the next insert.
    pub fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        let slot = self.check_live(id)?;
        let range = self.cells_of_live(slot as ObjectId);
        set_bit(self.storage.parts_mut().live, slot, false);
        for axis in 0..D {
            let was = Some((range.lo[axis], range.hi[axis]));
            self.update_axis(axis, slot as ObjectId, was, None);
        }
        if self.options.curve_ids {
            let map = self.storage.parts_mut().id_map;
            map[slot] |= LOW;
            map[id as usize] |= !LOW;
        }
        self.len -= 1;
        Ok(())
    }

    /// Moves object `id` to box `b`, touching only the masks whose bit changes.
    pub fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let new = self.grid.cover(b)?;
        let slot = self.check_live(id)? as ObjectId;
        let old = self.cells_of_live(slot);
        for axis in 0..D {
            let was = (old.lo[axis], old.hi[axis]);
            let is = (new.lo[axis], new.hi[axis]);
            if was != is {
                self.update_axis(axis, slot, Some(was), Some(is));
            }
        }
        if let Some(axis) = self.sweep_axis {
            if old.lo.get(axis) != new.lo.get(axis) {
                self.keep_sweep_order(slot as usize);
            }
        }
        Ok(())
    }

    /// After live slot `slot` changed its first slice on the sweep axis (or appeared),
    /// keeps the sweep order only if it still holds next to `slot`.
    fn keep_sweep_order(&mut self, slot: usize) {
        let Some(axis) = self.sweep_axis else {
            return;
        };
        let first = |s: usize| self.cells_of_live(s as ObjectId).lo.get(axis).copied();
        let here = first(slot);
        let live = self.live_mask();
        let before = neighbour_slot(live, slot, false).map(first);
        let after = neighbour_slot(live, slot, true).map(first);
        let sorted = before.is_none_or(|b| b <= here) && after.is_none_or(|a| here <= a);
        if !sorted {
            self.sweep_axis = None;
        }
    }

    /// Sets object `id`'s bits on `axis` from covering slices `old` to covering `new`
    /// (`None`: absent), writing only the masks whose bit changes.
    fn update_axis(
        &mut self,
        axis: usize,
        id: ObjectId,
        old: Option<(u32, u32)>,
        new: Option<(u32, u32)>,
    ) {
        let m = self.grid.slices()[axis];
        let member = |r: Option<(u32, u32)>, keep: &dyn Fn((u32, u32)) -> bool| r.is_some_and(keep);
        match self.options.layout {
            Layout::Slices => {
                let span = |r: Option<(u32, u32)>| r.unwrap_or((m, 0));
                let (lo, hi) = (span(old).0.min(span(new).0), span(old).1.max(span(new).1));
                for s in lo..=hi.min(m - 1) {
                    let covers = |r: (u32, u32)| r.0 <= s && s <= r.1;
                    let is = member(new, &covers);
                    if member(old, &covers) != is {
                        self.set_mask_bit(self.low_mask_index(axis, s), id, is);
                    }
                }
            }
            Layout::PrefixSuffix => {
                for s in 0..m {
                    let starts_by = |r: (u32, u32)| r.0 <= s;
                    let is = member(new, &starts_by);
                    if member(old, &starts_by) != is {
                        self.set_mask_bit(self.low_mask_index(axis, s), id, is);
                    }
                    let ends_from = |r: (u32, u32)| r.1 >= s;
                    let is = member(new, &ends_from);
                    if member(old, &ends_from) != is {
                        self.set_mask_bit(self.high_mask_index(axis, s), id, is);
                    }
                }
            }
        }
    }

    /// Sets or clears bit `id` of mask `m`, keeping its summary exact.
    fn set_mask_bit(&mut self, m: usize, id: ObjectId, on: bool) {
        let (w, sw) = (self.words_per_mask(), self.summary_words_per_mask());
        let parts = self.storage.parts_mut();
        let mask = &mut parts.masks[m * w..(m + 1) * w];
        set_bit(mask, id as usize, on);
        if sw > 0 {
            let word = id as usize / 64;
            let nonzero = mask[word] != 0;
            set_bit(&mut parts.summaries[m * sw..(m + 1) * sw], word, nonzero);
        }
    }

    /// Replaces the contents with `boxes`, object `i` getting id `i`. Every box is checked
    /// before anything changes.
    pub fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        if boxes.len() > self.capacity() {
            return Err(Error::CapacityExhausted {
                capacity: self.capacity(),
            });
        }
        for b in boxes {
            self.grid.cover(b)?;
        }
        self.clear();
        if !self.options.curve_ids {
            let mut order = SweepTracker::new();
            for (id, b) in boxes.iter().enumerate() {
                if let Ok(range) = self.grid.cover(b) {
                    self.place(id as ObjectId, &range);
                    order.push(&range);
                }
            }
            self.finish_placing();
            self.sweep_axis = order.sorted_axis();
            return Ok(());
        }
        let map = self.storage.parts_mut().id_map;
        for (k, w) in map.iter_mut().enumerate().take(boxes.len()) {
            *w = k as u64;
        }
        self.place_mapped(boxes, boxes.len());
        Ok(())
    }

    /// Bulk loading: like [`Self::occupy`], but in the prefix/suffix layout only the
    /// object's first `L` and last `H` mask get its bit; [`Self::finish_placing`] then
    /// spreads them in one sweep, `O(M·W)` words instead of `O(M)` per object.
    fn place(&mut self, slot: ObjectId, range: &CellRange<D>) {
        if self.options.layout == Layout::Slices {
            return self.occupy(slot, range);
        }
        set_bit(self.storage.parts_mut().live, slot as usize, true);
        for axis in 0..D {
            self.set_mask_bit(self.low_mask_index(axis, range.lo[axis]), slot, true);
            self.set_mask_bit(self.high_mask_index(axis, range.hi[axis]), slot, true);
        }
        self.len += 1;
    }

    /// Completes a bulk load begun with [`Self::place`]: `L[s] |= L[s-1]` upwards and
    /// `H[s] |= H[s+1]` downwards on every axis, then the summaries afresh.
    fn finish_placing(&mut self) {
        if self.options.layout == Layout::Slices {
            return;
        }
        let w = self.words_per_mask();
        for axis in 0..D {
            let m = self.grid.slices()[axis];
            for s in 1..m {
                let (below, at) = (
                    self.low_mask_index(axis, s - 1),
                    self.low_mask_index(axis, s),
                );
                let masks = self.storage.parts_mut().masks;
                let (lower, upper) = masks.split_at_mut(at * w);
                self.kernel.or_into(&mut upper[..w], &lower[below * w..]);
            }
            for s in (0..m.saturating_sub(1)).rev() {
                let (at, above) = (
                    self.high_mask_index(axis, s),
                    self.high_mask_index(axis, s + 1),
                );
                let masks = self.storage.parts_mut().masks;
                let (lower, upper) = masks.split_at_mut(above * w);
                self.kernel
                    .or_into(&mut lower[at * w..at * w + w], &upper[..w]);
            }
        }
        let sw = self.summary_words_per_mask();
        if sw > 0 {
            let used = self.mask_count();
            let parts = self.storage.parts_mut();
            for (mask, summary) in parts.masks[..used * w]
                .chunks(w)
                .zip(parts.summaries.chunks_mut(sw))
            {
                summary.fill(0);
                for (i, &word) in mask.iter().enumerate() {
                    set_bit(summary, i, word != 0);
                }
            }
        }
    }

    /// With curve ids: gives the live objects new slots along the Morton curve of their
    /// boxes' centres, restoring coherence after inserts. `boxes[id]` is object `id`'s
    /// box; ids do not change. Without curve ids this does nothing.
    pub fn reorder(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        if !self.options.curve_ids {
            return Ok(());
        }
        for id in self.ids() {
            let b = boxes.get(id as usize).ok_or(Error::BufferSize {
                expected: id as usize + 1,
                got: boxes.len(),
            })?;
            self.grid.cover(b)?;
        }
        // Gather the live ids into the low halves of the first words: the k-th live id is
        // at least k, so no high half is overwritten before it is read.
        let cap = self.capacity();
        let map = self.storage.parts_mut().id_map;
        let mut n = 0;
        for id in 0..cap {
            if high(map[id]) != NONE {
                map[n] = (map[n] & !LOW) | id as u64;
                n += 1;
            }
        }
        self.clear_masks();
        self.place_mapped(boxes, n);
        Ok(())
    }

    /// The low halves of the first `n` map words name the objects to place (`boxes[id]`
    /// valid): sorts them along the curve, then gives them slots `0..n`.
    fn place_mapped(&mut self, boxes: &[Aabb<D>], n: usize) {
        let grid = self.grid;
        let sweep_axis = match self.options.id_order {
            IdOrder::Morton => None,
            IdOrder::Sweep => {
                let mut spread = SweepTracker::new();
                for &w in &self.id_map()[..n] {
                    if let Ok(range) = grid.cover(&boxes[low(w) as usize]) {
                        spread.push(&range);
                    }
                }
                Some(spread.best_axis())
            }
        };
        let map = self.storage.parts_mut().id_map;
        // Key: the top 32 bits of the Morton code (or the lower face on the sweep axis)
        // above the id, so one u64 sort orders by curve position, ties by id.
        for w in map[..n].iter_mut() {
            let id = low(*w) as usize;
            let key = match sweep_axis {
                Some(axis) => coordinate_key(boxes[id].lo[axis]),
                None => curve_key(&grid, &boxes[id]),
            };
            *w = (u64::from(key) << 32) | id as u64;
        }
        map[..n].sort_unstable();
        map[..n].iter_mut().for_each(|w| *w |= !LOW); // no id has a slot yet
        map[n..].fill(!0); // free slots, free ids
        let mut order = SweepTracker::new();
        for slot in 0..n {
            let id = low(self.id_map()[slot]) as usize;
            if let Ok(range) = grid.cover(&boxes[id]) {
                self.place(slot as ObjectId, &range);
                order.push(&range);
            }
            self.map(slot, id);
        }
        self.finish_placing();
        self.sweep_axis = order.sorted_axis();
    }

    /// Removes every object.
    pub fn clear(&mut self) {
        self.clear_masks();
        let ids = if self.options.curve_ids {
            self.capacity()
        } else {
            0
        };
        self.storage.parts_mut().id_map[..ids].fill(!0);
    }

    /// Empties the live mask, masks and summaries (not the id map).
    fn clear_masks(&mut self) {
        let used = self.mask_count() * self.words_per_mask();
        let summaries = self.mask_count() * self.summary_words_per_mask();
        let parts = self.storage.parts_mut();
        parts.live.fill(0);
        parts.masks[..used].fill(0);
        parts.summaries[..summaries].fill(0);
        self.len = 0;
        // No slots: sorted along any axis, so inserts in sweep order keep the fast path.
        self.sweep_axis = Some(0);
    }

    /// The slices object `id` covers on each axis, read from the masks (`id` live). An axis
    /// where a corrupt index has no bit for it reads as slice 0.
    pub(crate) fn cells_of_live(&self, id: ObjectId) -> CellRange<D> {
        let mut range = CellRange {
            lo: [0; D],
            hi: [0; D],
        };
        let id = id as usize;
        for axis in 0..D {
            let m = self.grid.slices()[axis];
            match self.options.layout {
                Layout::Slices => {
                    let has = |s: u32| bit(self.mask(self.low_mask_index(axis, s)), id);
                    if let Some(lo) = (0..m).find(|&s| has(s)) {
                        range.lo[axis] = lo;
                        range.hi[axis] = (lo..m).take_while(|&s| has(s)).last().unwrap_or(lo);
                    }
                }
                Layout::PrefixSuffix => {
                    // L[s] holds the object iff s >= lo; H[s] iff s <= hi: binary searches.
                    let in_low = |s: u32| bit(self.mask(self.low_mask_index(axis, s)), id);
                    let in_high = |s: u32| bit(self.mask(self.high_mask_index(axis, s)), id);
                    range.lo[axis] = partition_point(m, |s| !in_low(s)).min(m - 1);
                    range.hi[axis] = partition_point(m, in_high).saturating_sub(1);
                }
            }
        }
        range
    }
}

/// No id, or no slot, in a half of an id-map word.
const NONE: u32 = u32::MAX;
/// The low half of an id-map word.
const LOW: u64 = 0xffff_ffff;

#[inline(always)]
pub(crate) fn low(w: u64) -> u32 {
    w as u32
}

#[inline(always)]
pub(crate) fn high(w: u64) -> u32 {
    (w >> 32) as u32
}

/// The top 32 bits of the Morton code of the box centre, quantised to the domain.
fn curve_key<const D: usize>(grid: &Grid<D>, b: &Aabb<D>) -> u32 {
    let bits = (32 / D as u32).max(1);
    let domain = grid.domain();
    let mut q = [0u32; D];
    for axis in 0..D {
        let (lo, hi) = (f64::from(domain.lo[axis]), f64::from(domain.hi[axis]));
        let c = 0.5 * (f64::from(b.lo[axis]) + f64::from(b.hi[axis]));
        let t = ((c - lo) / (hi - lo)).clamp(0.0, 1.0);
        q[axis] = (t * ((1u64 << bits) - 1) as f64) as u32;
    }
    let mut key = 0u32;
    for bit in (0..bits).rev() {
        for &qa in &q {
            key = (key << 1) | ((qa >> bit) & 1);
        }
    }
    key
}

/// The nearest set bit of `words` above (`up`) or below `slot`.
fn neighbour_slot(words: &[u64], slot: usize, up: bool) -> Option<usize> {
    let (word, bit) = (slot / 64, slot % 64);
    let own = *words.get(word)?;
    if up {
        let here = own & (!1u64 << bit);
        if here != 0 {
            return Some(64 * word + here.trailing_zeros() as usize);
        }
        let (k, &w) = words
            .iter()
            .enumerate()
            .skip(word + 1)
            .find(|(_, &w)| w != 0)?;
        Some(64 * k + w.trailing_zeros() as usize)
    } else {
        let here = own & ((1u64 << bit) - 1);
        if here != 0 {
            return Some(64 * word + 63 - here.leading_zeros() as usize);
        }
        let (k, &w) = words[..word]
            .iter()
            .enumerate()
            .rev()
            .find(|(_, &w)| w != 0)?;
        Some(64 * k + 63 - w.leading_zeros() as usize)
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

#[inline(always)]
pub(crate) fn bit(words: &[u64], i: usize) -> bool {
    words.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
}

#[inline(always)]
fn set_bit(words: &mut [u64], i: usize, on: bool) {
    if let Some(w) = words.get_mut(i / 64) {
        let m = 1u64 << (i % 64);
        if on {
            *w |= m;
        } else {
            *w &= !m;
        }
    }
}
