//! Candidates of one cell: the AND of its `D` slice masks (the paper's Q2).

use core::ops::ControlFlow;

use crate::index::ObjectId;
use crate::kernel::{visit_word, Kernel};
use crate::{BinaryMasks, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The `D` slice masks whose AND is the cell's candidate set.
    #[inline]
    fn cell_masks(&self, cell: [u32; D]) -> Result<[&[u64]; D], Error> {
        self.grid.check_cell(cell)?;
        Ok(core::array::from_fn(|axis| self.mask(axis, cell[axis])))
    }

    /// Calls `visit` with every candidate of `cell`, in increasing id order, until it
    /// returns `Break`.
    pub fn for_each_in_cell(
        &self,
        cell: [u32; D],
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        let masks = self.cell_masks(cell)?;
        let mut visit = |i: usize| visit(i as ObjectId);
        if self.words_per_mask() == 1 {
            // One word: no dispatch, no loop.
            return Ok(visit_word(one_word_and(&masks), 0, &mut visit));
        }
        Ok(self.kernel.and_many_for_each(&masks, 0, &mut visit))
    }

    /// Number of candidates of `cell`.
    pub fn count_in_cell(&self, cell: [u32; D]) -> Result<usize, Error> {
        let masks = self.cell_masks(cell)?;
        if self.words_per_mask() == 1 {
            return Ok(one_word_and(&masks).count_ones() as usize);
        }
        Ok(self.kernel.and_many_count(&masks) as usize)
    }

    /// Whether `cell` has any candidate; stops at the first non-zero word.
    pub fn any_in_cell(&self, cell: [u32; D]) -> Result<bool, Error> {
        let masks = self.cell_masks(cell)?;
        if self.words_per_mask() == 1 {
            return Ok(one_word_and(&masks) != 0);
        }
        Ok(self.kernel.and_many_any(&masks))
    }

    /// Writes the candidate mask of `cell` (`W` words, bit `i` = object `i`) to `dst`.
    pub fn cell_mask_into(&self, cell: [u32; D], dst: &mut [u64]) -> Result<(), Error> {
        let masks = self.cell_masks(cell)?;
        self.check_out_len(dst)?;
        self.kernel.and_many_into(dst, &masks);
        Ok(())
    }

    /// The candidates of `cell` as an iterator (word at a time, scalar).
    pub fn cell_candidates(&self, cell: [u32; D]) -> Result<CellCandidates<'_, D>, Error> {
        let masks = self.cell_masks(cell)?;
        Ok(CellCandidates {
            masks,
            next_word: 0,
            word: 0,
            base: 0,
        })
    }
}

#[inline(always)]
fn one_word_and<const D: usize>(masks: &[&[u64]; D]) -> u64 {
    masks.iter().fold(!0u64, |acc, m| acc & m[0])
}

/// Iterator over the candidates of one cell, in increasing id order.
#[derive(Clone, Debug)]
pub struct CellCandidates<'a, const D: usize> {
    masks: [&'a [u64]; D],
    next_word: usize,
    word: u64,
    base: usize,
}

impl<const D: usize> Iterator for CellCandidates<'_, D> {
    type Item = ObjectId;

    fn next(&mut self) -> Option<ObjectId> {
        let len = self.masks.first().map_or(0, |m| m.len());
        while self.word == 0 {
            if self.next_word >= len {
                return None;
            }
            let i = self.next_word;
            self.word = self.masks.iter().fold(!0u64, |acc, m| acc & m[i]);
            self.base = 64 * i;
            self.next_word += 1;
        }
        let bit = self.word.trailing_zeros() as usize;
        self.word &= self.word - 1;
        Some((self.base + bit) as ObjectId)
    }
}
