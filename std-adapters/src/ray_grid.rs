//! Rays through SS, the uniform grid with a list of ids per cell: the classic ray tracer's
//! grid (3D-DDA over the cells, mailboxing by a per-object ray stamp), for comparison with
//! BM's [`RayMasks`](slicemask::query::RayMasks). Same walk ([`CellWalk`]), same API shape,
//! same tie rule, so the answers can be compared with `==`.

use std::ops::ControlFlow;

use slicemask::ray::{CellWalk, Hit, Ray, RayCell, RayStats};
use slicemask::{Aabb, Error, ObjectId};

use crate::baseline::UniformGrid;
use crate::SpatialIndex;

/// A [`UniformGrid`] ready for rays (borrowed, so it cannot change underneath).
#[derive(Clone, Copy, Debug)]
pub struct GridRays<'g, const D: usize> {
    grid: &'g UniformGrid<D>,
    /// A box said to hold every object: the walk stops at it.
    bounds: Option<Aabb<D>>,
}

/// Per-ray state of SS ray queries: a ray stamp per object (the mailbox) and statistics.
/// One per thread.
#[derive(Clone, Debug, Default)]
pub struct GridScratch {
    stamps: Vec<u32>,
    ray: u32,
    stats: RayStats,
}

impl GridScratch {
    /// An empty scratch; the stamps grow to the highest id seen.
    pub fn new() -> Self {
        Self::default()
    }

    /// The work of every query made with this scratch so far.
    pub fn stats(&self) -> RayStats {
        self.stats
    }

    fn next_ray(&mut self) {
        self.stats.rays += 1;
        self.ray = self.ray.wrapping_add(1);
        if self.ray == 0 {
            self.stamps.fill(0);
            self.ray = 1;
        }
    }

    /// Whether `id` is new on this ray (and marks it seen).
    #[inline(always)]
    fn first_visit(&mut self, id: ObjectId) -> bool {
        let i = id as usize;
        if i >= self.stamps.len() {
            self.stamps.resize(i + 1, 0);
        }
        match self.stamps.get_mut(i) {
            Some(stamp) if *stamp != self.ray => {
                *stamp = self.ray;
                true
            }
            _ => false,
        }
    }
}

impl<'g, const D: usize> GridRays<'g, D> {
    /// Rays through `grid`.
    pub fn new(grid: &'g UniformGrid<D>) -> Self {
        Self { grid, bounds: None }
    }

    /// The same, with rays walked only inside `bounds` and the domain (see
    /// [`CellWalk::within`]); without it rays walk their whole range, exact for objects
    /// anywhere, also outside the domain. NaN, infinite or inverted bounds are an error.
    pub fn with_object_bounds(mut self, bounds: Aabb<D>) -> Result<Self, Error> {
        bounds.check()?;
        self.bounds = Some(bounds);
        Ok(self)
    }

    fn walk(&self, ray: &Ray<D>) -> CellWalk<D> {
        let grid = self.grid.grid();
        match &self.bounds {
            Some(bounds) => CellWalk::within(grid, ray, bounds),
            None => CellWalk::new(grid, ray),
        }
    }

    /// The nearest hit in the ray's range; ties go to the lower id.
    pub fn closest_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut GridScratch,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
    ) -> Result<Option<Hit>, Error> {
        let mut best: Option<Hit> = None;
        let walk = self.walk(ray);
        let slack = walk.slack();
        scratch.next_ray();
        for cell in walk {
            if best.is_some_and(|b| cell.t_enter > b.t + slack) {
                break;
            }
            scratch.stats.cells += 1;
            for &id in self.grid.cell(cell.cell)? {
                if !scratch.first_visit(id) {
                    continue;
                }
                scratch.stats.candidates += 1;
                if let Some(t) = test(id, ray).filter(|&t| ray.accepts(t)) {
                    Hit { id, t }.keep_closer(&mut best);
                }
            }
        }
        Ok(best)
    }

    /// Some hit in the ray's range (the first found): a shadow ray.
    pub fn any_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut GridScratch,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
    ) -> Result<Option<Hit>, Error> {
        let mut found = None;
        let _ = self.for_each_candidate(ray, scratch, |id, _| {
            match test(id, ray).filter(|&t| ray.accepts(t)) {
                Some(t) => {
                    found = Some(Hit { id, t });
                    ControlFlow::Break(())
                }
                None => ControlFlow::Continue(()),
            }
        })?;
        Ok(found)
    }

    /// Every hit in the ray's range, each object once, in cell order, until `visit` breaks.
    pub fn for_each_hit(
        &self,
        ray: &Ray<D>,
        scratch: &mut GridScratch,
        mut test: impl FnMut(ObjectId, &Ray<D>) -> Option<f32>,
        mut visit: impl FnMut(Hit) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        self.for_each_candidate(ray, scratch, |id, _| {
            match test(id, ray).filter(|&t| ray.accepts(t)) {
                Some(t) => visit(Hit { id, t }),
                None => ControlFlow::Continue(()),
            }
        })
    }

    /// Every candidate with the cell it was first found in, in ray order, each once.
    pub fn for_each_candidate(
        &self,
        ray: &Ray<D>,
        scratch: &mut GridScratch,
        mut visit: impl FnMut(ObjectId, &RayCell<D>) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        scratch.next_ray();
        for cell in self.walk(ray) {
            scratch.stats.cells += 1;
            for &id in self.grid.cell(cell.cell)? {
                if !scratch.first_visit(id) {
                    continue;
                }
                scratch.stats.candidates += 1;
                if visit(id, &cell).is_break() {
                    return Ok(ControlFlow::Break(()));
                }
            }
        }
        Ok(ControlFlow::Continue(()))
    }
}
