//! Self candidate pairs, the broad-phase question: every pair of objects whose slice
//! ranges overlap on every axis, each pair once.

use core::ops::ControlFlow;

use super::plan::{Count, Visit};
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{BinaryMasks, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Calls `visit(a, b)` with `a < b` for every candidate pair, until `Break`. For each
    /// object `a` this is a region query over `a`'s own slices restricted to slots above
    /// `a`'s, so every pair is found once.
    pub fn for_each_pair(
        &self,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.sweep_axis.is_some() {
            return self.for_each_pair_from_slots(0..self.capacity(), None, &mut visit);
        }
        for a in self.slots() {
            let plan = self.plan(&self.cells_of_live(a as ObjectId));
            let id_a = self.id_at(a);
            let mut visit_b = |b: usize| match self.id_at(b) {
                // Two slots with one id: only a corrupt reopened map does that.
                id_b if id_b == id_a => ControlFlow::Continue(()),
                id_b => visit(id_a.min(id_b), id_a.max(id_b)),
            };
            self.run_plan(&plan, a + 1, &mut Visit(&mut visit_b))?;
        }
        ControlFlow::Continue(())
    }

    /// Number of candidate pairs.
    pub fn count_pairs(&self) -> usize {
        if self.options.curve_ids || self.sweep_axis.is_some() {
            // Through the ids, so a corrupt map counts exactly what `for_each_pair` visits.
            let mut n = 0;
            let _ = self.for_each_pair(|_, _| {
                n += 1;
                ControlFlow::Continue(())
            });
            return n;
        }
        let mut count = Count(0);
        for a in self.slots() {
            let plan = self.plan(&self.cells_of_live(a as ObjectId));
            let _ = self.run_plan(&plan, a + 1, &mut count);
        }
        count.0 as usize
    }
}
