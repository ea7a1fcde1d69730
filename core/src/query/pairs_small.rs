//! Self pairs of a small index (`W <= 4`), bit-parallel: for each live object `a`, the
//! candidate words of its own slice ranges (the same words a box query over them gives),
//! masked to the slots above `a` so every pair is found once, and, with boxes, narrowed by
//! the exact test before a single pair is visited: with the index's stored boxes a word at
//! a time, from the `f32` lanes beside the masks. No sweep order, scratch or plan is needed:
//! at this size one object's candidates are at most four words.
//!
//! [`Pairs`](super::Pairs) and [`ExactPairs`](super::ExactPairs) take this path whenever
//! `W <= 4`; larger indexes use the sweep or the region queries of
//! [`broad_phase`](super::broad_phase).

use core::ops::ControlFlow;

use super::candidates::{BoxSource, SmallWords, SMALL_WORDS};
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, CellRange, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Whether self pairs take the bit-parallel small path.
    #[inline(always)]
    pub(crate) fn small_pairs_apply(&self) -> bool {
        self.words_per_mask() <= SMALL_WORDS
    }

    /// The partners of live slot `a` above it: the candidate words of its slices (from
    /// its box when `boxes` has one, which measured faster than reading them back from the
    /// masks, else from the masks), masked to slots `> a`,
    /// then exact-tested against `a`'s box when `boxes` is given. `None`: `boxes` has no
    /// box for `a` (it pairs with nothing), or the index is not small.
    #[inline(always)]
    fn small_partners<B: BoxSource<D>>(&self, a: usize, boxes: Option<&B>) -> Option<SmallWords> {
        let stored = boxes.and_then(|source| source.stored());
        let own: Option<Aabb<D>> = match (boxes, &stored) {
            // The index's own boxes: read by slot, no id lookup.
            (_, Some(stored)) => Some(stored.slot_box(a)?),
            (Some(source), None) => Some(source.get(self.id_at(a))?),
            (None, None) => None,
        };
        let range: CellRange<D> = match own.map(|b| self.grid.cover(&b)) {
            Some(Ok(range)) => range,
            Some(Err(_)) => return None,
            None => self.cells_of_live(a as ObjectId),
        };
        let mut words = self.small_words(&range)?;
        let (word, bit) = (a / 64, a % 64);
        for (i, w) in words.words.iter_mut().enumerate() {
            if i < word {
                *w = 0;
            } else if i == word {
                *w &= !1u64 << bit;
            }
        }
        let (Some(source), Some(own)) = (boxes, own) else {
            return Some(words);
        };
        match stored {
            Some(stored) => {
                for (i, w) in words.words.iter_mut().enumerate().take(words.len) {
                    *w = stored.filter_word(*w, i, &own);
                }
            }
            None => {
                for (i, w) in words.words.iter_mut().enumerate().take(words.len) {
                    let mut bits = *w;
                    while bits != 0 {
                        let b = bits.trailing_zeros();
                        if !source.overlaps(self.id_at(64 * i + b as usize), &own) {
                            *w &= !(1u64 << b);
                        }
                        bits &= bits - 1;
                    }
                }
            }
        }
        Some(words)
    }

    /// Every pair `(a, b)`, `a < b` as ids, of a small index: candidate pairs without
    /// `boxes`, overlapping ones with. `None` when the index is not small.
    pub(crate) fn small_pairs<R, B: BoxSource<D>>(
        &self,
        boxes: Option<&B>,
        visit: &mut impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> Option<ControlFlow<R>> {
        if !self.small_pairs_apply() {
            return None;
        }
        for a in self.slots() {
            let Some(partners) = self.small_partners(a, boxes) else {
                continue;
            };
            let id_a = self.id_at(a);
            for (i, &w) in partners.words().iter().enumerate() {
                let mut bits = w;
                while bits != 0 {
                    let id_b = self.id_at(64 * i + bits.trailing_zeros() as usize);
                    bits &= bits - 1;
                    // Two slots with one id: only a corrupt reopened map does that.
                    if id_b == id_a {
                        continue;
                    }
                    if let ControlFlow::Break(r) = visit(id_a.min(id_b), id_a.max(id_b)) {
                        return Some(ControlFlow::Break(r));
                    }
                }
            }
        }
        Some(ControlFlow::Continue(()))
    }

    /// The number of pairs [`Self::small_pairs`] visits, by popcount (through the ids
    /// with curve ids, so a corrupt map counts what is visited). `None` when not small.
    pub(crate) fn small_pair_count<B: BoxSource<D>>(&self, boxes: Option<&B>) -> Option<usize> {
        if !self.small_pairs_apply() {
            return None;
        }
        if self.options.curve_ids {
            let mut n = 0usize;
            let _ = self.small_pairs(boxes, &mut |_, _| -> ControlFlow<()> {
                n += 1;
                ControlFlow::Continue(())
            });
            return Some(n);
        }
        Some(
            self.slots()
                .filter_map(|a| self.small_partners(a, boxes))
                .map(|words| words.count())
                .sum(),
        )
    }
}
