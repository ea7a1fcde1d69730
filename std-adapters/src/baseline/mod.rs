//! The two methods the paper compares BM with, as real, updatable indexes behind the same
//! [`SpatialIndex`] trait, the same grid and the same boundary rule:
//! - [`UniformGrid`] (SS): a list of object ids per cell, as in POV-Ray;
//! - [`ResidencyMasks`] (RM): a bit per cell for every object (Cychosz, Graphics Gems III);
//!
//! and [`BruteForce`], the oracle all of them are checked against; [`PaperFormulas`], the
//! paper's memory formulas and ratios ν1, ν2, ν3 the report sets beside measured bytes.

/// The [`SpatialIndex`] methods every baseline answers alike from its `grid` and
/// `objects` fields: its name (`$method`), the grid and the number of live objects.
macro_rules! grid_and_objects {
    ($method:literal) => {
        fn method(&self) -> &'static str {
            $method
        }
        fn grid(&self) -> &Grid<D> {
            &self.grid
        }
        fn len(&self) -> usize {
            self.objects.len()
        }
    };
}

mod brute_force;
mod formulas;
mod harness;
mod objects;
mod residency;
mod uniform_grid;

pub use brute_force::BruteForce;
pub use formulas::PaperFormulas;
pub use harness::{IdVisitor, PairVisitor, SpatialIndex};
pub use residency::ResidencyMasks;
pub use uniform_grid::UniformGrid;

pub(crate) use objects::Objects;

use std::ops::ControlFlow;

use slicemask::{Aabb, CellRange, Error, Grid, ObjectId};

/// The number of cells of `grid` as a `usize`, or [`Error::TooManyCells`] if it does not
/// fit (then no structure can hold one entry per cell).
pub(crate) fn addressable_cells<const D: usize>(grid: &Grid<D>) -> Result<usize, Error> {
    grid.checked_cell_count()
        .and_then(|n| usize::try_from(n).ok())
        .ok_or(Error::TooManyCells)
}

/// The cell range of every box, or the first box's error: `build` checks all before it
/// changes anything.
pub(crate) fn cover_all<const D: usize>(
    grid: &Grid<D>,
    boxes: &[Aabb<D>],
) -> Result<Vec<CellRange<D>>, Error> {
    boxes.iter().map(|b| grid.cover(b)).collect()
}

/// Answers of any [`SpatialIndex`] as sorted vectors, for comparing methods with `==`.
pub trait SortedAnswers<const D: usize> {
    /// Candidates of a cell, sorted.
    fn cell_sorted(&self, cell: [u32; D]) -> Result<Vec<ObjectId>, Error>;
    /// Candidates of a box, sorted.
    fn box_sorted(&self, query: &Aabb<D>) -> Result<Vec<ObjectId>, Error>;
    /// Candidate pairs, sorted.
    fn pairs_sorted(&self) -> Vec<(ObjectId, ObjectId)>;
}

impl<const D: usize, T: SpatialIndex<D> + ?Sized> SortedAnswers<D> for T {
    fn cell_sorted(&self, cell: [u32; D]) -> Result<Vec<ObjectId>, Error> {
        sorted_visits(|visit| self.visit_cell(cell, visit))
    }
    fn box_sorted(&self, query: &Aabb<D>) -> Result<Vec<ObjectId>, Error> {
        sorted_visits(|visit| self.visit_box(query, visit))
    }
    fn pairs_sorted(&self) -> Vec<(ObjectId, ObjectId)> {
        let mut out = Vec::new();
        let _ = self.visit_pairs(&mut |a, b| {
            out.push((a, b));
            ControlFlow::Continue(())
        });
        out.sort_unstable();
        out
    }
}

/// Every id `query` visits (it runs the query with the visitor it is given), sorted.
fn sorted_visits(
    query: impl FnOnce(&mut IdVisitor<'_>) -> Result<ControlFlow<()>, Error>,
) -> Result<Vec<ObjectId>, Error> {
    let mut out = Vec::new();
    let _ = query(&mut |id| {
        out.push(id);
        ControlFlow::Continue(())
    })?;
    out.sort_unstable();
    Ok(out)
}
