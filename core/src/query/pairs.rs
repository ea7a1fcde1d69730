//! Self candidate pairs, the broad-phase question: every pair of objects whose slice
//! ranges overlap on every axis, each pair once.

use core::ops::ControlFlow;

use super::plan::{Count, Visit};
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{BinaryMasks, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Calls `visit(a, b)` with `a < b` for every candidate pair, until `Break`. For each
    /// object `a` this is a region query over `a`'s own slices restricted to ids above `a`,
    /// so every pair is found once, by its lower id.
    pub fn for_each_pair(
        &self,
        mut visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        for a in self.ids() {
            let plan = self.plan(&self.cells_of_live(a));
            let mut visit_b = |b: usize| visit(a, b as ObjectId);
            self.run_plan(&plan, a as usize + 1, &mut Visit(&mut visit_b))?;
        }
        ControlFlow::Continue(())
    }

    /// Number of candidate pairs.
    pub fn count_pairs(&self) -> usize {
        let mut count = Count(0);
        for a in self.ids() {
            let plan = self.plan(&self.cells_of_live(a));
            let _ = self.run_plan(&plan, a as usize + 1, &mut count);
        }
        count.0 as usize
    }
}
