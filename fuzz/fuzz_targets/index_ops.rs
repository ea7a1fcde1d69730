//! Differential fuzzing of the index operations: an arbitrary small grid (2-D or 3-D, 1 to
//! 8 slices per axis) and an arbitrary sequence of updates and queries, applied to
//!
//! - BM over fixed arrays (`ArrayStorage`, W = 1 or W = 2),
//! - BM over a caller's buffer (`BufferStorage`, W = 1, 2, 3, 4 or 65, spare slices),
//! - `GrowableMasks` (small starting capacity, so it grows),
//! - SS (`UniformGrid`), RM (`ResidencyMasks`) and `BruteForce`,
//!
//! each BM with a kernel picked from the backends this CPU runs. A plain model (the live
//! boxes by id, cells from `Grid::cover`) says what every answer must be: ids, errors,
//! candidates (sorted; BM must visit in increasing order), early stops, pairs, Q1, the
//! count/any/mask forms. After every step each BM must `validate()`, every index must hold
//! exactly the model's objects, and a failing step must leave every index unchanged.
//! A fixed-capacity BM that is full must refuse with `CapacityExhausted`, unchanged; that
//! step is then skipped for the others.

#![no_main]

use std::ops::ControlFlow;

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use slicemask::storage::{ArrayStorage, BufferStorage, Shape};
use slicemask::{Aabb, BinaryMasks, CellRange, Error, Grid, IdOrder, Layout, ObjectId, Options};
use slicemask_fuzz::{
    check_unordered, expected_prefix, ids_of_mask, mask_of, visit_box, visit_cell, visit_pairs,
    BmView, Subject,
};
use slicemask_simd::{AnyKernel, Backend};
use slicemask_std::baseline::{BruteForce, ResidencyMasks, UniformGrid};
use slicemask_std::{GrowableMasks, SpatialIndex};

/// Masks per axis in the fixed arrays: the prefix/suffix layout of the largest axis here
/// (8 slices) needs 16.
const S: usize = 16;

#[derive(Arbitrary, Debug, Clone, Copy)]
struct AxisSpec {
    slices: u8,
    offset: i8,
    scale: u8,
}

/// A box in quarter-slices of the grid, optionally with one coordinate replaced by raw
/// `f32` bits (NaN, infinities, huge values: the error paths).
#[derive(Arbitrary, Debug, Clone, Copy)]
struct BoxSpec {
    lo: [i8; 3],
    len: [u8; 3],
    hostile: u8,
    raw: u32,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
struct CellSpec([u8; 3]);

#[derive(Arbitrary, Debug, Clone)]
enum Op {
    Insert(BoxSpec),
    /// `count` inserts of boxes shifted by `step` quarter-slices each.
    InsertMany(u8, BoxSpec, i8),
    Remove(u8),
    Move(u8, BoxSpec),
    Build(Vec<BoxSpec>),
    /// A build of `count` boxes shifted by `step` quarter-slices each (fills capacity).
    BuildMany(u8, BoxSpec, i8),
    Clear,
    Cell(CellSpec, u8),
    Box(BoxSpec, u8),
    CellsOf(u8),
    Pairs(u8),
    CellMask(CellSpec, u8),
    BoxMask(BoxSpec, u8),
    Overlapping(BoxSpec, u8, u8),
    /// `reorder` with the model's boxes, maybe cut short or with one box made NaN.
    Reorder(u8, u8),
    Validate,
}

#[derive(Arbitrary, Debug)]
struct Input {
    three_d: bool,
    axes: [AxisSpec; 3],
    fixed_w2: bool,
    buffer_w: u8,
    buffer_spare: u8,
    buffer_fill: u64,
    growable_capacity: u8,
    kernels: [u8; 3],
    /// Layout and summaries of the three BM indexes (fixed, buffer, growable).
    options: [u8; 3],
    ops: Vec<Op>,
}

const SCALES: [f32; 6] = [1.0, 0.1, 7.0, 1000.0, 1e-3, 0.3];

fn grid_of<const D: usize>(input: &Input) -> Grid<D> {
    let max_m = if D == 2 { 8 } else { 5 };
    let mut lo = [0.0; D];
    let mut hi = [0.0; D];
    let mut slices = [1; D];
    for axis in 0..D {
        let a = input.axes[axis];
        let scale = SCALES[usize::from(a.scale) % SCALES.len()];
        lo[axis] = f32::from(a.offset) * 0.25 * scale;
        hi[axis] = lo[axis] + scale * f32::from(1 + a.scale % 4);
        slices[axis] = 1 + usize::from(a.slices) % max_m;
    }
    Grid::new(Aabb::new(lo, hi), slices).expect("the harness builds valid grids")
}

fn options_of(pick: u8) -> Options {
    let layout = if pick & 1 == 0 {
        Layout::Slices
    } else {
        Layout::PrefixSuffix
    };
    let options = Options::PLAIN
        .with_layout(layout)
        .with_summaries(pick & 2 != 0);
    match (pick & 4 != 0, pick & 8 != 0) {
        (false, _) => options,
        (true, false) => options.with_id_order(IdOrder::Hilbert),
        (true, true) => options.with_id_order(IdOrder::Morton),
    }
}

fn kernel(pick: u8) -> AnyKernel {
    let available: Vec<Backend> = Backend::available().collect();
    let b = available[usize::from(pick) % available.len()];
    AnyKernel::new(b).expect("available backends construct")
}

/// The coordinate `k` quarter-slices from the domain's low end on `axis`.
fn coord<const D: usize>(grid: &Grid<D>, axis: usize, k: i32) -> f32 {
    let d = grid.domain();
    let (lo, hi) = (f64::from(d.lo[axis]), f64::from(d.hi[axis]));
    let m = f64::from(grid.slices()[axis]);
    (lo + (hi - lo) * f64::from(k) / (4.0 * m)) as f32
}

fn resolve_box<const D: usize>(grid: &Grid<D>, spec: &BoxSpec, shift: i32) -> Aabb<D> {
    let mut b = Aabb::new([0.0; D], [0.0; D]);
    for axis in 0..D {
        let m = grid.slices()[axis] as i32;
        let k = (i32::from(spec.lo[axis]) + shift).rem_euclid(4 * m + 9) - 4;
        let len = i32::from(spec.len[axis] % (4 * m as u8 + 4));
        b.lo[axis] = coord(grid, axis, k);
        b.hi[axis] = coord(grid, axis, k + len);
    }
    if spec.hostile.is_multiple_of(8) {
        let axis = usize::from(spec.hostile / 8) % D;
        let v = f32::from_bits(spec.raw);
        if spec.hostile & 0x80 == 0 {
            b.lo[axis] = v;
        } else {
            b.hi[axis] = v;
        }
    }
    b
}

fn resolve_cell<const D: usize>(grid: &Grid<D>, spec: &CellSpec) -> [u32; D] {
    core::array::from_fn(|axis| match spec.0[axis] {
        255 => u32::MAX,
        v => u32::from(v) % (grid.slices()[axis] + 1),
    })
}

fn stop_of(v: u8) -> Option<usize> {
    (!v.is_multiple_of(8)).then_some(usize::from(v % 8))
}

/// The harness: the model and every index under test.
struct Harness<'a, const D: usize> {
    grid: Grid<D>,
    /// Box of each id, `None` for free ids; the truth every index is held to.
    model: Vec<Option<Aabb<D>>>,
    subjects: Vec<(String, Box<dyn Subject<D> + 'a>)>,
}

/// A whole-state fingerprint of one index: exact words for BM, Q1 of every probed id and
/// the live count for the others.
#[derive(Debug, PartialEq)]
enum Snapshot<const D: usize> {
    Words(Vec<u64>, usize),
    Ranges(Vec<Result<CellRange<D>, Error>>, usize),
}

impl<'a, const D: usize> Harness<'a, D> {
    fn live(&self) -> impl Iterator<Item = (ObjectId, &Aabb<D>)> + '_ {
        self.model
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.as_ref().map(|b| (i as ObjectId, b)))
    }

    fn live_len(&self) -> usize {
        self.live().count()
    }

    fn range(&self, b: &Aabb<D>) -> CellRange<D> {
        self.grid
            .cover(b)
            .expect("the model holds only valid boxes")
    }

    fn probe_ids(&self) -> u32 {
        self.model.len() as u32 + 2
    }

    fn snapshot(&self, ix: &dyn Subject<D>) -> Snapshot<D> {
        if let Some(bm) = ix.bm() {
            let (words, len) = bm.words();
            return Snapshot::Words(words, len);
        }
        let ranges = (0..self.probe_ids()).map(|id| ix.cells_of(id)).collect();
        Snapshot::Ranges(ranges, ix.len())
    }

    fn snapshots(&self) -> Vec<Snapshot<D>> {
        self.subjects
            .iter()
            .map(|(_, ix)| self.snapshot(ix.as_ref()))
            .collect()
    }

    fn assert_unchanged(&self, before: &[Snapshot<D>], what: &str) {
        for ((name, ix), old) in self.subjects.iter().zip(before) {
            assert!(
                self.snapshot(ix.as_ref()) == *old,
                "{name}: the failing {what} changed the index"
            );
        }
    }

    /// Every index holds exactly the model's objects, and every BM validates.
    fn check_state(&self, after: &str) {
        let live: Vec<ObjectId> = self.live().map(|(id, _)| id).collect();
        for (name, ix) in &self.subjects {
            assert_eq!(ix.len(), live.len(), "{name}: len after {after}");
            assert_eq!(
                ix.is_empty(),
                live.is_empty(),
                "{name}: is_empty after {after}"
            );
            for id in 0..self.probe_ids() {
                let want = match self.model.get(id as usize) {
                    Some(Some(b)) => Ok(self.range(b)),
                    _ => Err(Error::UnknownId { id }),
                };
                assert_eq!(
                    ix.cells_of(id),
                    want,
                    "{name}: cells_of({id}) after {after}"
                );
            }
            if let Some(bm) = ix.bm() {
                if let Err(e) = bm.validate() {
                    panic!("{name}: validate() failed after {after}: {e}");
                }
                assert_eq!(bm.ids(), live, "{name}: ids() after {after}");
                for id in 0..self.probe_ids() {
                    assert_eq!(
                        bm.contains(id),
                        live.contains(&id),
                        "{name}: contains({id})"
                    );
                }
                let r = bm.memory_report();
                assert_eq!(r.objects, live.len(), "{name}: memory_report().objects");
                let touched: u64 = self.live().map(|(_, b)| self.range(b).cell_count()).sum();
                let want = touched as f64 / self.grid.cell_count() as f64;
                assert_eq!(
                    r.objects_per_cell(),
                    want,
                    "{name}: memory_report().objects_per_cell"
                );
            }
        }
    }

    /// Indexes with a fixed capacity that `needed` objects would overflow.
    fn overflowing(&self, needed: usize) -> Vec<usize> {
        (0..self.subjects.len())
            .filter(|&i| {
                self.subjects[i]
                    .1
                    .fixed_capacity()
                    .is_some_and(|c| needed > c)
            })
            .collect()
    }

    /// For a step a full fixed-capacity BM must refuse: each one that overflows refuses
    /// with `CapacityExhausted` (or, for a build, the error of one of its boxes) and is
    /// unchanged; the step is skipped for everyone else. Returns whether it was skipped.
    fn refuse_if_full(
        &mut self,
        needed: usize,
        what: &str,
        other_errors: &[Error],
        mut run: impl FnMut(&mut dyn Subject<D>) -> Result<(), Error>,
    ) -> bool {
        let full = self.overflowing(needed);
        if full.is_empty() {
            return false;
        }
        for i in full {
            let before = self.snapshot(self.subjects[i].1.as_ref());
            let cap = self.subjects[i].1.fixed_capacity().unwrap_or(0);
            let (name, ix) = &mut self.subjects[i];
            let got = run(ix.as_mut());
            let ok = match got {
                Err(Error::CapacityExhausted { capacity }) => capacity == cap,
                Err(e) => other_errors.contains(&e),
                Ok(()) => false,
            };
            assert!(
                ok,
                "{name}: {what} needing {needed} slots of {cap} returned {got:?}"
            );
            let after = self.snapshot(self.subjects[i].1.as_ref());
            assert!(
                after == before,
                "{}: the refused {what} changed the index",
                self.subjects[i].0
            );
        }
        true
    }

    fn insert(&mut self, b: Aabb<D>, what: &str) {
        let expected = self.grid.cover(&b).map(|_| {
            self.model
                .iter()
                .position(Option::is_none)
                .unwrap_or(self.model.len()) as ObjectId
        });
        if expected.is_ok()
            && self.refuse_if_full(self.live_len() + 1, what, &[], |ix| ix.insert(&b).map(drop))
        {
            return;
        }
        let before = expected.is_err().then(|| self.snapshots());
        for (name, ix) in &mut self.subjects {
            assert_eq!(ix.insert(&b), expected, "{name}: {what} of {b:?}");
        }
        if let Some(before) = before {
            self.assert_unchanged(&before, what);
        } else if let Ok(id) = expected {
            let id = id as usize;
            if id == self.model.len() {
                self.model.push(Some(b));
            } else {
                self.model[id] = Some(b);
            }
        }
    }

    fn remove(&mut self, id: ObjectId) {
        let live = matches!(self.model.get(id as usize), Some(Some(_)));
        let expected = if live {
            Ok(())
        } else {
            Err(Error::UnknownId { id })
        };
        let before = (!live).then(|| self.snapshots());
        for (name, ix) in &mut self.subjects {
            assert_eq!(ix.remove(id), expected, "{name}: remove({id})");
        }
        if let Some(before) = before {
            self.assert_unchanged(&before, "remove");
        } else {
            self.model[id as usize] = None;
        }
    }

    fn move_to(&mut self, id: ObjectId, b: Aabb<D>) {
        let live = matches!(self.model.get(id as usize), Some(Some(_)));
        let expected = match self.grid.cover(&b) {
            Err(e) => Err(e),
            Ok(_) if !live => Err(Error::UnknownId { id }),
            Ok(_) => Ok(()),
        };
        let before = expected.is_err().then(|| self.snapshots());
        for (name, ix) in &mut self.subjects {
            assert_eq!(ix.move_to(id, &b), expected, "{name}: move_to({id}, {b:?})");
        }
        if let Some(before) = before {
            self.assert_unchanged(&before, "move");
        } else {
            self.model[id as usize] = Some(b);
        }
    }

    fn build(&mut self, boxes: Vec<Aabb<D>>) {
        let problems: Vec<Error> = boxes
            .iter()
            .filter_map(|b| self.grid.cover(b).err())
            .collect();
        if self.refuse_if_full(boxes.len(), "build", &problems, |ix| ix.build(&boxes)) {
            return;
        }
        let expected = match problems.first() {
            Some(&e) => Err(e),
            None => Ok(()),
        };
        let before = expected.is_err().then(|| self.snapshots());
        for (name, ix) in &mut self.subjects {
            assert_eq!(
                ix.build(&boxes),
                expected,
                "{name}: build of {} boxes",
                boxes.len()
            );
        }
        if let Some(before) = before {
            self.assert_unchanged(&before, "build");
        } else {
            self.model = boxes.into_iter().map(Some).collect();
        }
    }

    fn clear(&mut self) {
        for (_, ix) in &mut self.subjects {
            ix.clear();
        }
        self.model.clear();
    }

    /// Checks every subject's answer to one query (`what`: a cell or a box) against the
    /// model's `all`: the visit up to `stop` (in id order where BM keeps it, as a set
    /// elsewhere) and, for BM, the count and any that `count_any` asks it for.
    fn check_query(
        &self,
        what: &str,
        stop: Option<usize>,
        all: &Result<Vec<ObjectId>, Error>,
        visit: impl Fn(&dyn SpatialIndex<D>) -> Result<(Vec<ObjectId>, ControlFlow<()>), Error>,
        count_any: impl Fn(&dyn BmView<D>) -> (Result<usize, Error>, Result<bool, Error>),
    ) {
        for (name, ix) in &self.subjects {
            let got = visit(ix.as_ref());
            let bm = ix.bm();
            match (&got, all) {
                (Err(e), Err(w)) => assert_eq!(e, w, "{name}: {what} error"),
                (Ok(got), Ok(all)) => {
                    if bm.is_some_and(|b| b.in_id_order()) {
                        let want = expected_prefix(all, stop);
                        assert_eq!(*got, want, "{name}: {what} in id order");
                    } else {
                        check_unordered(name, what, got, all, stop);
                    }
                }
                _ => panic!("{name}: {what} gave {got:?}, want {all:?}"),
            }
            if let Some(bm) = bm {
                let len = all.as_ref().map(Vec::len).map_err(|&e| e);
                let (count, any) = count_any(bm);
                assert_eq!(count, len, "{name}: count of {what}");
                assert_eq!(any, len.map(|n| n > 0), "{name}: any of {what}");
            }
        }
    }

    fn cell(&self, cell: [u32; D], stop: Option<usize>) {
        let all = self.grid.check_cell(cell).map(|()| {
            self.live()
                .filter(|(_, b)| self.range(b).contains(cell))
                .map(|(id, _)| id)
                .collect::<Vec<_>>()
        });
        self.check_query(
            &format!("visit_cell({cell:?})"),
            stop,
            &all,
            |ix| visit_cell(ix, cell, stop),
            |bm| (bm.count_in_cell(cell), bm.any_in_cell(cell)),
        );
        for (name, ix) in &self.subjects {
            if let Some(bm) = ix.bm() {
                let mut cands = bm.cell_candidates(cell);
                if !bm.in_id_order() {
                    if let Ok(c) = cands.as_mut() {
                        c.sort_unstable();
                    }
                }
                assert_eq!(cands, all.clone(), "{name}: cell_candidates({cell:?})");
            }
        }
    }

    fn box_candidates(&self, q: &Aabb<D>) -> Result<Vec<ObjectId>, Error> {
        let qr = self.grid.cover(q)?;
        Ok(self
            .live()
            .filter(|(_, b)| self.range(b).overlaps(&qr))
            .map(|(id, _)| id)
            .collect())
    }

    fn query_box(&self, q: &Aabb<D>, stop: Option<usize>) {
        self.check_query(
            &format!("visit_box({q:?})"),
            stop,
            &self.box_candidates(q),
            |ix| visit_box(ix, q, stop),
            |bm| (bm.count_in_box(q), bm.any_in_box(q)),
        );
    }

    fn pairs(&self, stop: Option<usize>) {
        let live: Vec<(ObjectId, CellRange<D>)> =
            self.live().map(|(id, b)| (id, self.range(b))).collect();
        let mut all = Vec::new();
        for (i, (a, ra)) in live.iter().enumerate() {
            for (b, rb) in &live[i + 1..] {
                if ra.overlaps(rb) {
                    all.push((*a, *b));
                }
            }
        }
        for (name, ix) in &self.subjects {
            let got = visit_pairs(ix.as_ref(), stop);
            assert!(
                got.0.iter().all(|(a, b)| a < b),
                "{name}: a pair with a >= b: {:?}",
                got.0
            );
            if let Some(bm) = ix.bm() {
                if bm.in_id_order() {
                    assert_eq!(
                        got,
                        expected_prefix(&all, stop),
                        "{name}: visit_pairs in order"
                    );
                } else {
                    check_unordered(name, "visit_pairs", &got, &all, stop);
                }
                assert_eq!(bm.count_pairs(), all.len(), "{name}: count_pairs");
            } else {
                check_unordered(name, "visit_pairs", &got, &all, stop);
            }
        }
    }

    fn cell_mask(&self, cell: [u32; D], len_pick: u8) {
        let ids = self.grid.check_cell(cell).map(|()| {
            self.live()
                .filter(|(_, b)| self.range(b).contains(cell))
                .map(|(id, _)| id)
                .collect::<Vec<_>>()
        });
        self.masks("cell_mask_into", ids, len_pick, |bm, dst| {
            bm.cell_mask_into(cell, dst)
        });
    }

    fn box_mask(&self, q: &Aabb<D>, len_pick: u8) {
        let ids = self.box_candidates(q);
        self.masks("box_mask_into", ids, len_pick, |bm, dst| {
            bm.box_mask_into(q, dst)
        });
    }

    /// A mask query into a destination of the right length, or a wrong one.
    fn masks(
        &self,
        what: &str,
        ids: Result<Vec<ObjectId>, Error>,
        len_pick: u8,
        run: impl Fn(&dyn BmView<D>, &mut [u64]) -> Result<(), Error>,
    ) {
        for (name, ix) in &self.subjects {
            let Some(bm) = ix.bm() else { continue };
            let w = bm.words_per_mask();
            let len = match len_pick % 8 {
                0 => 0,
                1 => w + 1,
                2 => w.saturating_sub(1),
                _ => w,
            };
            let mut dst = vec![0xa5a5_a5a5_a5a5_a5a5u64; len];
            let got = run(bm, &mut dst);
            match &ids {
                Err(e) => {
                    let size = Error::BufferSize {
                        expected: w,
                        got: len,
                    };
                    let fits = got == Err(*e) || (len != w && got == Err(size));
                    assert!(
                        fits,
                        "{name}: {what} into {len} words gave {got:?}, want {e:?}"
                    );
                    assert!(
                        dst.iter().all(|&x| x == 0xa5a5_a5a5_a5a5_a5a5),
                        "{name}: {what} wrote on error"
                    );
                }
                Ok(_) if len != w => {
                    assert_eq!(
                        got,
                        Err(Error::BufferSize {
                            expected: w,
                            got: len
                        }),
                        "{name}: {what} into {len} words"
                    );
                    assert!(
                        dst.iter().all(|&x| x == 0xa5a5_a5a5_a5a5_a5a5),
                        "{name}: {what} wrote on error"
                    );
                }
                Ok(ids) => {
                    assert_eq!(got, Ok(()), "{name}: {what}");
                    if bm.in_id_order() {
                        assert_eq!(dst, mask_of(ids, w), "{name}: {what} words");
                    } else {
                        assert_eq!(
                            ids_of_mask(bm, &dst),
                            *ids,
                            "{name}: {what} slots mapped to ids"
                        );
                    }
                }
            }
        }
    }

    /// The caller's boxes: the model's, free ids filled with the whole domain, cut short
    /// when `cut % 4 == 0` (ids past the slice are then missing).
    fn caller_boxes(&self, cut: u8) -> Vec<Aabb<D>> {
        let mut boxes: Vec<Aabb<D>> = self
            .model
            .iter()
            .map(|b| b.unwrap_or(*self.grid.domain()))
            .collect();
        if cut.is_multiple_of(4) {
            boxes.truncate(usize::from(cut / 4) % (boxes.len() + 1));
        }
        boxes
    }

    fn overlapping(&self, q: &Aabb<D>, boxes_pick: u8, stop: Option<usize>) {
        // Ids past a cut-short slice must be skipped.
        let boxes = self.caller_boxes(boxes_pick);
        let all = self.box_candidates(q).map(|ids| {
            ids.into_iter()
                .filter(|&id| boxes.get(id as usize).is_some_and(|b| b.intersects(q)))
                .collect::<Vec<_>>()
        });
        for (name, ix) in &self.subjects {
            let Some(bm) = ix.bm() else { continue };
            let got = bm.overlapping(q, &boxes, stop);
            let what = format!("for_each_overlapping({q:?}) over {} boxes", boxes.len());
            match (&got, &all) {
                (Ok(got), Ok(all)) if !bm.in_id_order() => {
                    check_unordered(name, &what, got, all, stop)
                }
                _ => {
                    let want = all
                        .as_ref()
                        .map(|all| expected_prefix(all, stop))
                        .map_err(|&e| e);
                    assert_eq!(got, want, "{name}: {what}");
                }
            }
        }
    }

    fn reorder(&mut self, cut: u8, poison: u8) {
        let mut boxes = self.caller_boxes(cut);
        if poison.is_multiple_of(4) && !boxes.is_empty() {
            let at = usize::from(poison / 4) % boxes.len();
            boxes[at].lo[0] = f32::NAN;
        }
        // The first live id, in increasing order, whose box is missing or bad.
        let mut problem = None;
        for (id, _) in self.live() {
            match boxes.get(id as usize) {
                None => {
                    problem = Some(Error::MissingBox {
                        id,
                        boxes: boxes.len(),
                    })
                }
                Some(b) => problem = self.grid.cover(b).err(),
            }
            if problem.is_some() {
                break;
            }
        }
        let before = self.snapshots();
        for (i, (name, ix)) in self.subjects.iter_mut().enumerate() {
            let curve = ix.bm().is_some_and(|b| !b.in_id_order());
            let Some(got) = ix.reorder(&boxes) else {
                continue;
            };
            let want = match problem {
                Some(e) if curve => Err(e),
                _ => Ok(()),
            };
            assert_eq!(got, want, "{name}: reorder with {} boxes", boxes.len());
            if got.is_err() || !curve {
                let now = if let Some(bm) = ix.bm() {
                    let (w, len) = bm.words();
                    Snapshot::Words(w, len)
                } else {
                    unreachable!("only BM indexes reorder")
                };
                assert!(
                    now == before[i],
                    "{name}: a failing or no-op reorder changed the index"
                );
            }
        }
    }

    fn apply(&mut self, op: &Op) {
        let grid = self.grid;
        let id_of = |v: u8, model_len: usize| match v {
            255 => u32::MAX,
            254 => 64,
            v => u32::from(v) % (model_len as u32 + 2),
        };
        match op {
            Op::Insert(b) => self.insert(resolve_box(&grid, b, 0), "insert"),
            Op::InsertMany(count, b, step) => {
                for i in 0..i32::from(*count % 80) {
                    self.insert(resolve_box(&grid, b, i * i32::from(*step)), "insert (many)");
                }
            }
            Op::Remove(id) => self.remove(id_of(*id, self.model.len())),
            Op::Move(id, b) => self.move_to(id_of(*id, self.model.len()), resolve_box(&grid, b, 0)),
            Op::Build(specs) => {
                self.build(specs.iter().map(|b| resolve_box(&grid, b, 0)).collect())
            }
            Op::BuildMany(count, b, step) => self.build(
                (0..i32::from(*count))
                    .map(|i| resolve_box(&grid, b, i * i32::from(*step)))
                    .collect(),
            ),
            Op::Clear => self.clear(),
            Op::Cell(c, stop) => self.cell(resolve_cell(&grid, c), stop_of(*stop)),
            Op::Box(b, stop) => self.query_box(&resolve_box(&grid, b, 0), stop_of(*stop)),
            Op::CellsOf(id) => {
                let id = id_of(*id, self.model.len());
                let want = match self.model.get(id as usize) {
                    Some(Some(b)) => Ok(self.range(b)),
                    _ => Err(Error::UnknownId { id }),
                };
                for (name, ix) in &self.subjects {
                    assert_eq!(ix.cells_of(id), want, "{name}: cells_of({id})");
                }
            }
            Op::Reorder(cut, poison) => self.reorder(*cut, *poison),
            Op::Validate => {}
            Op::Pairs(stop) => self.pairs(stop_of(*stop)),
            Op::CellMask(c, len) => self.cell_mask(resolve_cell(&grid, c), *len),
            Op::BoxMask(b, len) => self.box_mask(&resolve_box(&grid, b, 0), *len),
            Op::Overlapping(b, pick, stop) => {
                self.overlapping(&resolve_box(&grid, b, 0), *pick, stop_of(*stop))
            }
        }
    }
}

fn fixed_bm<const D: usize, const W: usize, const SW: usize, const IW: usize>(
    grid: Grid<D>,
    options: Options,
    k: AnyKernel,
) -> Box<dyn Subject<D>> {
    let storage = ArrayStorage::<D, S, W, SW, IW>::new();
    let bm = BinaryMasks::with_options(grid, storage, options).expect("fits");
    Box::new(bm.with_kernel(k))
}

fn run<const D: usize>(input: &Input) {
    let grid = grid_of::<D>(input);

    let opts = input.options.map(options_of);
    let (k0, k1, k2) = (
        kernel(input.kernels[0]),
        kernel(input.kernels[1]),
        kernel(input.kernels[2]),
    );
    let label = |what: &str, o: Options, k: AnyKernel| {
        let extra = match (o.summaries, o.curve_ids) {
            (false, false) => "",
            (true, false) => "+summaries",
            (false, true) => "+curve ids",
            (true, true) => "+summaries+curve ids",
        };
        format!("{what} ({:?}{extra}, {})", o.layout, k.backend())
    };

    // The caller's buffer: W words per mask, spare masks, garbage the index must clear.
    // Without summaries, half the time through `BufferStorage::new` (which has none).
    let w = [1, 2, 3, 4, 65, 130][usize::from(input.buffer_w) % 6];
    let shape = Shape {
        masks: opts[1].masks(&grid) + usize::from(input.buffer_spare % 4),
        words_per_mask: w,
        summaries: opts[1].summaries,
        id_map: opts[1].curve_ids,
    };
    let mut buf = vec![input.buffer_fill; shape.words()];
    let storage = if !shape.summaries && !shape.id_map && input.buffer_spare & 0x80 != 0 {
        BufferStorage::new(&mut buf, shape.masks)
    } else {
        BufferStorage::with_shape(&mut buf, shape)
    }
    .expect("exact buffer size");

    let mut subjects: Vec<(String, Box<dyn Subject<D> + '_>)> = Vec::new();
    let o = opts[0];
    let fixed: Box<dyn Subject<D>> = match (input.fixed_w2, o.summaries, o.curve_ids) {
        (false, false, false) => fixed_bm::<D, 1, 0, 0>(grid, o, k0),
        (false, true, false) => fixed_bm::<D, 1, 1, 0>(grid, o, k0),
        (false, false, true) => fixed_bm::<D, 1, 0, 1>(grid, o, k0),
        (false, true, true) => fixed_bm::<D, 1, 1, 1>(grid, o, k0),
        (true, false, false) => fixed_bm::<D, 2, 0, 0>(grid, o, k0),
        (true, true, false) => fixed_bm::<D, 2, 1, 0>(grid, o, k0),
        (true, false, true) => fixed_bm::<D, 2, 0, 2>(grid, o, k0),
        (true, true, true) => fixed_bm::<D, 2, 1, 2>(grid, o, k0),
    };
    let fixed_w = if input.fixed_w2 { 2 } else { 1 };
    subjects.push((label(&format!("BM fixed W={fixed_w}"), opts[0], k0), fixed));
    let bm = BinaryMasks::with_options(grid, storage, opts[1])
        .expect("fits")
        .with_kernel(k1);
    subjects.push((
        label(&format!("BM buffer W={w}"), opts[1], k1),
        Box::new(bm),
    ));
    let cap = usize::from(input.growable_capacity % 130);
    let grow = GrowableMasks::build_empty(grid, cap, opts[2], k2).expect("small capacity");
    subjects.push((
        label(&format!("GrowableMasks cap={cap}"), opts[2], k2),
        Box::new(grow),
    ));
    subjects.push((
        "SS".into(),
        Box::new(UniformGrid::new(grid).expect("small grid")),
    ));
    subjects.push((
        "RM".into(),
        Box::new(ResidencyMasks::new(grid).expect("small grid")),
    ));
    subjects.push(("brute force".into(), Box::new(BruteForce::new(grid))));

    let mut h = Harness {
        grid,
        model: Vec::new(),
        subjects,
    };
    h.check_state("creation");
    for (step, op) in input.ops.iter().take(64).enumerate() {
        h.apply(op);
        h.check_state(&format!("step {step} ({op:?})"));
    }
}

fuzz_target!(|input: Input| {
    if input.three_d {
        run::<3>(&input);
    } else {
        run::<2>(&input);
    }
});
