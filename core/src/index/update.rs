//! The updates of a [`BinaryMasks`] index: insert, remove, move, build, reorder, clear.

use super::id_map::{low, IdMapMut, NONE};
use super::{set_bit, BinaryMasks, ObjectId};
use crate::curve::{hilbert_key, morton_key};
use crate::kernel::Kernel;
use crate::layout::{IdOrder, Layout};
use crate::query::broad_phase::{coordinate_key, SweepTracker};
use crate::query::tiled::{TileCheck, Tiling};
use crate::storage::{block, block_mut, summarize, write_coarse_summaries, StorageMut};
use crate::{Aabb, CellRange, Error};

impl<const D: usize, S: StorageMut, K: Kernel> BinaryMasks<D, S, K> {
    /// Adds an object with box `b` and returns its id: the lowest free one.
    pub fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let (range, inside) = self.grid.cover_and_holds(b)?;
        let slot = self.first_free()?;
        self.in_domain &= inside;
        self.sweep_exact = false;
        self.write_slot_box(slot as usize, b);
        self.tiling = None;
        if !self.options.curve_ids {
            self.occupy(slot, &range);
            self.keep_sweep_order(slot as usize);
            return Ok(slot);
        }
        // The lowest free id, searched from the floor below which every id is in use, so
        // a run of inserts reads each map word once. A sound map has as many free ids as
        // free slots; a corrupt reopened one may not.
        let id = self
            .ids_map()
            .free_id_from(self.free_id_floor)
            .ok_or(Error::CorruptIdMap)?;
        self.occupy(slot, &range);
        self.map(slot as usize, id);
        self.free_id_floor = id + 1;
        self.keep_sweep_order(slot as usize);
        Ok(id as ObjectId)
    }

    /// Records that slot `slot` holds object `id`.
    fn map(&mut self, slot: usize, id: usize) {
        self.ids_map_mut().assign(slot, id);
    }

    fn first_free(&self) -> Result<ObjectId, Error> {
        let live = self.live_mask();
        live.iter()
            .enumerate()
            .find(|(_, &w)| w != !0)
            .map(|(i, w)| (i * 64) as u32 + w.trailing_ones())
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
        self.tiling = None;
        for axis in 0..D {
            let was = Some((range.lo[axis], range.hi[axis]));
            self.update_axis(axis, slot as ObjectId, was, None);
        }
        let zero = Aabb::new([0.0; D], [0.0; D]);
        self.write_slot_box(slot, &zero);
        if self.options.curve_ids {
            self.ids_map_mut().release(slot, id as usize);
            self.free_id_floor = self.free_id_floor.min(id as usize);
        }
        self.len -= 1;
        Ok(())
    }

    /// Moves object `id` to box `b`, touching only the masks whose bit changes.
    // Always inlined, the set-up for a rewrite kept out of line (`move_columns`): in the
    // caller's loop the grid's and the masks' constants stay in registers across moves
    // (left to the compiler, a bench's fixed-array moves were not inlined and took 1-5 ns
    // more than before the inline check). Not on bare metal, where each call site's copy
    // cost the firmware test's `full` binary 1.5 KB.
    #[cfg_attr(not(target_os = "none"), inline(always))]
    pub fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let (new, inside) = self.grid.cover_and_holds(b)?;
        let slot = self.check_live(id)? as ObjectId;
        self.in_domain &= inside;
        self.write_slot_box(slot as usize, b);
        self.sweep_exact = false;
        self.tiling = None;
        // The common small step keeps every slice: told here, inline, by at most four bit
        // reads an axis, so that it never pays `move_columns`' set-up for the rewrite
        // (at p = 64, M = 7 that set-up alone was 42 of the 210 instructions a step took).
        // A plain loop: `array::from_fn` left its closure out of line (60% of a step).
        let mut changed = [false; D];
        let mut any_changed = false;
        for (axis, changed) in changed.iter_mut().enumerate() {
            *changed = !self.covers_exactly(axis, slot, (new.lo[axis], new.hi[axis]));
            any_changed |= *changed;
        }
        if any_changed && self.move_columns(slot, &new, &changed) {
            self.keep_sweep_order(slot as usize);
        }
        Ok(())
    }

    /// `move_to`'s work on the masks: each axis whose slices `changed`, by the cheapest way
    /// its column allows. Returns whether the first slice on the sweep axis changed.
    #[inline(never)]
    fn move_columns(&mut self, slot: ObjectId, new: &CellRange<D>, changed: &[bool; D]) -> bool {
        // Only the sweep axis's first slice is kept (no copy of the whole old range: its
        // 4-byte fields read back as wider words stalled store forwarding).
        let sweep_axis = self.known_sweep_axis();
        let mut moved_on_sweep_axis = false;
        for axis in 0..D {
            if !changed[axis] {
                continue;
            }
            let is = (new.lo[axis], new.hi[axis]);
            let on_sweep_axis = sweep_axis == Some(axis);
            let was = if self.small_column(axis) {
                self.rewrite_small_column(axis, slot, is, on_sweep_axis)
            } else {
                let was = self.slices_of_live(axis, slot);
                if was != is {
                    self.update_axis(axis, slot, Some(was), Some(is));
                }
                Some(was)
            };
            moved_on_sweep_axis |= on_sweep_axis && was.is_some_and(|was| was.0 != is.0);
        }
        moved_on_sweep_axis
    }

    /// After live slot `slot` changed its first slice on the sweep axis (or appeared),
    /// keeps the sweep order only if it still holds next to `slot`.
    fn keep_sweep_order(&mut self, slot: usize) {
        let Some(axis) = self.known_sweep_axis() else {
            return;
        };
        let first = |s: usize| self.slices_of_live(axis, s as ObjectId).0;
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
    /// (`None`: absent), writing only the masks whose bit changes: the changed slices are
    /// computed from the two ranges, never found by scanning the axis.
    #[inline]
    fn update_axis(
        &mut self,
        axis: usize,
        id: ObjectId,
        old: Option<(u32, u32)>,
        new: Option<(u32, u32)>,
    ) {
        let m = self.grid.slices_on(axis);
        match self.options.layout {
            Layout::Slices => {
                // Slice by slice: an object's run is a slice or two long, shorter than a
                // pass's set-up (two `set_run` passes measured 16% more instructions a move
                // at p = 1,024).
                let inside =
                    |r: Option<(u32, u32)>, s: u32| r.is_some_and(|r| r.0 <= s && s <= r.1);
                if let Some((lo, hi)) = old {
                    for s in lo..=hi.min(m.saturating_sub(1)) {
                        if !inside(new, s) {
                            self.set_mask_bit(self.low_mask_index(axis, s), id, false);
                        }
                    }
                }
                if let Some((lo, hi)) = new {
                    for s in lo..=hi.min(m.saturating_sub(1)) {
                        if !inside(old, s) {
                            self.set_mask_bit(self.low_mask_index(axis, s), id, true);
                        }
                    }
                }
            }
            Layout::PrefixSuffix => {
                // L[s] holds the object iff s >= lo (absent: lo = m); H[s] iff s < hi + 1
                // (absent: 0). Only the slices between the old and new bound change, all
                // the same way: into L if the lower bound went down, out if it went up.
                let start = |r: Option<(u32, u32)>| r.map_or(m, |r| r.0.min(m));
                let end = |r: Option<(u32, u32)>| r.map_or(0, |r| r.1.saturating_add(1).min(m));
                let (was, is) = (start(old), start(new));
                let first = self.low_mask_index(axis, was.min(is));
                self.set_run(first, was.abs_diff(is), id, is < was);
                let (was, is) = (end(old), end(new));
                let first = self.high_mask_index(axis, was.min(is));
                self.set_run(first, was.abs_diff(is), id, is > was);
            }
        }
    }

    /// Sets (`on`) or clears bit `id` of the `count` masks from mask `first` on (a run of
    /// one axis's slices), keeping their summaries exact: one pass over the
    /// object's word of each mask (every `W`-th word; for `W = 1` without summaries a
    /// contiguous run the compiler vectorises), each summary bit beside its word. A move in the
    /// prefix/suffix layout at `M = 80` rewrites about 160 masks; bit by bit, each with
    /// its own index arithmetic, bounds check and summary update, that cost 28
    /// instructions a mask.
    #[inline]
    fn set_run(&mut self, first: usize, count: u32, id: ObjectId, on: bool) {
        let (w, sw) = (self.words_per_mask(), self.summary_words_per_mask());
        let cw = self.coarse_words_per_mask();
        let (word, shift) = (id as usize / 64, id % 64);
        let count = count as usize;
        if word >= w || count == 0 {
            return; // never for a live slot; an empty run
        }
        let parts = self.storage.parts_mut();
        let start = first.saturating_mul(w);
        let end = start.saturating_add(count.saturating_mul(w));
        let Some(column) = parts.masks.get_mut(start..end) else {
            return; // never for a sound index
        };
        let (keep, set) = (!(1u64 << shift), u64::from(on) << shift);
        if sw == 0 {
            if w == 1 {
                column.iter_mut().for_each(|x| *x = *x & keep | set);
            } else {
                let words = column
                    .chunks_exact_mut(w.max(1))
                    .filter_map(|mask| mask.get_mut(word));
                words.for_each(|x| *x = *x & keep | set);
            }
            return;
        }
        // With summaries, each mask's summary bit after its word (fixed strides, no
        // `skip`/`step_by` adapters: those cost 60% of a move at p = 1,024). The summary
        // chunks are taken by `next`, not zipped in: the zip's length divides by the chunk
        // size, a division-by-zero panic path the firmware link check found once inlining
        // changed.
        let (summary_word, summary_shift) = (word / 64, word % 64);
        let summaries = parts.summaries.get_mut(first.saturating_mul(sw)..);
        let mut summaries = summaries.unwrap_or_default().chunks_exact_mut(sw.max(1));
        for (k, mask) in column.chunks_exact_mut(w.max(1)).enumerate() {
            let Some(summary) = summaries.next() else {
                return; // never for a sound index
            };
            if let (Some(x), Some(s)) = (mask.get_mut(word), summary.get_mut(summary_word)) {
                *x = *x & keep | set;
                *s = *s & !(1u64 << summary_shift) | u64::from(*x != 0) << summary_shift;
                if cw > 0 {
                    let nonzero = *s != 0;
                    set_bit(
                        block_mut(parts.coarse, first + k, cw),
                        summary_word,
                        nonzero,
                    );
                }
            }
        }
    }

    /// Whether live object `id` covers exactly slices `lo..=hi` of `axis`, from at most four
    /// bits: in at both ends, out just past them (an object's slices are one run).
    #[inline(always)]
    fn covers_exactly(&self, axis: usize, id: ObjectId, (lo, hi): (u32, u32)) -> bool {
        let m = self.grid.slices_on(axis);
        let (w, word, shift) = (self.words_per_mask(), id as usize / 64, id % 64);
        let masks = self.storage.parts().masks;
        // One bounds check per word read (a mask's block first cost as much again).
        // Short-circuited: the four bits combined without branches took more instructions.
        let has = |mask: usize| super::mask_word(masks, w, mask, word) >> shift & 1 == 1;
        let first = self.low_mask_index(axis, 0);
        let last = match self.options.layout {
            Layout::Slices => first,
            // L[s] holds the object iff s >= lo, H[s] iff s <= hi.
            Layout::PrefixSuffix => first + m as usize,
        };
        let (lo_at, hi_at) = (first + lo as usize, last + hi as usize);
        has(lo_at)
            && has(hi_at)
            && (lo == 0 || !has(lo_at - 1))
            && (hi.saturating_add(1) >= m || !has(hi_at + 1))
    }

    /// Whether `rewrite_small_column` serves `axis`: every mask of it in a few words, so
    /// that one branch-free pass over the object's bit of each mask costs less than
    /// finding the old slices first and then the masks whose bit changes.
    #[inline(always)]
    fn small_column(&self, axis: usize) -> bool {
        axis < D && self.grid.slices_on(axis) <= 64 && self.words_per_mask() <= super::GATHER_WORDS
    }

    /// Sets object `id`'s bit in every mask of `axis` to whether the object covers `new`
    /// there, in one pass; with `read_old`, the pass also reads the old bits and returns the
    /// slices the object covered before (the first run, as `slices_of_live` reads them).
    /// Summaries stay exact. Needs `small_column(axis)`.
    #[inline]
    fn rewrite_small_column(
        &mut self,
        axis: usize,
        id: ObjectId,
        new: (u32, u32),
        read_old: bool,
    ) -> Option<(u32, u32)> {
        let m = self.grid.slices_on(axis);
        // `lo <= hi < m <= 64`: every shift below is in range.
        let (lo, hi) = (new.0 & 63, new.1 & 63);
        let low_first = self.low_mask_index(axis, 0);
        if !read_old && self.summary_words_per_mask() == 0 {
            // Nothing to read back: clear the bit everywhere, then set it on the run.
            match self.options.layout {
                Layout::Slices => self.assign_run(low_first, m, id, (lo, hi + 1)),
                Layout::PrefixSuffix => {
                    self.assign_run(low_first, m, id, (lo, m));
                    self.assign_run(self.high_mask_index(axis, 0), m, id, (0, hi + 1));
                }
            }
            return None;
        }
        let (from_lo, to_hi) = (!0u64 << lo, !0u64 >> (63 - hi));
        if self.options.layout == Layout::Slices {
            let low = self.rewrite_bits(low_first, m, id, from_lo & to_hi, read_old);
            return read_old.then(|| super::first_run(low));
        }
        // L[s] holds the object iff s >= lo, H[s] iff s <= hi.
        let low = self.rewrite_bits(low_first, m, id, from_lo, read_old);
        let high = self.rewrite_bits(self.high_mask_index(axis, 0), m, id, to_hi, read_old);
        let first = low.trailing_zeros().min(m.saturating_sub(1));
        let last = high.trailing_ones().saturating_sub(1);
        read_old.then_some((first, last.max(first)))
    }

    /// Clears bit `id` of masks `first..first + m` and sets it again in masks
    /// `first + run.0..first + run.1` (`run.1 <= m`), summaries aside: for one word per
    /// mask, passes over disjoint parts of the column that the compiler turns into vector
    /// code, with no per-mask shifts.
    #[inline(always)]
    fn assign_run(&mut self, first: usize, m: u32, id: ObjectId, run: (u32, u32)) {
        let w = self.words_per_mask();
        let (word, bit) = (id as usize / 64, 1u64 << (id % 64));
        let masks = self.storage.parts_mut().masks;
        let start = first.saturating_mul(w);
        let end = start.saturating_add((m as usize).saturating_mul(w));
        let column = masks.get_mut(start..end).unwrap_or_default();
        if w == 1 {
            // Three disjoint passes: a pass that re-read words the one before had just
            // stored as vectors would wait for the store to reach the cache.
            let (start, end) = (run.0 as usize, run.1 as usize);
            let (before, rest) = column.split_at_mut(start.min(column.len()));
            let (inside, after) = rest.split_at_mut(end.saturating_sub(start).min(rest.len()));
            before.iter_mut().for_each(|x| *x &= !bit);
            inside.iter_mut().for_each(|x| *x |= bit);
            after.iter_mut().for_each(|x| *x &= !bit);
        } else {
            let (first_in, len) = (run.0 as usize, run.1.saturating_sub(run.0) as usize);
            let words = column.chunks_exact_mut(w.max(1));
            let words = words.filter_map(|mask| mask.get_mut(word));
            words.enumerate().for_each(|(s, x)| {
                let inside = s.wrapping_sub(first_in) < len;
                *x = *x & !bit | u64::from(inside) << (id % 64);
            });
        }
    }

    /// Sets bit `id` of masks `first..first + m` (`m <= 64`) to bit `s` of `want` for the
    /// `s`-th of them, keeping summaries exact. Returns the old bits (bit `s`: mask
    /// `first + s` had it) when `read_old` or summaries need them, else 0: without them the
    /// pass is a plain read-modify-write of each word, which the compiler vectorises (a
    /// move at p = 64, M = 7 measured 43 ns with the old bits always read, 34 ns without).
    #[inline(always)]
    fn rewrite_bits(
        &mut self,
        first: usize,
        m: u32,
        id: ObjectId,
        want: u64,
        read_old: bool,
    ) -> u64 {
        let (w, sw) = (self.words_per_mask(), self.summary_words_per_mask());
        let cw = self.coarse_words_per_mask();
        let read_old = read_old || sw > 0;
        let (word, shift) = (id as usize / 64, id % 64);
        let parts = self.storage.parts_mut();
        let start = first.saturating_mul(w);
        let end = start.saturating_add((m as usize).saturating_mul(w));
        let column = parts.masks.get_mut(start..end).unwrap_or_default();
        let bit = 1u64 << shift;
        let mut before = 0u64;
        let mut rewrite = |s: usize, x: &mut u64| {
            if read_old {
                before |= (*x >> shift & 1) << (s & 63);
            }
            *x = *x & !bit | (want >> (s & 63) & 1) << shift;
        };
        if w == 1 {
            column
                .iter_mut()
                .enumerate()
                .for_each(|(s, x)| rewrite(s, x));
        } else {
            let words = column.chunks_exact_mut(w.max(1));
            let words = words.filter_map(|mask| mask.get_mut(word));
            words.enumerate().for_each(|(s, x)| rewrite(s, x));
        }
        if sw > 0 {
            // Only the masks whose bit changed can change their summary bit.
            let in_range = (!0u64).checked_shr(64 - m.min(64)).unwrap_or(0);
            let mut changed = (before ^ want) & in_range;
            while changed != 0 {
                let s = changed.trailing_zeros() as usize;
                changed &= changed - 1;
                let mask = block_mut(parts.masks, first.saturating_add(s), w);
                let nonzero = mask.get(word).is_some_and(|&x| x != 0);
                let m = first.saturating_add(s);
                set_bit(block_mut(parts.summaries, m, sw), word, nonzero);
                sync_coarse(parts.summaries, parts.coarse, m, word / 64, (sw, cw));
            }
        }
        before
    }

    /// Sets or clears bit `id` of mask `m`, keeping its summary exact.
    #[inline]
    fn set_mask_bit(&mut self, m: usize, id: ObjectId, on: bool) {
        let (w, sw) = (self.words_per_mask(), self.summary_words_per_mask());
        let cw = self.coarse_words_per_mask();
        let (word, bit) = (id as usize / 64, 1u64 << (id % 64));
        if word >= w {
            return; // never for a live slot
        }
        let parts = self.storage.parts_mut();
        // One bounds check for the word itself, not a block slice first.
        let Some(x) = parts.masks.get_mut(m.wrapping_mul(w).wrapping_add(word)) else {
            return;
        };
        if on {
            *x |= bit;
        } else {
            *x &= !bit;
        }
        if sw > 0 {
            let nonzero = *x != 0;
            set_bit(block_mut(parts.summaries, m, sw), word, nonzero);
            sync_coarse(parts.summaries, parts.coarse, m, word / 64, (sw, cw));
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
        let mut in_domain = true;
        for b in boxes {
            in_domain &= self.grid.cover_and_holds(b)?.1;
        }
        self.clear();
        self.in_domain = in_domain;
        if !self.curve_ids() {
            let mut order = SweepTracker::new();
            for (id, b) in boxes.iter().enumerate() {
                if let Ok(range) = self.grid.cover(b) {
                    self.place(id as ObjectId, &range);
                    self.write_slot_box(id, b);
                    order.push(&range, b);
                }
            }
            self.finish_placing();
            self.set_sweep_axis(order.sorted_axis());
            self.sweep_exact = order.exactly_sorted(self.known_sweep_axis());
            return Ok(());
        }
        let map = self.storage.parts_mut().id_map;
        for (k, w) in map.iter_mut().enumerate().take(boxes.len()) {
            *w = k as u64;
        }
        self.place_mapped(boxes, boxes.len());
        self.free_id_floor = boxes.len();
        Ok(())
    }

    /// [`Self::build`], and with plain ids also a check of whether `boxes` come in tiled
    /// order (as `slicemask_std::broad_phase::tiled_order` sorts them): then exact self
    /// pairs over these boxes take the tiled sweep ([`Self::is_tiled`]). One more `O(p)`
    /// pass than `build`, kept out of it so that code which never asks for pairs (firmware)
    /// does not link the tiling. With curve ids this is `build` (`IdOrder::Tiled` tiles).
    pub fn build_for_pairs(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        self.build(boxes)?;
        if !self.curve_ids() {
            let mut order = SweepTracker::new();
            for b in boxes {
                if let Ok(range) = self.grid.cover(b) {
                    order.push(&range, b);
                }
            }
            let tiling = Tiling::new(&self.grid, order.best_axis(), order.widest(), order.count())
                .and_then(|t| t.measured(boxes.iter()));
            let mut check = TileCheck::new(tiling);
            boxes.iter().for_each(|b| check.push(b));
            self.tiling = check.result();
        }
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
                or_block(self.kernel, self.storage.parts_mut().masks, at, below, w);
            }
            for s in (0..m.saturating_sub(1)).rev() {
                let (at, above) = (
                    self.high_mask_index(axis, s),
                    self.high_mask_index(axis, s + 1),
                );
                or_block(self.kernel, self.storage.parts_mut().masks, at, above, w);
            }
        }
        let sw = self.summary_words_per_mask();
        if sw > 0 {
            let used = self.mask_count();
            let parts = self.storage.parts_mut();
            let used_words = parts.masks.len().min(used.saturating_mul(w));
            for (mask, summary) in parts
                .masks
                .get(..used_words)
                .unwrap_or_default()
                .chunks(w.max(1))
                .zip(parts.summaries.chunks_mut(sw))
            {
                summarize(mask, summary);
            }
            if self.coarse_words_per_mask() > 0 {
                let parts = self.storage.parts_mut();
                write_coarse_summaries(parts.summaries, sw, parts.coarse);
            }
        }
    }

    /// With curve ids: gives the live objects new slots along the curve of their
    /// boxes' centres, restoring coherence after inserts. `boxes[id]` is object `id`'s
    /// box; ids do not change. Without curve ids this does nothing.
    pub fn reorder(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        if !self.curve_ids() {
            return Ok(());
        }
        let mut in_domain = true;
        for id in self.ids() {
            let b = boxes.get(id as usize).ok_or(Error::MissingBox {
                id,
                boxes: boxes.len(),
            })?;
            in_domain &= self.grid.cover_and_holds(b)?.1;
        }
        let n = self.ids_map_mut().gather_ids();
        self.clear_masks();
        self.clear_boxes();
        self.in_domain = in_domain;
        self.place_mapped(boxes, n);
        Ok(())
    }

    /// The low halves of the first `n` map words name the objects to place (`boxes[id]`
    /// valid): sorts them along the curve, then gives them slots `0..n`.
    fn place_mapped(&mut self, boxes: &[Aabb<D>], n: usize) {
        let grid = self.grid;
        let mut tiling = None;
        let sweep_axis = match self.options.id_order {
            IdOrder::Morton | IdOrder::Hilbert => None,
            IdOrder::Sweep | IdOrder::Tiled => {
                let mut spread = SweepTracker::new();
                let map = self.storage.parts().id_map;
                let placed = || {
                    let map = map.get(..n).unwrap_or(map);
                    map.iter().filter_map(|&w| boxes.get(low(w) as usize))
                };
                for b in placed() {
                    if let Ok(range) = grid.cover(b) {
                        spread.push(&range, b);
                    }
                }
                if self.options.id_order == IdOrder::Tiled {
                    tiling =
                        Tiling::new(&grid, spread.best_axis(), spread.widest(), spread.count())
                            .and_then(|t| t.measured(placed()));
                }
                Some(spread.best_axis())
            }
        };
        let hilbert = self.options.id_order == IdOrder::Hilbert;
        let map = self.storage.parts_mut().id_map;
        let n = n.min(map.len());
        let (placed, free) = map.split_at_mut(n);
        // Key: the curve position (or the lower face on the sweep axis, or the tiled
        // column) above the id, so one u64 sort orders by curve position, ties
        // by id. An id without a box (not so for any caller) sorts last and is placed
        // nowhere.
        for w in placed.iter_mut() {
            let id = low(*w) as usize;
            let key = boxes
                .get(id)
                .map_or(u32::MAX, |b| match (&tiling, sweep_axis) {
                    (Some(t), _) => u32::try_from(t.column(b)).unwrap_or(u32::MAX),
                    (None, Some(axis)) => b.lo.get(axis).map_or(u32::MAX, |&x| coordinate_key(x)),
                    (None, None) if hilbert => hilbert_key(grid.domain(), b),
                    (None, None) => morton_key(grid.domain(), b),
                });
            *w = (u64::from(key) << 32) | id as u64;
        }
        crate::sort::heapsort(placed);
        if let Some(t) = &tiling {
            sort_columns_by_face(placed, boxes, t);
        }
        placed.iter_mut().for_each(|w| *w |= !0xffff_ffff); // no id has a slot yet
        free.fill(!0); // free slots, free ids
        let mut order = SweepTracker::new();
        let mut check = TileCheck::new(tiling);
        for slot in 0..n {
            let id = self.ids_map().id_at(slot).unwrap_or(NONE) as usize;
            if let Some(b) = boxes.get(id) {
                if let Ok(range) = grid.cover(b) {
                    self.place(slot as ObjectId, &range);
                    self.write_slot_box(slot, b);
                    order.push(&range, b);
                    check.push(b);
                }
            }
            self.map(slot, id);
        }
        self.ids_map_mut().match_free(n);
        self.finish_placing();
        self.set_sweep_axis(order.sorted_axis());
        self.sweep_exact = order.exactly_sorted(self.known_sweep_axis());
        self.tiling = check.result();
    }

    /// The id map over the capacity's slots, mutably (empty without curve ids).
    fn ids_map_mut(&mut self) -> IdMapMut<'_> {
        let cap = if self.options.curve_ids {
            self.capacity()
        } else {
            0
        };
        let map = self.storage.parts_mut().id_map;
        IdMapMut::new(map.get_mut(..cap).unwrap_or(&mut []))
    }

    /// Removes every object.
    pub fn clear(&mut self) {
        self.clear_masks();
        self.ids_map_mut().clear();
        self.clear_boxes();
        self.free_id_floor = 0;
    }

    /// Empties the live mask, masks and summaries (not the id map).
    fn clear_masks(&mut self) {
        let used = self.mask_count().saturating_mul(self.words_per_mask());
        let summaries = self
            .mask_count()
            .saturating_mul(self.summary_words_per_mask());
        let coarse = self
            .mask_count()
            .saturating_mul(self.coarse_words_per_mask());
        let parts = self.storage.parts_mut();
        parts.live.fill(0);
        parts.masks.iter_mut().take(used).for_each(|w| *w = 0);
        parts
            .summaries
            .iter_mut()
            .take(summaries)
            .for_each(|w| *w = 0);
        parts.coarse.iter_mut().take(coarse).for_each(|w| *w = 0);
        self.len = 0;
        // No slots: sorted along any axis, so inserts in sweep order keep the fast path.
        self.sweep_axis = Some(0);
        self.sweep_exact = true;
        self.tiling = None;
        self.in_domain = true;
    }
}

/// Within each run of equal keys (one tiled column) of the sorted map words `placed`,
/// orders the ids by their boxes' lower face on the sweep axis (ties by id).
fn sort_columns_by_face<const D: usize>(placed: &mut [u64], boxes: &[Aabb<D>], t: &Tiling<D>) {
    let mut rest = placed;
    while let Some(&first) = rest.first() {
        let column = first >> 32;
        let len = rest
            .iter()
            .take_while(|&&w| w >> 32 == column)
            .count()
            .max(1);
        let (run, tail) = rest.split_at_mut(len.min(rest.len()));
        for w in run.iter_mut() {
            let id = low(*w);
            let face = boxes
                .get(id as usize)
                .map_or(u32::MAX, |b| coordinate_key(t.sweep_face(b)));
            *w = (u64::from(face) << 32) | u64::from(id);
        }
        crate::sort::heapsort(run);
        rest = tail;
    }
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
        let below = words.get(..word).unwrap_or(&[]);
        let (k, &w) = below.iter().enumerate().rev().find(|(_, &w)| w != 0)?;
        Some(64 * k + 63 - w.leading_zeros() as usize)
    }
}

/// `words` block `dst` `|=` block `src` (blocks of `w` words, `dst != src`); nothing
/// happens to a block that lies past the end.
fn or_block<K: Kernel>(kernel: K, words: &mut [u64], dst: usize, src: usize, w: usize) {
    let (first, second) = (dst.min(src), dst.max(src));
    let Some((lower, upper)) = words.split_at_mut_checked(second.saturating_mul(w)) else {
        return;
    };
    let low_block = block_mut(lower, first, w);
    let high_block = upper.get_mut(..w).unwrap_or_default();
    if dst < src {
        kernel.or_into(low_block, high_block);
    } else {
        kernel.or_into(high_block, low_block);
    }
}

/// Sets coarse bit `j` of mask `m` to whether summary word `j` of mask `m` is non-zero
/// (`sw` summary and `cw` coarse words per mask; nothing when `cw` is 0).
#[inline(always)]
fn sync_coarse(summaries: &[u64], coarse: &mut [u64], m: usize, j: usize, shape: (usize, usize)) {
    let (sw, cw) = shape;
    if cw == 0 {
        return;
    }
    let nonzero = block(summaries, m, sw).get(j).is_some_and(|&s| s != 0);
    set_bit(block_mut(coarse, m, cw), j, nonzero);
}
