//! Candidates of a box, at slice granularity: on each axis the objects covering one of the
//! slices the box covers, ANDed over the axes. Also the exact filter (the paper's
//! `DET_TEST`).

use core::ops::ControlFlow;

use super::plan::{Any, CopyInto, Count, Visit};
use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Calls `visit` with every candidate of box `query` (every object whose slices meet
    /// the query's slices on every axis), in increasing id order, until `Break`.
    pub fn for_each_in_box(
        &self,
        query: &Aabb<D>,
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        let plan = self.plan(&self.grid.cover(query)?);
        let mut visit = |slot: usize| visit(self.id_at(slot));
        Ok(self.run_plan(&plan, 0, &mut Visit(&mut visit)))
    }

    /// Number of candidates of box `query`.
    pub fn count_in_box(&self, query: &Aabb<D>) -> Result<usize, Error> {
        let plan = self.plan(&self.grid.cover(query)?);
        let mut count = Count(0);
        let _ = self.run_plan(&plan, 0, &mut count);
        Ok(count.0 as usize)
    }

    /// Whether box `query` has any candidate; stops at the first non-zero word.
    pub fn any_in_box(&self, query: &Aabb<D>) -> Result<bool, Error> {
        let plan = self.plan(&self.grid.cover(query)?);
        Ok(self.run_plan(&plan, 0, &mut Any).is_break())
    }

    /// Writes the candidate mask of box `query` (`W` words) to `dst`: bit `i`
    /// is slot `i`, which is object `i` unless curve ids are on (then see
    /// [`BinaryMasks::id_of_slot`]).
    pub fn box_mask_into(&self, query: &Aabb<D>, dst: &mut [u64]) -> Result<(), Error> {
        let plan = self.plan(&self.grid.cover(query)?);
        self.check_out_len(dst)?;
        dst.fill(0);
        let _ = self.run_plan(&plan, 0, &mut CopyInto(dst));
        Ok(())
    }

    pub(crate) fn check_out_len(&self, dst: &[u64]) -> Result<(), Error> {
        if dst.len() == self.words_per_mask() {
            Ok(())
        } else {
            Err(Error::BufferSize {
                expected: self.words_per_mask(),
                got: dst.len(),
            })
        }
    }

    /// The exact answer when the caller holds the boxes (`boxes[id]` is object `id`'s box):
    /// the candidates of `query` whose box really overlaps it. Ids past `boxes` are skipped.
    pub fn for_each_overlapping(
        &self,
        query: &Aabb<D>,
        boxes: &[Aabb<D>],
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        self.for_each_in_box(query, |id| match boxes.get(id as usize) {
            Some(b) if b.intersects(query) => visit(id),
            _ => ControlFlow::Continue(()),
        })
    }
}
