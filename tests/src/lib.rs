//! Shared helpers for the oracle tests: everything an index answers, collected into plain
//! sorted values so two indexes can be compared with `==`, and scene strategies.

use proptest::prelude::*;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::{Aabb, CellRange, Error, Grid, ObjectId, Options};
use slicemask_std::baseline::{SortedAnswers, UniformGrid};
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::{DefaultKernel, GrowableMasks, SpatialIndex, VecStorage};

/// Every answer of an index about its current contents and a list of query boxes.
#[derive(Clone, Debug, PartialEq)]
pub struct Answers<const D: usize> {
    /// Live count.
    pub len: usize,
    /// Candidates of every cell, sorted, x fastest.
    pub cells: Vec<Vec<ObjectId>>,
    /// Candidates of every query box (or its error), sorted.
    pub boxes: Vec<Result<Vec<ObjectId>, Error>>,
    /// Q1 for ids `0..probe_ids`: the cell range or the error.
    pub cells_of: Vec<Result<CellRange<D>, Error>>,
    /// Candidate pairs, sorted.
    pub pairs: Vec<(ObjectId, ObjectId)>,
}

/// The cells of the whole grid, x fastest.
pub fn all_cells<const D: usize>(grid: &Grid<D>) -> impl Iterator<Item = [u32; D]> {
    CellRange {
        lo: [0; D],
        hi: grid.slices().map(|m| m - 1),
    }
    .cells()
}

/// Candidates of one cell, sorted.
pub fn cell_ids<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    cell: [u32; D],
) -> Result<Vec<ObjectId>, Error> {
    ix.cell_sorted(cell)
}

/// Candidates of one box, sorted.
pub fn box_ids<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    q: &Aabb<D>,
) -> Result<Vec<ObjectId>, Error> {
    ix.box_sorted(q)
}

/// Collects everything `ix` answers.
pub fn answers<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    queries: &[Aabb<D>],
    probe_ids: u32,
) -> Answers<D> {
    let grid = *ix.grid();
    Answers {
        len: ix.len(),
        cells: all_cells(&grid)
            .map(|c| cell_ids(ix, c).expect("cells of the grid are valid"))
            .collect(),
        boxes: queries.iter().map(|q| box_ids(ix, q)).collect(),
        cells_of: (0..probe_ids).map(|id| ix.cells_of(id)).collect(),
        pairs: ix.pairs_sorted(),
    }
}

/// A coordinate that likes the awkward places: slice boundaries of an `m`-slice unit axis,
/// the domain's faces, just outside, and anywhere.
pub fn coordinate(m: u32) -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        (0..=m).prop_map(move |s| s as f32 / m as f32),
        Just(0.0f32),
        Just(1.0f32),
        -0.5f32..1.5f32,
        0.0f32..1.0f32,
    ]
}

/// A box touching the unit domain (possibly partly outside it, possibly of zero size).
pub fn box_in_unit<const D: usize>(m: u32) -> impl Strategy<Value = Aabb<D>> + Clone {
    let corner = proptest::collection::vec((coordinate(m), coordinate(m), any::<bool>()), D);
    corner.prop_map(|axes| {
        let mut lo = [0.0f32; D];
        let mut hi = [0.0f32; D];
        for (a, (x, y, point)) in axes.into_iter().enumerate() {
            let (l, h) = if point { (x, x) } else { (x.min(y), x.max(y)) };
            // Pull wholly-outside intervals back so the box touches the domain.
            lo[a] = l.min(1.0);
            hi[a] = h.max(0.0);
        }
        Aabb::new(lo, hi)
    })
}

/// A box that may be bad in any of the ways the API must reject.
pub fn any_box<const D: usize>(m: u32) -> impl Strategy<Value = Aabb<D>> + Clone {
    let weird = prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(-0.0f32),
        Just(f32::MIN_POSITIVE / 4.0),
        Just(3.0f32),
        Just(-3.0f32),
        coordinate(m),
    ];
    proptest::collection::vec((weird.clone(), weird), D).prop_map(|axes| {
        let mut b = Aabb::new([0.0; D], [0.0; D]);
        for (a, (x, y)) in axes.into_iter().enumerate() {
            b.lo[a] = x;
            b.hi[a] = y;
        }
        b
    })
}

/// The README's example runs as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

/// BM's ray searches over a [`GrowableMasks`].
pub type BmRays<'i, 'b, const D: usize> = RayMasks<'i, 'b, D, VecStorage, DefaultKernel>;

/// The ray searches of BM (a [`GrowableMasks`] of `capacity` slots with `options`) and of
/// SS (a [`UniformGrid`]), both built over `boxes`, each with its scratch, handed to `f`:
/// the setup the ray tests share.
pub fn with_ray_searches<const D: usize, R>(
    grid: Grid<D>,
    boxes: &[Aabb<D>],
    capacity: usize,
    options: Options,
    f: impl FnOnce(&BmRays<'_, '_, D>, &mut RayScratch<'_>, &GridRays<'_, D>, &mut GridScratch) -> R,
) -> R {
    let mut bm = GrowableMasks::with_options(grid, capacity, options).unwrap();
    bm.build(boxes).unwrap();
    let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
    let bm_rays = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
    let mut words = vec![0u64; bm_rays.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &bm_rays).unwrap();
    let mut ss = UniformGrid::new(grid).unwrap();
    ss.build(boxes).unwrap();
    let ss_rays = GridRays::new(&ss);
    let mut ss_scratch = GridScratch::new();
    f(&bm_rays, &mut scratch, &ss_rays, &mut ss_scratch)
}
