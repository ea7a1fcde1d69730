//! SS: a uniform grid with a list of object ids per cell.

use std::ops::ControlFlow;

use crate::{IdVisitor, PairVisitor, SpatialIndex};
use slicemask::{Aabb, CellRange, Error, Grid, ObjectId};

use super::Objects;

/// Standard space subdivision: `M^k` cells, each with the ids of the objects touching it.
///
/// It also keeps each object's cell range (for removal, moves, Q1 and to report a box
/// query's candidate once, from the first cell it shares with the query).
#[derive(Clone, Debug)]
pub struct UniformGrid<const D: usize> {
    grid: Grid<D>,
    cells: Vec<Vec<ObjectId>>,
    objects: Objects<CellRange<D>>,
}

impl<const D: usize> UniformGrid<D> {
    /// An empty grid. Fails if the grid has more cells than memory can address
    /// ([`Error::TooManyCells`]) or hold ([`Error::AllocationFailed`]).
    pub fn new(grid: Grid<D>) -> Result<Self, Error> {
        let cells = super::addressable_cells(&grid)?;
        Ok(Self {
            grid,
            cells: crate::growable::try_filled(cells, Vec::new())?,
            objects: Objects::default(),
        })
    }

    /// The ids in one cell, in no particular order.
    pub fn cell(&self, cell: [u32; D]) -> Result<&[ObjectId], Error> {
        self.grid.check_cell(cell)?;
        Ok(&self.cells[self.grid.cell_index(cell) as usize])
    }

    fn place(&mut self, id: ObjectId, range: &CellRange<D>) {
        for cell in range.cells() {
            self.cells[self.grid.cell_index(cell) as usize].push(id);
        }
    }

    fn unplace(&mut self, id: ObjectId, range: &CellRange<D>) {
        for cell in range.cells() {
            let list = &mut self.cells[self.grid.cell_index(cell) as usize];
            if let Some(at) = list.iter().position(|&x| x == id) {
                list.swap_remove(at);
            }
        }
    }
}

/// The first cell (lowest on every axis) the two ranges share, if any.
fn first_common<const D: usize>(a: &CellRange<D>, b: &CellRange<D>) -> Option<[u32; D]> {
    a.overlaps(b)
        .then(|| core::array::from_fn(|axis| a.lo[axis].max(b.lo[axis])))
}

impl<const D: usize> SpatialIndex<D> for UniformGrid<D> {
    grid_and_objects!("SS");
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let range = self.grid.cover(b)?;
        let id = self.objects.insert(range);
        self.place(id, &range);
        Ok(id)
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        let range = self.objects.remove(id)?;
        self.unplace(id, &range);
        Ok(())
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let new = self.grid.cover(b)?;
        let old = self.objects.replace(id, new)?;
        // Only the cells the object leaves or enters change.
        for cell in old.cells().filter(|c| !new.contains(*c)) {
            let list = &mut self.cells[self.grid.cell_index(cell) as usize];
            if let Some(at) = list.iter().position(|&x| x == id) {
                list.swap_remove(at);
            }
        }
        for cell in new.cells().filter(|c| !old.contains(*c)) {
            self.cells[self.grid.cell_index(cell) as usize].push(id);
        }
        Ok(())
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        let ranges = super::cover_all(&self.grid, boxes)?;
        self.cells.iter_mut().for_each(Vec::clear);
        for (id, range) in ranges.iter().enumerate() {
            self.place(id as ObjectId, range);
        }
        self.objects.rebuild(ranges);
        Ok(())
    }
    fn clear(&mut self) {
        self.cells.iter_mut().for_each(Vec::clear);
        self.objects.clear();
    }
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        Ok(self.cell(cell)?.iter().try_for_each(|&id| visit(id)))
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        let q = self.grid.cover(query)?;
        for cell in q.cells() {
            for &id in &self.cells[self.grid.cell_index(cell) as usize] {
                // Report each object from the first cell it shares with the query only.
                let Ok(range) = self.objects.get(id) else {
                    continue;
                };
                if first_common(&range, &q) == Some(cell) && visit(id).is_break() {
                    return Ok(ControlFlow::Break(()));
                }
            }
        }
        Ok(ControlFlow::Continue(()))
    }
    fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error> {
        self.objects.get(id)
    }
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()> {
        for (index, list) in self.cells.iter().enumerate() {
            for (i, &a) in list.iter().enumerate() {
                for &b in &list[i + 1..] {
                    let (Ok(ra), Ok(rb)) = (self.objects.get(a), self.objects.get(b)) else {
                        continue;
                    };
                    // A pair is reported from the first cell the two share.
                    let first = first_common(&ra, &rb).map(|c| self.grid.cell_index(c));
                    if first == Some(index as u64) {
                        visit(a.min(b), a.max(b))?;
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }
    fn memory_bytes(&self) -> usize {
        let (lists, headers) = self.memory_parts();
        lists + headers + self.objects.heap_bytes()
    }
}

impl<const D: usize> UniformGrid<D> {
    /// Memory split as the paper counts it: `(id entries, per-cell headers)` in bytes; the
    /// rest of [`SpatialIndex::memory_bytes`] is the per-object ranges and free ids.
    pub fn memory_parts(&self) -> (usize, usize) {
        let lists: usize = self.cells.iter().map(|l| l.capacity() * 4).sum();
        (lists, self.cells.capacity() * size_of::<Vec<ObjectId>>())
    }
}
