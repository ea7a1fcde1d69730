//! The plain reference: each object's cell range, every question answered by a full scan.

use std::ops::ControlFlow;

use crate::{IdVisitor, PairVisitor, SpatialIndex};
use slicemask::{Aabb, CellRange, Error, Grid, ObjectId};

use super::IdAllocator;

/// The oracle that BM, SS and RM are checked against: no structure at all, one scan per
/// question, the same ids, errors and boundary rule.
#[derive(Clone, Debug)]
pub struct BruteForce<const D: usize> {
    grid: Grid<D>,
    ranges: Vec<Option<CellRange<D>>>,
    ids: IdAllocator,
    len: usize,
}

impl<const D: usize> BruteForce<D> {
    /// An empty reference over `grid`.
    pub fn new(grid: Grid<D>) -> Self {
        Self {
            grid,
            ranges: Vec::new(),
            ids: IdAllocator::default(),
            len: 0,
        }
    }

    fn live(&self) -> impl Iterator<Item = (ObjectId, &CellRange<D>)> {
        self.ranges
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.as_ref().map(|r| (i as ObjectId, r)))
    }

    fn visit_where(
        &self,
        mut keep: impl FnMut(&CellRange<D>) -> bool,
        visit: &mut IdVisitor<'_>,
    ) -> ControlFlow<()> {
        for (id, range) in self.live() {
            if keep(range) {
                visit(id)?;
            }
        }
        ControlFlow::Continue(())
    }
}

impl<const D: usize> SpatialIndex<D> for BruteForce<D> {
    fn method(&self) -> &'static str {
        "brute force"
    }
    fn grid(&self) -> &Grid<D> {
        &self.grid
    }
    fn len(&self) -> usize {
        self.len
    }
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let range = self.grid.cover(b)?;
        let id = self.ids.next();
        if self.ranges.len() <= id as usize {
            self.ranges.resize(id as usize + 1, None);
        }
        self.ranges[id as usize] = Some(range);
        self.len += 1;
        Ok(id)
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        match self.ranges.get_mut(id as usize) {
            Some(slot @ Some(_)) => {
                *slot = None;
                self.ids.release(id);
                self.len -= 1;
                Ok(())
            }
            _ => Err(Error::UnknownId { id }),
        }
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let range = self.grid.cover(b)?;
        match self.ranges.get_mut(id as usize) {
            Some(Some(slot)) => {
                *slot = range;
                Ok(())
            }
            _ => Err(Error::UnknownId { id }),
        }
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        let ranges = super::cover_all(&self.grid, boxes)?;
        self.ranges = ranges.into_iter().map(Some).collect();
        self.ids.reset(boxes.len() as u32);
        self.len = boxes.len();
        Ok(())
    }
    fn clear(&mut self) {
        self.ranges.clear();
        self.ids.reset(0);
        self.len = 0;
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
        self.ranges
            .get(id as usize)
            .copied()
            .flatten()
            .ok_or(Error::UnknownId { id })
    }
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()> {
        let live: Vec<_> = self.live().collect();
        for (i, &(a, ra)) in live.iter().enumerate() {
            for &(b, rb) in &live[i + 1..] {
                if ra.overlaps(rb) {
                    visit(a, b)?;
                }
            }
        }
        ControlFlow::Continue(())
    }
    fn memory_bytes(&self) -> usize {
        self.ranges.capacity() * size_of::<Option<CellRange<D>>>() + self.ids.heap_bytes()
    }
}
