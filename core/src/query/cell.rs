//! Candidates of one cell: the AND of its slice masks (the paper's Q2).

use core::ops::ControlFlow;

use super::plan::{Any, CopyInto, Count, Plan, Visit};
use crate::index::{ObjectId, MAX_DIMS};
use crate::kernel::Kernel;
use crate::{BinaryMasks, CellRange, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    fn cell_plan(&self, cell: [u32; D]) -> Result<Plan, Error> {
        self.grid.check_cell(cell)?;
        Ok(self.plan(&CellRange { lo: cell, hi: cell }))
    }

    /// Calls `visit` with every candidate of `cell`, in increasing id order, until it
    /// returns `Break`.
    pub fn for_each_in_cell(
        &self,
        cell: [u32; D],
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        let plan = self.cell_plan(cell)?;
        let mut visit = |slot: usize| visit(self.id_at(slot));
        Ok(self.run_plan(&plan, 0, &mut Visit(&mut visit)))
    }

    /// Number of candidates of `cell`.
    pub fn count_in_cell(&self, cell: [u32; D]) -> Result<usize, Error> {
        let plan = self.cell_plan(cell)?;
        let mut count = Count(0);
        let _ = self.run_plan(&plan, 0, &mut count);
        Ok(count.0 as usize)
    }

    /// Whether `cell` has any candidate; stops at the first non-zero word.
    pub fn any_in_cell(&self, cell: [u32; D]) -> Result<bool, Error> {
        let plan = self.cell_plan(cell)?;
        Ok(self.run_plan(&plan, 0, &mut Any).is_break())
    }

    /// Writes the candidate mask of `cell` (`W` words) to `dst`: bit `i`
    /// is slot `i`, which is object `i` unless curve ids are on (then see
    /// [`BinaryMasks::id_of_slot`]).
    pub fn cell_mask_into(&self, cell: [u32; D], dst: &mut [u64]) -> Result<(), Error> {
        let plan = self.cell_plan(cell)?;
        self.check_out_len(dst)?;
        dst.fill(0);
        let _ = self.run_plan(&plan, 0, &mut CopyInto(dst));
        Ok(())
    }

    /// The candidates of `cell` as an iterator (word at a time, scalar).
    pub fn cell_candidates(&self, cell: [u32; D]) -> Result<CellCandidates<'_>, Error> {
        self.grid.check_cell(cell)?;
        let mut masks = heapless::Vec::new();
        for axis in 0..D {
            for m in self.slice_factors(axis, cell[axis]) {
                let _ = masks.push(m);
            }
        }
        let ids = if self.options.curve_ids {
            self.id_map()
        } else {
            &[]
        };
        Ok(CellCandidates {
            masks,
            ids,
            next_word: 0,
            word: 0,
            base: 0,
        })
    }
}

/// Iterator over the candidates of one cell, in increasing id order.
#[derive(Clone, Debug)]
pub struct CellCandidates<'a> {
    masks: heapless::Vec<&'a [u64], { 2 * MAX_DIMS }>,
    /// The id map, or empty when slots are ids.
    ids: &'a [u64],
    next_word: usize,
    word: u64,
    base: usize,
}

impl Iterator for CellCandidates<'_> {
    type Item = ObjectId;

    fn next(&mut self) -> Option<ObjectId> {
        let len = self.masks.first().map_or(0, |m| m.len());
        while self.word == 0 {
            if self.next_word >= len {
                return None;
            }
            let i = self.next_word;
            self.word = crate::kernel::and_word(&self.masks, i);
            self.base = 64 * i;
            self.next_word += 1;
        }
        let bit = self.word.trailing_zeros() as usize;
        self.word &= self.word - 1;
        let slot = self.base + bit;
        Some(
            self.ids
                .get(slot)
                .map_or(slot as ObjectId, |&w| w as ObjectId),
        )
    }
}
