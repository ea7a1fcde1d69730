//! Shared pieces of the fuzz targets: one view over every index implementation, answer
//! collection, state snapshots, and the rules that say which errors an input justifies.

use std::ops::ControlFlow;

use slicemask::{
    Aabb, BinaryMasks, CellRange, Error, Grid, Inconsistency, Kernel, MemoryReport, ObjectId,
    Options, Storage, StorageMut,
};
use slicemask_std::baseline::{BruteForce, ResidencyMasks, UniformGrid};
use slicemask_std::{GrowableMasks, IdVisitor, SpatialIndex};

// ---------------------------------------------------------------------------------------
// The BM-only surface, object-safe.

/// What a Binary Masks index answers beyond [`SpatialIndex`].
pub trait BmView<const D: usize> {
    /// `W`.
    fn words_per_mask(&self) -> usize;
    /// `64 · W`.
    fn capacity(&self) -> usize;
    /// Every word of the storage (live mask, masks, summaries, id map) and the live count:
    /// the whole state.
    fn words(&self) -> (Vec<u64>, usize);
    /// `validate()`.
    fn validate(&self) -> Result<(), Inconsistency>;
    /// The live ids, as `ids()` reports them.
    fn ids(&self) -> Vec<ObjectId>;
    /// `contains(id)`.
    fn contains(&self, id: ObjectId) -> bool;
    /// `count_in_cell`.
    fn count_in_cell(&self, cell: [u32; D]) -> Result<usize, Error>;
    /// `any_in_cell`.
    fn any_in_cell(&self, cell: [u32; D]) -> Result<bool, Error>;
    /// `cell_candidates`, collected.
    fn cell_candidates(&self, cell: [u32; D]) -> Result<Vec<ObjectId>, Error>;
    /// `cell_mask_into`.
    fn cell_mask_into(&self, cell: [u32; D], dst: &mut [u64]) -> Result<(), Error>;
    /// `count_in_box`.
    fn count_in_box(&self, q: &Aabb<D>) -> Result<usize, Error>;
    /// `any_in_box`.
    fn any_in_box(&self, q: &Aabb<D>) -> Result<bool, Error>;
    /// `box_mask_into`.
    fn box_mask_into(&self, q: &Aabb<D>, dst: &mut [u64]) -> Result<(), Error>;
    /// `for_each_overlapping`, collected (stopping after `stop` ids if given).
    fn overlapping(
        &self,
        q: &Aabb<D>,
        boxes: &[Aabb<D>],
        stop: Option<usize>,
    ) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error>;
    /// `count_pairs`.
    fn count_pairs(&self) -> usize;
    /// `memory_report()`.
    fn memory_report(&self) -> MemoryReport;
    /// `options()`.
    fn options(&self) -> Options;
    /// `live_mask()`, copied.
    fn live_mask(&self) -> Vec<u64>;
    /// `id_of_slot(slot)`.
    fn id_of_slot(&self, slot: usize) -> Option<ObjectId>;
    /// Whether visits come in increasing id order (slots are ids: no curve ids).
    fn in_id_order(&self) -> bool {
        !self.options().curve_ids
    }
    /// `slice_mask(axis, slice)`, copied.
    fn slice_mask(&self, axis: usize, slice: u32) -> Option<Vec<u64>>;
}

impl<const D: usize, S: Storage, K: Kernel> BmView<D> for BinaryMasks<D, S, K> {
    fn words_per_mask(&self) -> usize {
        BinaryMasks::words_per_mask(self)
    }
    fn capacity(&self) -> usize {
        BinaryMasks::capacity(self)
    }
    fn words(&self) -> (Vec<u64>, usize) {
        let parts = self.as_storage().parts();
        let mut out = parts.live.to_vec();
        out.extend_from_slice(parts.masks);
        out.extend_from_slice(parts.summaries);
        out.extend_from_slice(parts.id_map);
        (out, BinaryMasks::len(self))
    }
    fn validate(&self) -> Result<(), Inconsistency> {
        BinaryMasks::validate(self)
    }
    fn ids(&self) -> Vec<ObjectId> {
        BinaryMasks::ids(self).collect()
    }
    fn contains(&self, id: ObjectId) -> bool {
        BinaryMasks::contains(self, id)
    }
    fn count_in_cell(&self, cell: [u32; D]) -> Result<usize, Error> {
        Ok(BinaryMasks::cell(self, cell)?.count())
    }
    fn any_in_cell(&self, cell: [u32; D]) -> Result<bool, Error> {
        Ok(BinaryMasks::cell(self, cell)?.any())
    }
    fn cell_candidates(&self, cell: [u32; D]) -> Result<Vec<ObjectId>, Error> {
        Ok(BinaryMasks::cell(self, cell)?.iter().collect())
    }
    fn cell_mask_into(&self, cell: [u32; D], dst: &mut [u64]) -> Result<(), Error> {
        BinaryMasks::cell(self, cell)?.write_mask(dst)
    }
    fn count_in_box(&self, q: &Aabb<D>) -> Result<usize, Error> {
        Ok(BinaryMasks::overlapping(self, q)?.count())
    }
    fn any_in_box(&self, q: &Aabb<D>) -> Result<bool, Error> {
        Ok(BinaryMasks::overlapping(self, q)?.any())
    }
    fn box_mask_into(&self, q: &Aabb<D>, dst: &mut [u64]) -> Result<(), Error> {
        BinaryMasks::overlapping(self, q)?.write_mask(dst)
    }
    fn overlapping(
        &self,
        q: &Aabb<D>,
        boxes: &[Aabb<D>],
        stop: Option<usize>,
    ) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error> {
        let mut seen = Vec::new();
        let flow = BinaryMasks::overlapping(self, q)?
            .exact(boxes)
            .for_each(|id| {
                seen.push(id);
                stop_check(seen.len(), stop)
            });
        Ok((seen, flow))
    }
    fn count_pairs(&self) -> usize {
        BinaryMasks::pairs(self).count()
    }
    fn memory_report(&self) -> MemoryReport {
        BinaryMasks::memory_report(self)
    }
    fn options(&self) -> Options {
        BinaryMasks::options(self)
    }
    fn live_mask(&self) -> Vec<u64> {
        BinaryMasks::live_mask(self).to_vec()
    }
    fn id_of_slot(&self, slot: usize) -> Option<ObjectId> {
        BinaryMasks::id_of_slot(self, slot)
    }
    fn slice_mask(&self, axis: usize, slice: u32) -> Option<Vec<u64>> {
        BinaryMasks::slice_mask(self, axis, slice).map(<[u64]>::to_vec)
    }
}

/// An index under test: the shared trait, plus its BM surface and fixed capacity if any.
pub trait Subject<const D: usize>: SpatialIndex<D> {
    /// The BM-only queries, for BM-based indexes.
    fn bm(&self) -> Option<&dyn BmView<D>> {
        None
    }
    /// The capacity past which inserts fail (`None`: grows as needed).
    fn fixed_capacity(&self) -> Option<usize> {
        None
    }
    /// `reserve(capacity)`, for indexes that grow.
    fn reserve(&mut self, _capacity: usize) -> Option<Result<(), Error>> {
        None
    }
    /// `reorder(boxes)`, for BM indexes.
    fn reorder(&mut self, _boxes: &[Aabb<D>]) -> Option<Result<(), Error>> {
        None
    }
}

impl<const D: usize, S: StorageMut, K: Kernel> Subject<D> for BinaryMasks<D, S, K> {
    fn bm(&self) -> Option<&dyn BmView<D>> {
        Some(self)
    }
    fn fixed_capacity(&self) -> Option<usize> {
        Some(BinaryMasks::capacity(self))
    }
    fn reorder(&mut self, boxes: &[Aabb<D>]) -> Option<Result<(), Error>> {
        Some(BinaryMasks::reorder(self, boxes))
    }
}

impl<const D: usize, K: Kernel> Subject<D> for GrowableMasks<D, K> {
    fn bm(&self) -> Option<&dyn BmView<D>> {
        Some(self.as_inner())
    }
    fn reserve(&mut self, capacity: usize) -> Option<Result<(), Error>> {
        Some(GrowableMasks::reserve(self, capacity))
    }
    fn reorder(&mut self, boxes: &[Aabb<D>]) -> Option<Result<(), Error>> {
        Some(GrowableMasks::reorder(self, boxes))
    }
}

impl<const D: usize> Subject<D> for UniformGrid<D> {}
impl<const D: usize> Subject<D> for ResidencyMasks<D> {}
impl<const D: usize> Subject<D> for BruteForce<D> {}

// ---------------------------------------------------------------------------------------
// Collecting answers.

/// The flow a visitor returns after its `seen`-th id when it stops after `stop`.
pub fn stop_check(seen: usize, stop: Option<usize>) -> ControlFlow<()> {
    match stop {
        Some(n) if n > 0 && seen >= n => ControlFlow::Break(()),
        _ => ControlFlow::Continue(()),
    }
}

/// The ids a query visits, in visiting order, stopping after `stop` of them: `query` runs
/// the query with the visitor it is given.
fn collect_visits(
    stop: Option<usize>,
    query: impl FnOnce(&mut IdVisitor<'_>) -> Result<ControlFlow<()>, Error>,
) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error> {
    let mut seen = Vec::new();
    let flow = query(&mut |id| {
        seen.push(id);
        stop_check(seen.len(), stop)
    })?;
    Ok((seen, flow))
}

/// Ids visited by `visit_cell`, in visiting order.
pub fn visit_cell<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    cell: [u32; D],
    stop: Option<usize>,
) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error> {
    collect_visits(stop, |visit| ix.visit_cell(cell, visit))
}

/// Ids visited by `visit_box`, in visiting order.
pub fn visit_box<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    q: &Aabb<D>,
    stop: Option<usize>,
) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error> {
    collect_visits(stop, |visit| ix.visit_box(q, visit))
}

/// Pairs visited by `visit_pairs`, in visiting order.
pub fn visit_pairs<const D: usize>(
    ix: &dyn SpatialIndex<D>,
    stop: Option<usize>,
) -> (Vec<(ObjectId, ObjectId)>, ControlFlow<()>) {
    let mut seen = Vec::new();
    let flow = ix.visit_pairs(&mut |a, b| {
        seen.push((a, b));
        stop_check(seen.len(), stop)
    });
    (seen, flow)
}

/// What a visitor stopping after `stop` items should report, given the full sorted answer,
/// for an index that visits in increasing order.
pub fn expected_prefix<T: Clone>(all: &[T], stop: Option<usize>) -> (Vec<T>, ControlFlow<()>) {
    match stop {
        Some(n) if n > 0 && all.len() >= n => (all[..n].to_vec(), ControlFlow::Break(())),
        _ => (all.to_vec(), ControlFlow::Continue(())),
    }
}

/// Checks an answer from an index that may visit in any order: the right number of
/// distinct items, all from `all`, and the right flow.
pub fn check_unordered<T: Ord + Clone + std::fmt::Debug>(
    who: &str,
    what: &str,
    got: &(Vec<T>, ControlFlow<()>),
    all: &[T],
    stop: Option<usize>,
) {
    let (want, flow) = expected_prefix(all, stop);
    let mut sorted = got.0.clone();
    sorted.sort();
    let distinct = sorted.windows(2).all(|w| w[0] != w[1]);
    let subset = sorted.iter().all(|x| all.binary_search(x).is_ok());
    assert!(
        distinct && subset && sorted.len() == want.len() && got.1 == flow,
        "{who}: {what} (stop after {stop:?}) visited {:?} with {:?}; the answer is {all:?}",
        got.0,
        got.1
    );
}

/// Mask words (`w` of them) with the bits of `ids` set.
pub fn mask_of(ids: &[ObjectId], w: usize) -> Vec<u64> {
    let mut out = vec![0u64; w];
    for &id in ids {
        out[id as usize / 64] |= 1 << (id % 64);
    }
    out
}

/// The ids a result mask names: bit `s` is slot `s`, mapped through `id_of_slot` (sorted).
/// A set bit of a slot that holds no object is reported as `u32::MAX`.
pub fn ids_of_mask<const D: usize>(bm: &dyn BmView<D>, mask: &[u64]) -> Vec<ObjectId> {
    let bits = bitvec::slice::BitSlice::<u64, bitvec::order::Lsb0>::from_slice(mask);
    let mut out: Vec<ObjectId> = bits
        .iter_ones()
        .map(|s| bm.id_of_slot(s).unwrap_or(u32::MAX))
        .collect();
    out.sort_unstable();
    out
}

/// Lowest clear bit of a live mask (`None` when full).
pub fn lowest_free(live: &[u64]) -> Option<ObjectId> {
    live.iter()
        .position(|&w| w != !0)
        .map(|i| (i * 64) as ObjectId + live[i].trailing_ones())
}

// ---------------------------------------------------------------------------------------
// Which errors an input justifies (the documented meaning of each variant).

/// `Ok(())` if `b` is a valid box for `grid`, else every error the documentation would
/// allow for it (`NonFinite`, `InvertedBox`, each on an axis where it holds; a box outside
/// the domain is valid: it clamps to the edge slices, so `_grid` decides nothing).
pub fn box_problems<const D: usize>(_grid: &Grid<D>, b: &Aabb<D>) -> Vec<Error> {
    let mut out = Vec::new();
    for axis in 0..D {
        if !b.lo[axis].is_finite() || !b.hi[axis].is_finite() {
            out.push(Error::NonFinite { axis });
        }
    }
    if !out.is_empty() {
        // An inverted test on a NaN is meaningless: only NonFinite fits.
        return out;
    }
    for axis in 0..D {
        if b.lo[axis] > b.hi[axis] {
            out.push(Error::InvertedBox { axis });
        }
    }
    out
}

/// Every `CellOutOfRange` a cell justifies.
pub fn cell_problems<const D: usize>(grid: &Grid<D>, cell: [u32; D]) -> Vec<Error> {
    let slices = grid.slices();
    (0..D)
        .filter(|&axis| cell[axis] >= slices[axis])
        .map(|axis| Error::CellOutOfRange {
            axis,
            index: cell[axis],
            slices: slices[axis],
        })
        .collect()
}

/// Checks that `got` is `Ok` exactly when `problems` is empty, and that an error is one of
/// `problems`.
pub fn check_justified<T: std::fmt::Debug>(
    what: &dyn std::fmt::Display,
    got: &Result<T, Error>,
    problems: &[Error],
) {
    match got {
        Ok(v) => assert!(
            problems.is_empty(),
            "{what}: returned Ok({v:?}), but the input has problems {problems:?}"
        ),
        Err(e) => assert!(
            problems.contains(e),
            "{what}: returned Err({e:?}), which the input does not justify (its problems: {problems:?})"
        ),
    }
}

/// The cells of `range` (inclusive), as a quick membership test for oracles.
pub fn range_contains<const D: usize>(range: &CellRange<D>, cell: [u32; D]) -> bool {
    (0..D).all(|a| range.lo[a] <= cell[a] && cell[a] <= range.hi[a])
}

// ---------------------------------------------------------------------------------------
// Hostile floats, shared by the targets that feed the core arbitrary coordinates.

/// The values that break naive float code.
pub const SPECIALS: [f32; 26] = [
    f32::NAN,
    -f32::NAN,
    f32::from_bits(0x7fc0_0001),
    f32::from_bits(0x7f80_0001),
    f32::from_bits(0xffff_ffff),
    f32::INFINITY,
    f32::NEG_INFINITY,
    0.0,
    -0.0,
    f32::MIN_POSITIVE,
    -f32::MIN_POSITIVE,
    f32::from_bits(1),
    -f32::from_bits(1),
    f32::from_bits(0x007f_ffff),
    f32::MAX,
    f32::MIN,
    f32::EPSILON,
    1.0,
    -1.0,
    1.0e30,
    -1.0e30,
    1.0e-30,
    16_777_216.0,
    16_777_217.0,
    0.1,
    3.402_823e38,
];

/// A hostile `f32`: one of [`SPECIALS`], any bit pattern, or a multiple of 1/4.
#[derive(arbitrary::Arbitrary, Debug, Clone, Copy)]
pub enum F {
    /// `SPECIALS[i % len]`.
    Special(u8),
    /// `f32::from_bits`.
    Bits(u32),
    /// `k / 4`.
    Quarter(i16),
}

impl F {
    /// The value.
    pub fn value(self) -> f32 {
        match self {
            F::Special(i) => SPECIALS[usize::from(i) % SPECIALS.len()],
            F::Bits(b) => f32::from_bits(b),
            F::Quarter(k) => f32::from(k) * 0.25,
        }
    }
}
