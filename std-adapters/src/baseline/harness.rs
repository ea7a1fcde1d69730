//! [`SpatialIndex`]: the test and benchmark harness, the operations BM, SS, RM and the
//! brute-force oracle share, so tests, the fuzzer and the benchmarks can swap one for
//! another. Answers are visited through `dyn` closures to keep the trait object-safe. It
//! lives here, beside the baselines, because the no_std core has no use for it.

use std::ops::ControlFlow;

use slicemask::{Aabb, BinaryMasks, CellRange, Error, Grid, Kernel, ObjectId, StorageMut};

/// A visitor of object ids.
pub type IdVisitor<'a> = dyn FnMut(ObjectId) -> ControlFlow<()> + 'a;
/// A visitor of candidate pairs `(a, b)`, `a < b`.
pub type PairVisitor<'a> = dyn FnMut(ObjectId, ObjectId) -> ControlFlow<()> + 'a;

/// Build, update and query, with the same ids, errors and boundary rule for every method.
///
/// Ids: an insert takes the lowest free id; `build` numbers boxes `0..n`. Every call that
/// fails leaves the index as it was.
pub trait SpatialIndex<const D: usize> {
    /// Short name of the method: `"BM"`, `"SS"`, `"RM"`.
    fn method(&self) -> &'static str;
    /// The grid.
    fn grid(&self) -> &Grid<D>;
    /// Live objects.
    fn len(&self) -> usize;
    /// Whether there are no live objects.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Adds an object.
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error>;
    /// Removes an object.
    fn remove(&mut self, id: ObjectId) -> Result<(), Error>;
    /// Moves an object to a new box.
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error>;
    /// Replaces the contents, box `i` getting id `i`.
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error>;
    /// Removes everything.
    fn clear(&mut self);
    /// Visits the candidates of a cell (Q2).
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error>;
    /// Visits the candidates of a box, at slice granularity.
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error>;
    /// The cells an object touches (Q1).
    fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error>;
    /// Visits every candidate pair once.
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()>;
    /// Bytes the structure holds, measured on its own buffers.
    fn memory_bytes(&self) -> usize;
}

impl<const D: usize, S: StorageMut, K: Kernel> SpatialIndex<D> for BinaryMasks<D, S, K> {
    fn method(&self) -> &'static str {
        "BM"
    }
    fn grid(&self) -> &Grid<D> {
        BinaryMasks::grid(self)
    }
    fn len(&self) -> usize {
        BinaryMasks::len(self)
    }
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        BinaryMasks::insert(self, b)
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        BinaryMasks::remove(self, id)
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        BinaryMasks::move_to(self, id, b)
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        BinaryMasks::build(self, boxes)
    }
    fn clear(&mut self) {
        BinaryMasks::clear(self)
    }
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        Ok(self.cell(cell)?.for_each(visit))
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        Ok(self.overlapping(query)?.for_each(visit))
    }
    fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error> {
        BinaryMasks::cells_of(self, id)
    }
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()> {
        self.pairs().for_each(visit)
    }
    fn memory_bytes(&self) -> usize {
        (self.mask_words().len() + self.live_mask().len() + self.summary_words().len()) * 8
    }
}
