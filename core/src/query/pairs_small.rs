//! Self pairs of a small index (`W <= 4`), bit-parallel over up to 64 objects at a time:
//! for each group of objects and each slot word of partners at or above them, one pass up
//! and one down the slices of every axis finds every object's partner word on that axis
//! at once (see `chunk_partners`), the AND over the axes is the candidate word of each
//! object (what a box query over its own slices gives, masked to the slots above it), and
//! with boxes the exact test narrows it before a single pair is visited: with the index's
//! stored boxes a word at a time, from the `f32` faces beside the masks. No object's
//! slices are read back one by one, no box is re-covered, and no sweep order, scratch or
//! plan is needed.
//!
//! [`Pairs`](super::Pairs) and [`ExactPairs`](super::ExactPairs) take this path whenever
//! `W <= 4`; larger indexes use the sweep or the region queries of
//! [`broad_phase`](super::broad_phase).

use core::ops::ControlFlow;

use super::boxes::StoredBoxes;
use super::candidates::{BoxSource, SMALL_WORDS};
use crate::index::{mask_word, ObjectId};
use crate::kernel::Kernel;
use crate::layout::Layout;
use crate::{BinaryMasks, Storage};

/// Which objects of a slot word one pass of `chunk_partners` serves, and where their
/// partner words go: object `j` (bits `first..first + len` of the word) writes word `k` of
/// its `span` partner words at `out[(j - first) · span + k]`. Several partner words per
/// object are kept so that pairs come in increasing order (`a`, then `b`) from a buffer of
/// 64 words: a whole slot word of objects with one partner word each, or fewer objects
/// with up to four.
#[derive(Clone, Copy)]
struct Group {
    first: usize,
    len: usize,
    span: usize,
    k: usize,
}

impl Group {
    /// The bits of the group's objects in their slot word.
    fn bits(&self) -> u64 {
        let ones = (!0u64).checked_shr(64u32.saturating_sub(self.len as u32));
        ones.unwrap_or(0) << (self.first & 63)
    }

    /// Where object `j`'s partner word goes.
    #[inline(always)]
    fn at(&self, j: usize) -> usize {
        j.wrapping_sub(self.first)
            .wrapping_mul(self.span)
            .wrapping_add(self.k)
    }
}

/// ANDs `value` into the partner word of every object (set bit) of `objects`.
#[inline(always)]
fn and_into(out: &mut [u64; 64], group: Group, mut objects: u64, value: u64) {
    objects &= group.bits();
    if group.span == 1 && group.first == 0 && group.k == 0 {
        // One partner word an object (`W = 1`): object `j`'s is `out[j]`, with no
        // arithmetic or bounds check (a third of the pass at p = 64).
        while objects != 0 {
            let j = objects.trailing_zeros() as usize;
            objects &= objects - 1;
            out[j & 63] &= value;
        }
        return;
    }
    while objects != 0 {
        let j = objects.trailing_zeros() as usize;
        objects &= objects - 1;
        if let Some(x) = out.get_mut(group.at(j)) {
            *x &= value;
        }
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The candidate partners of the objects of `group` in slot word `chunk` among the
    /// slots of slot word `word` (`word >= chunk`), written where `group` says: only live
    /// slots above the object, 0 for a dead slot. Two objects are candidates iff their slice
    /// runs meet on every axis: `b.lo <= a.hi` and `b.hi >= a.lo`. Going up an axis, the
    /// slots that start at or below `s` are ANDed into the objects whose run ends at `s`;
    /// going down, those that end at or above `s` into the objects that start there. Each
    /// object's run has one end and one start, so an axis costs `2·M` word reads plus two
    /// ANDs per object, for the whole group at once.
    fn chunk_partners(&self, chunk: usize, word: usize, group: Group, out: &mut [u64; 64]) {
        let w = self.words_per_mask();
        let live = self.live_mask();
        let (live_chunk, live_word) = (
            live.get(chunk).copied().unwrap_or(0),
            live.get(word).copied().unwrap_or(0),
        );
        if group.span == 1 && group.first == 0 && group.k == 0 && group.len == 64 {
            // One partner word an object (`W = 1`): indexes and shifts the compiler sees in
            // range (a tenth of the pass at p = 64 in the general loop below).
            for (j, x) in out.iter_mut().enumerate() {
                let above = if word == chunk { !1u64 << j } else { !0 };
                let is_live = 0u64.wrapping_sub(live_chunk >> j & 1);
                *x = is_live & live_word & above;
            }
        } else {
            self.start_partners(chunk, word, group, (live_chunk, live_word), out);
        }
        let masks = self.storage.parts().masks;
        let read = |mask: usize, i: usize| mask_word(masks, w, mask, i);
        for axis in 0..D {
            let m = self.grid.slices_on(axis);
            let low = |s: u32, i: usize| read(self.low_mask_index(axis, s), i);
            match self.options.layout {
                Layout::Slices => {
                    let mut reach = 0u64;
                    let mut here = low(0, chunk);
                    for s in 0..m {
                        let next = if s + 1 < m { low(s + 1, chunk) } else { 0 };
                        reach |= low(s, word);
                        and_into(out, group, here & !next, reach);
                        here = next;
                    }
                    let mut reach = 0u64;
                    let mut here = low(m.saturating_sub(1), chunk);
                    for s in (0..m).rev() {
                        let prev = if s > 0 { low(s - 1, chunk) } else { 0 };
                        reach |= low(s, word);
                        and_into(out, group, here & !prev, reach);
                        here = prev;
                    }
                }
                Layout::PrefixSuffix => {
                    // L[s]: the slots with `lo <= s`; H[s]: those with `hi >= s`.
                    let high = |s: u32, i: usize| read(self.high_mask_index(axis, s), i);
                    for s in 0..m {
                        let next_high = if s + 1 < m { high(s + 1, chunk) } else { 0 };
                        let prev_low = if s > 0 { low(s - 1, chunk) } else { 0 };
                        and_into(out, group, high(s, chunk) & !next_high, low(s, word));
                        and_into(out, group, low(s, chunk) & !prev_low, high(s, word));
                    }
                }
            }
        }
    }

    /// `chunk_partners`' starting words for any group: every live slot of slot word `word`
    /// above the object (all of them past its own word), 0 for a dead object.
    fn start_partners(
        &self,
        chunk: usize,
        word: usize,
        group: Group,
        (live_chunk, live_word): (u64, u64),
        out: &mut [u64; 64],
    ) {
        for j in group.first..group.first + group.len {
            let above = if word == chunk {
                (!1u64).checked_shl(j as u32).unwrap_or(0)
            } else {
                !0
            };
            let is_live = 0u64.wrapping_sub(live_chunk.checked_shr(j as u32).unwrap_or(0) & 1);
            if let Some(x) = out.get_mut(group.at(j)) {
                *x = is_live & live_word & above;
            }
        }
    }

    /// `partners` (slot word `word`) of slot `a`, narrowed to the slots whose box overlaps
    /// `a`'s when `boxes` is given; `None` when `boxes` has no box for `a` (it pairs with
    /// nothing).
    #[inline(always)]
    fn exact_partners<B: BoxSource<D>>(
        &self,
        a: usize,
        word: usize,
        partners: u64,
        boxes: Option<&B>,
        stored: Option<&StoredBoxes<'_, D>>,
    ) -> Option<u64> {
        let Some(source) = boxes else {
            return Some(partners);
        };
        if let Some(stored) = stored {
            // The index's own boxes: read by slot, no id lookup.
            return Some(stored.filter_word_in_lanes(partners, word, &stored.slot_box(a)?));
        }
        let own = source.get(self.id_at(a))?;
        // A caller's slice: each candidate tested in two vector compares (without vectors
        // the loop below is the same test).
        #[cfg(any(
            target_feature = "sse2",
            target_feature = "simd128",
            all(target_arch = "aarch64", target_feature = "neon")
        ))]
        if let Some(by_id) = source.by_id() {
            let mut out = partners;
            let mut bits = partners;
            while bits != 0 {
                let b = bits.trailing_zeros();
                bits &= bits - 1;
                let id = self.id_at(64 * word + b as usize) as usize;
                if !by_id.get(id).is_some_and(|b| b.intersects_in_lanes(&own)) {
                    out &= !(1u64 << b);
                }
            }
            return Some(out);
        }
        let mut out = partners;
        let mut bits = partners;
        while bits != 0 {
            let b = bits.trailing_zeros();
            bits &= bits - 1;
            if !source.overlaps(self.id_at(64 * word + b as usize), &own) {
                out &= !(1u64 << b);
            }
        }
        Some(out)
    }

    /// Calls `visit(a, word, partners)` for every live slot `a` with a non-zero word of
    /// partners in slot word `word` (exact-tested when `boxes` is given), in increasing
    /// order of `a` and then `word`, until `Break`.
    #[inline(always)]
    fn visit_partner_words<R, B: BoxSource<D>>(
        &self,
        boxes: Option<&B>,
        mut visit: impl FnMut(usize, usize, u64) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        let stored = boxes.and_then(|source| source.stored());
        let w = self.words_per_mask().min(SMALL_WORDS);
        let live = self.live_mask();
        let mut partners = [0u64; 64];
        for chunk in 0..w {
            // `span` partner words per object, `len` objects per group: `len · span <= 64`.
            let span = w - chunk;
            let len = 64 >> span.next_power_of_two().trailing_zeros();
            for first in (0..64).step_by(len.max(1)) {
                let group = Group {
                    first,
                    len,
                    span,
                    k: 0,
                };
                if live.get(chunk).copied().unwrap_or(0) & group.bits() == 0 {
                    continue;
                }
                for k in 0..span {
                    self.chunk_partners(chunk, chunk + k, Group { k, ..group }, &mut partners);
                }
                for j in first..first + len {
                    let a = 64 * chunk + j;
                    for k in 0..span {
                        let at = Group { k, ..group }.at(j);
                        let found = partners.get(at).copied().unwrap_or(0);
                        if found == 0 {
                            continue;
                        }
                        let word = chunk + k;
                        match self.exact_partners(a, word, found, boxes, stored.as_ref()) {
                            Some(0) | None => {}
                            Some(exact) => visit(a, word, exact)?,
                        }
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// Every pair `(a, b)`, `a < b` as ids, of a small index: candidate pairs without
    /// `boxes`, overlapping ones with. `None` when the index is not small.
    pub(crate) fn small_pairs<R, B: BoxSource<D>>(
        &self,
        boxes: Option<&B>,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> Option<ControlFlow<R>> {
        if !self.is_small() {
            return None;
        }
        Some(self.visit_partner_words(boxes, |a, word, partners| {
            let id_a = self.id_at(a);
            let mut bits = partners;
            while bits != 0 {
                let id_b = self.id_at(64 * word + bits.trailing_zeros() as usize);
                bits &= bits - 1;
                // Two slots with one id: only a corrupt reopened map does that.
                if id_b != id_a {
                    visit(id_a.min(id_b), id_a.max(id_b))?;
                }
            }
            ControlFlow::Continue(())
        }))
    }

    /// The number of pairs [`Self::small_pairs`] visits, by popcount (through the ids
    /// with curve ids, so a corrupt map counts what is visited). `None` when not small.
    pub(crate) fn small_pair_count<B: BoxSource<D>>(&self, boxes: Option<&B>) -> Option<usize> {
        if !self.is_small() {
            return None;
        }
        let mut n = 0usize;
        if self.options.curve_ids {
            let _ = self.small_pairs(boxes, &mut |_, _| -> ControlFlow<()> {
                n += 1;
                ControlFlow::Continue(())
            });
            return Some(n);
        }
        let _ = self.visit_partner_words(boxes, |_, _, partners| -> ControlFlow<()> {
            n += partners.count_ones() as usize;
            ControlFlow::Continue(())
        });
        Some(n)
    }
}
