//! The plain reference: each object's cell range, every question answered by a full scan.

use std::ops::ControlFlow;

use crate::{IdVisitor, PairVisitor, SpatialIndex};
use slicemask::{Aabb, CellRange, Error, Grid, ObjectId};

use super::Objects;

/// The oracle that BM, SS and RM are checked against: no structure at all, one scan per
/// question, the same ids, errors and boundary rule.
#[derive(Clone, Debug)]
pub struct BruteForce<const D: usize> {
    grid: Grid<D>,
    objects: Objects<CellRange<D>>,
}

impl<const D: usize> BruteForce<D> {
    /// An empty reference over `grid`.
    pub fn new(grid: Grid<D>) -> Self {
        Self {
            grid,
            objects: Objects::default(),
        }
    }

    fn visit_where(
        &self,
        mut keep: impl FnMut(&CellRange<D>) -> bool,
        visit: &mut IdVisitor<'_>,
    ) -> ControlFlow<()> {
        for (id, range) in self.objects.live() {
            if keep(&range) {
                visit(id)?;
            }
        }
        ControlFlow::Continue(())
    }
}

impl<const D: usize> SpatialIndex<D> for BruteForce<D> {
    grid_and_objects!("brute force");
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        Ok(self.objects.insert(self.grid.cover(b)?))
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        self.objects.remove(id).map(drop)
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let range = self.grid.cover(b)?;
        self.objects.replace(id, range).map(drop)
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        let ranges = super::cover_all(&self.grid, boxes)?;
        self.objects.rebuild(ranges);
        Ok(())
    }
    fn clear(&mut self) {
        self.objects.clear();
    }
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        self.grid.check_cell(cell)?;
        Ok(self.visit_where(|r| r.contains(cell), visit))
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        let q = self.grid.cover(query)?;
        Ok(self.visit_where(|r| r.overlaps(&q), visit))
    }
    fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error> {
        self.objects.get(id)
    }
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()> {
        let live: Vec<_> = self.objects.live().collect();
        for (i, &(a, ra)) in live.iter().enumerate() {
            for &(b, rb) in &live[i + 1..] {
                if ra.overlaps(&rb) {
                    visit(a, b)?;
                }
            }
        }
        ControlFlow::Continue(())
    }
    fn memory_bytes(&self) -> usize {
        self.objects.heap_bytes()
    }
}
