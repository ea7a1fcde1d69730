//! Hostile input to the core: arbitrary `f32` bit patterns (NaN with any payload, ±inf,
//! subnormals, -0.0, ±f32::MAX), extreme grids (1 slice, the per-axis limit and past it,
//! zero subdivisions, empty, NaN and huge domains), storage of every wrong size, capacity
//! overflow, unknown ids, out-of-range cells and wrong destination lengths.
//!
//! Never a panic; every error is one the documentation gives for that input (the right
//! variant, naming an axis, id or size that really is wrong); every call that succeeds
//! does what it says; and a failing call leaves the index unchanged, word for word (live
//! mask, masks and summaries). Also re-opens a buffer of garbage words with `open`: then
//! `validate` may fail, but no call may panic.

#![no_main]

use std::collections::BTreeMap;

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use slicemask::grid::MAX_SLICES_PER_AXIS;
use slicemask::storage::{ArrayStorage, BufferStorage, Shape, MAX_WORDS};
use slicemask::{Aabb, BinaryMasks, CellRange, Error, Grid, Layout, ObjectId, Options, MAX_DIMS};
use slicemask_fuzz::{
    box_problems, cell_problems, check_justified, ids_of_mask, lowest_free, mask_of, visit_box,
    visit_cell, visit_pairs, Subject, F,
};
use slicemask_simd::{AnyKernel, Backend};
use slicemask_std::GrowableMasks;

#[derive(Arbitrary, Debug, Clone, Copy)]
struct HBox {
    lo: [F; MAX_DIMS],
    hi: [F; MAX_DIMS],
}

impl HBox {
    fn resolve<const D: usize>(&self) -> Aabb<D> {
        Aabb::new(
            core::array::from_fn(|a| self.lo[a].value()),
            core::array::from_fn(|a| self.hi[a].value()),
        )
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Num {
    Small(u8),
    Raw(u32),
}

impl Num {
    fn value(self) -> u32 {
        match self {
            Num::Small(v) => u32::from(v),
            Num::Raw(v) => v,
        }
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum SliceSpec {
    Small(u8),
    AtLimit(u8),
    Huge(u64),
    Zero,
}

impl SliceSpec {
    fn value(self) -> usize {
        match self {
            SliceSpec::Small(v) => 1 + usize::from(v % 9),
            SliceSpec::AtLimit(v) => MAX_SLICES_PER_AXIS - 2 + usize::from(v % 5),
            SliceSpec::Huge(v) => v as usize,
            SliceSpec::Zero => 0,
        }
    }
}

/// How the storage is made: which kind, and how wrong its size is.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum StorageSpec {
    /// `BufferStorage::new(buf, masks)`: `w` words per mask, the mask count and the
    /// buffer length off by the deltas.
    Buffer {
        w: u8,
        masks_delta: i8,
        len_delta: i8,
        huge_masks: bool,
    },
    /// `BufferStorage::with_shape`.
    Shaped {
        w: u8,
        masks_delta: i8,
        len_delta: i8,
        summaries: bool,
        curve_ids: bool,
    },
    /// `ArrayStorage` with 4 masks per axis, W = 1, with or without summaries.
    Array { summaries: bool },
    /// `GrowableMasks::build_empty` with this capacity.
    Growable { capacity: u64, huge: bool },
}

#[derive(Arbitrary, Debug, Clone)]
enum HOp {
    Insert(HBox),
    Remove(Num),
    Move(Num, HBox),
    Build(Vec<HBox>),
    BuildRepeat(u16, HBox),
    Clear,
    Cell([Num; MAX_DIMS], u8),
    CellMask([Num; MAX_DIMS], u16),
    Box(HBox, u8),
    BoxMask(HBox, u16),
    Overlapping(HBox, Vec<HBox>),
    CellsOf(Num),
    Pairs(u8),
    SliceMask(u8, Num),
    Reserve(u64, bool),
    Report,
    GridHelpers([Num; MAX_DIMS], F),
    Sizes(u64, u64, bool),
}

#[derive(Arbitrary, Debug)]
struct Input {
    dims: u8,
    domain_lo: [F; MAX_DIMS],
    domain_hi: [F; MAX_DIMS],
    slices: [SliceSpec; MAX_DIMS],
    uniform: bool,
    layout_prefix: bool,
    storage: StorageSpec,
    /// Re-open garbage words with `open` instead of a fresh index.
    garbage: Option<u64>,
    /// Edits of the garbage words that know the storage layout (live mask, then the
    /// masks, `w` words each): the near-valid damage a blind fill rarely makes.
    edits: Vec<WordEdit>,
    kernel: u8,
    ops: Vec<HOp>,
}

impl Input {
    /// The edits, only for a re-opened (garbage) buffer: a fresh index starts clean.
    fn edits(&self) -> &[WordEdit] {
        if self.garbage.is_some() {
            &self.edits
        } else {
            &[]
        }
    }
}

/// One structure-aware change to a re-opened buffer (see [`damage`]).
#[derive(Arbitrary, Debug, Clone, Copy)]
enum WordEdit {
    /// Sets word `word` of the live mask.
    Live { word: u8, value: u64 },
    /// Sets word `word` of mask `mask`.
    Mask { mask: u16, word: u8, value: u64 },
    /// Mask `mask` holds every live object (an object in a slice it does not touch, or,
    /// in the prefix/suffix layout, a broken monotone run).
    MaskIsLive { mask: u16 },
    /// Mask `mask` holds nothing (a live object missing from a slice: a gap in its run).
    ClearMask { mask: u16 },
    /// Flips one bit anywhere.
    Flip { bit: u32 },
}

/// Fills `buf` with `fill`, then applies `edits` with the layout of `w` words per mask
/// (the live mask first, then the masks, then whatever follows).
fn damage(buf: &mut [u64], fill: u64, w: usize, edits: &[WordEdit]) {
    buf.fill(fill);
    if w == 0 || buf.len() < w {
        return;
    }
    let masks = buf.len() / w - 1;
    let live: Vec<u64> = buf[..w].to_vec();
    let mask = |m: u16| w * (1 + usize::from(m) % masks.max(1));
    for edit in edits {
        match *edit {
            WordEdit::Live { word, value } => buf[usize::from(word) % w] = value,
            WordEdit::Mask { .. } | WordEdit::MaskIsLive { .. } | WordEdit::ClearMask { .. }
                if masks == 0 => {}
            WordEdit::Mask {
                mask: m,
                word,
                value,
            } => {
                buf[mask(m) + usize::from(word) % w] = value;
            }
            WordEdit::MaskIsLive { mask: m } => {
                let start = mask(m);
                buf[start..start + w].copy_from_slice(&live);
            }
            WordEdit::ClearMask { mask: m } => {
                let start = mask(m);
                buf[start..start + w].fill(0);
            }
            WordEdit::Flip { bit } => {
                let bit = bit as usize % (64 * buf.len());
                buf[bit / 64] ^= 1 << (bit % 64);
            }
        }
    }
}

/// Buffers larger than this (in words) are not made.
const MAX_BUFFER: usize = 1 << 20;

fn grid_problems<const D: usize>(domain: &Aabb<D>, slices: &[usize; D]) -> Vec<Error> {
    let mut out = Vec::new();
    for axis in 0..D {
        let (lo, hi) = (domain.lo[axis], domain.hi[axis]);
        if !lo.is_finite() || !hi.is_finite() || lo >= hi {
            out.push(Error::EmptyDomain { axis });
        }
    }
    for (axis, &m) in slices.iter().enumerate() {
        if m == 0 {
            out.push(Error::ZeroSubdivisions { axis });
        }
        if m > MAX_SLICES_PER_AXIS {
            out.push(Error::TooManySubdivisions {
                axis,
                requested: m,
                max: MAX_SLICES_PER_AXIS,
            });
        }
    }
    out
}

/// The error opening storage of `room` masks (and `summary_len` summary words) for `grid`
/// with `options` must give, if any: the first axis that does not fit, or missing summaries.
fn open_problem<const D: usize>(
    grid: &Grid<D>,
    options: Options,
    w: usize,
    room: usize,
    summary_len: usize,
    id_len: usize,
) -> Option<Error> {
    let mut used = 0usize;
    for (axis, &m) in grid.slices().iter().enumerate() {
        let needed = options.masks_per_axis(m);
        let left = room - used;
        if needed > left {
            return Some(Error::TooManySubdivisions {
                axis,
                requested: m as usize,
                max: left * m as usize / needed,
            });
        }
        used += needed;
    }
    let summary_words = if options.summaries {
        w.div_ceil(64) * used
    } else {
        0
    };
    if summary_len < summary_words {
        return Some(Error::SummaryWords {
            needed: summary_words,
            got: summary_len,
        });
    }
    let id_words = if options.curve_ids { 64 * w } else { 0 };
    (id_len < id_words).then_some(Error::IdMapWords {
        needed: id_words,
        got: id_len,
    })
}

fn check_open<T: std::fmt::Debug>(what: &str, got: &Result<T, Error>, want: Option<Error>) {
    match (got, want) {
        (Ok(_), None) => {}
        (Err(e), Some(w)) if *e == w => {}
        _ => panic!("{what}: got {got:?}, want {want:?}"),
    }
}

fn adjust(base: usize, delta: i8) -> usize {
    base.saturating_add_signed(isize::from(delta))
}

/// The state of an index under test, and what the harness knows about it.
struct State<'a, const D: usize> {
    grid: Grid<D>,
    ix: Box<dyn Subject<D> + 'a>,
    /// Whether the words are a valid index (not garbage), so results can be predicted.
    valid: bool,
    /// The cell range of every live object, while `valid`.
    model: BTreeMap<ObjectId, CellRange<D>>,
}

impl<const D: usize> State<'_, D> {
    fn words(&self) -> (Vec<u64>, usize) {
        self.ix.bm().expect("a BM index").words()
    }

    fn capacity(&self) -> usize {
        self.ix.bm().expect("a BM index").capacity()
    }

    fn w(&self) -> usize {
        self.ix.bm().expect("a BM index").words_per_mask()
    }

    /// Whether `id` is live: while the words are a valid index, as the model says; on
    /// garbage words, as the index answers. (Not the live mask's bit `id`: with curve ids
    /// the live mask is by slot, and a live slot 25 need not hold id 25.)
    fn live(&self, id: ObjectId) -> bool {
        if self.valid {
            return self.model.contains_key(&id);
        }
        self.ix.bm().expect("a BM index").contains(id)
    }

    /// Whether oracle checks over every object are cheap enough to run.
    fn cheap(&self) -> bool {
        self.model.len() * self.grid.total_slices() <= 200_000
    }

    fn after(&mut self, what: &str, before: &(Vec<u64>, usize), failed: bool) {
        if failed {
            assert!(
                self.words() == *before,
                "a failing {what} changed the index"
            );
        }
        let bm = self.ix.bm().expect("a BM index");
        let live: usize = bm.live_mask().iter().map(|w| w.count_ones() as usize).sum();
        assert_eq!(
            live,
            self.ix.len(),
            "{what}: len() disagrees with the live mask"
        );
        if self.valid {
            if let Err(e) = bm.validate() {
                panic!("{what} broke a valid index: {e}");
            }
            assert_eq!(self.ix.len(), self.model.len(), "{what}: len");
            if self.cheap() {
                for (&id, range) in &self.model {
                    assert_eq!(self.ix.cells_of(id), Ok(*range), "{what}: cells_of({id})");
                }
            }
        } else if bm.validate().is_ok() {
            // Garbage that happens to be consistent (or that `clear`/`build` replaced):
            // from here on, predictable.
            self.valid = true;
            self.model = bm
                .ids()
                .into_iter()
                .map(|id| (id, self.ix.cells_of(id).expect("a live id has cells")))
                .collect();
        }
    }

    fn apply(&mut self, op: &HOp) {
        let grid = self.grid;
        let before = self.words();
        match op {
            HOp::Insert(b) => {
                let b = b.resolve::<D>();
                let mut problems = box_problems(&grid, &b);
                let free = lowest_free(&self.ix.bm().expect("BM").live_mask());
                if free.is_none() && self.ix.fixed_capacity().is_some() {
                    problems.push(Error::CapacityExhausted {
                        capacity: self.capacity(),
                    });
                }
                let lowest_id = {
                    let bm = self.ix.bm().expect("BM");
                    (0..bm.capacity() as ObjectId).find(|&id| !bm.contains(id))
                };
                let got = self.ix.insert(&b);
                // Garbage words may hold an id map that names no free id for a free slot:
                // the typed error for that is `CorruptIdMap` (never a duplicate id).
                let corrupt_map = !self.valid && matches!(got, Err(Error::CorruptIdMap));
                if !corrupt_map {
                    check_justified(&format_args!("insert({b:?})"), &got, &problems);
                }
                if let (Ok(id), true) = (got, self.valid) {
                    if let Some(free) = lowest_id {
                        assert_eq!(id, free, "insert must take the lowest free id");
                    }
                    let range = grid.cover(&b).expect("valid box");
                    assert_eq!(self.ix.cells_of(id), Ok(range), "cells_of the new object");
                    self.model.insert(id, range);
                }
                self.after("insert", &before, got.is_err());
            }
            HOp::Remove(id) => {
                let id = id.value();
                let live = self.live(id);
                let got = self.ix.remove(id);
                let problems = if live {
                    vec![]
                } else {
                    vec![Error::UnknownId { id }]
                };
                check_justified(&format_args!("remove({id})"), &got, &problems);
                if got.is_ok() {
                    assert!(
                        !self.ix.bm().expect("BM").contains(id),
                        "removed id still live"
                    );
                    self.model.remove(&id);
                }
                self.after("remove", &before, got.is_err());
            }
            HOp::Move(id, b) => {
                let (id, b) = (id.value(), b.resolve::<D>());
                let mut problems = box_problems(&grid, &b);
                if !self.live(id) {
                    problems.push(Error::UnknownId { id });
                }
                let got = self.ix.move_to(id, &b);
                check_justified(&format_args!("move_to({id}, {b:?})"), &got, &problems);
                if let (Ok(()), true) = (got, self.valid) {
                    let range = grid.cover(&b).expect("valid box");
                    assert_eq!(self.ix.cells_of(id), Ok(range), "cells_of the moved object");
                    self.model.insert(id, range);
                }
                self.after("move", &before, got.is_err());
            }
            HOp::Build(boxes) => {
                let boxes: Vec<Aabb<D>> = boxes.iter().map(HBox::resolve).collect();
                self.build(&boxes, &before);
            }
            HOp::BuildRepeat(n, b) => {
                // Past the capacity of W = 1 and of small buffers, but cheap on huge grids.
                let limit = if grid.total_slices() > 10_000 {
                    70
                } else {
                    300
                };
                let boxes = vec![b.resolve::<D>(); usize::from(*n) % limit];
                self.build(&boxes, &before);
            }
            HOp::Clear => {
                self.ix.clear();
                assert!(self.ix.is_empty(), "clear left objects");
                self.model.clear();
                self.after("clear", &before, false);
            }
            HOp::Cell(cell, stop) => self.cell(cell.map(Num::value), *stop),
            HOp::CellMask(cell, len) => {
                let cell: [u32; D] = core::array::from_fn(|a| cell[a].value());
                self.check_mask_into(
                    ("cell_mask_into", "cell_candidates"),
                    &format_args!("{cell:?}"),
                    cell_problems(&grid, cell),
                    *len,
                    |dst| self.ix.bm().expect("BM").cell_mask_into(cell, dst),
                    || {
                        let bm = self.ix.bm().expect("BM");
                        bm.cell_candidates(cell).expect("valid")
                    },
                );
                self.after("cell_mask_into", &before, true);
            }
            HOp::Box(q, stop) => self.query_box(&q.resolve::<D>(), *stop),
            HOp::BoxMask(q, len) => {
                let q = q.resolve::<D>();
                self.check_mask_into(
                    ("box_mask_into", "visit_box"),
                    &format_args!("{q:?}"),
                    box_problems(&grid, &q),
                    *len,
                    |dst| self.ix.bm().expect("BM").box_mask_into(&q, dst),
                    || visit_box(self.ix.as_ref(), &q, None).expect("valid").0,
                );
                self.after("box_mask_into", &before, true);
            }
            HOp::Overlapping(q, boxes) => {
                let q = q.resolve::<D>();
                let boxes: Vec<Aabb<D>> = boxes.iter().map(HBox::resolve).collect();
                let got = self.ix.bm().expect("BM").overlapping(&q, &boxes, None);
                check_justified(
                    &format_args!("for_each_overlapping({q:?})"),
                    &got,
                    &box_problems(&grid, &q),
                );
                if let Ok((mut ids, _)) = got {
                    let cands = visit_box(self.ix.as_ref(), &q, None).expect("valid").0;
                    let mut want: Vec<ObjectId> = cands
                        .into_iter()
                        .filter(|&id| boxes.get(id as usize).is_some_and(|b| b.intersects(&q)))
                        .collect();
                    ids.sort_unstable();
                    want.sort_unstable();
                    assert_eq!(ids, want, "for_each_overlapping vs visit_box + intersects");
                }
                self.after("for_each_overlapping", &before, true);
            }
            HOp::CellsOf(id) => {
                let id = id.value();
                let got = self.ix.cells_of(id);
                let problems = if self.live(id) {
                    vec![]
                } else {
                    vec![Error::UnknownId { id }]
                };
                check_justified(&format_args!("cells_of({id})"), &got, &problems);
                if let Ok(r) = got {
                    let m = grid.slices();
                    assert!(
                        (0..D).all(|a| r.lo[a] <= r.hi[a] && r.hi[a] < m[a]),
                        "cells_of({id}) = {r:?}"
                    );
                    if self.valid {
                        assert_eq!(Some(&r), self.model.get(&id), "cells_of({id}) vs the model");
                    }
                }
                self.after("cells_of", &before, true);
            }
            HOp::Pairs(stop) => {
                if self.ix.len() <= 400 {
                    let stop = early_stop(*stop);
                    let (pairs, flow) = visit_pairs(self.ix.as_ref(), stop);
                    let ordered = self.ix.bm().expect("BM").in_id_order();
                    assert!(
                        !ordered || pairs.windows(2).all(|p| p[0] < p[1]),
                        "pairs not increasing: {pairs:?}"
                    );
                    let fine = |&(a, b): &(ObjectId, ObjectId)| {
                        a < b && (!self.valid || self.live(a) && self.live(b))
                    };
                    assert!(pairs.iter().all(fine), "bad pair in {pairs:?}");
                    let count = self.ix.bm().expect("BM").count_pairs();
                    match stop {
                        Some(n) if count >= n => {
                            assert!(pairs.len() == n && flow.is_break(), "early stop")
                        }
                        _ => assert!(
                            pairs.len() == count && flow.is_continue(),
                            "count_pairs {count} vs {pairs:?}"
                        ),
                    }
                }
                self.after("pairs", &before, true);
            }
            HOp::SliceMask(axis, s) => {
                let (axis, s) = (usize::from(*axis % 5), s.value());
                let bm = self.ix.bm().expect("BM");
                let got = bm.slice_mask(axis, s);
                let exists =
                    axis < D && s < grid.slices()[axis] && bm.options().layout == Layout::Slices;
                assert_eq!(got.is_some(), exists, "slice_mask({axis}, {s})");
                if let Some(mask) = got {
                    assert_eq!(mask.len(), self.w(), "slice_mask length");
                }
                self.after("slice_mask", &before, true);
            }
            HOp::Reserve(cap, huge) => {
                let cap = if *huge {
                    *cap as usize
                } else {
                    (*cap % 5000) as usize
                };
                if cap > 64 * MAX_WORDS || cap <= 1 << 16 {
                    let old_capacity = self.capacity();
                    if let Some(got) = self.ix.reserve(cap) {
                        let problems = if cap > 64 * MAX_WORDS {
                            vec![Error::CapacityExhausted {
                                capacity: 64 * MAX_WORDS,
                            }]
                        } else {
                            vec![]
                        };
                        check_justified(&format_args!("reserve({cap})"), &got, &problems);
                        if got.is_ok() {
                            assert!(self.capacity() >= cap.max(old_capacity), "reserve({cap})");
                            let (old_live, new_live) = (
                                before.0[..old_capacity / 64].to_vec(),
                                self.ix.bm().expect("BM").live_mask(),
                            );
                            assert_eq!(
                                &new_live[..old_live.len()],
                                &old_live[..],
                                "reserve changed the live ids"
                            );
                        }
                        self.after("reserve", &before, got.is_err());
                    }
                }
            }
            HOp::Report => {
                let r = self.ix.bm().expect("BM").memory_report();
                assert_eq!(r.objects, self.ix.len(), "memory_report().objects");
                assert_eq!(r.cells, grid.cell_count(), "memory_report().cells");
                assert_eq!(r.dims, D, "memory_report().dims");
                self.after("memory_report", &before, true);
            }
            HOp::GridHelpers(cell, x) => {
                let cell: [u32; D] = core::array::from_fn(|a| cell[a].value() % grid.slices()[a]);
                let b = grid.cell_box(cell);
                let finite = b.lo.iter().chain(&b.hi).all(|v| v.is_finite());
                assert!(
                    finite && (0..D).all(|a| b.lo[a] <= b.hi[a]),
                    "cell_box({cell:?}) = {b:?}"
                );
                if let Some(count) = grid.checked_cell_count() {
                    assert!(grid.cell_index(cell) < count, "cell_index({cell:?})");
                }
                let x = x.value();
                if x.is_finite() {
                    for axis in 0..D {
                        assert!(
                            grid.slice_of(axis, x) < grid.slices()[axis],
                            "slice_of({axis}, {x})"
                        );
                    }
                }
            }
            HOp::Sizes(masks, capacity, summaries) => {
                // The size helpers, wherever the true answer fits in a usize.
                let (masks, capacity) = (*masks as usize, *capacity as usize);
                let w = capacity.div_ceil(64) as u128;
                let want = w * (masks as u128 + 1);
                if want <= usize::MAX as u128 {
                    assert_eq!(
                        BufferStorage::words_needed(masks, capacity) as u128,
                        want,
                        "words_needed({masks}, {capacity})"
                    );
                }
                let shape = Shape {
                    masks,
                    words_per_mask: w as usize,
                    summaries: *summaries,
                    id_map: false,
                };
                let sw = if *summaries { w.div_ceil(64) } else { 0 };
                let want = w * (1 + masks as u128) + sw * masks as u128;
                if want <= usize::MAX as u128 {
                    assert_eq!(shape.words() as u128, want, "{shape:?}.words()");
                }
            }
        }
    }

    /// A `*_mask_into` call (`name`, on `what`) into a buffer of `dst_len(pick)` words: an
    /// error only for a reason in `problems` or a wrong length, the buffer then untouched;
    /// otherwise (with a valid model) the mask holds exactly the ids `want` gives (what
    /// `want_from` answers), and in id order exactly their words.
    fn check_mask_into<T: std::fmt::Debug>(
        &self,
        (name, want_from): (&str, &str),
        what: &dyn std::fmt::Display,
        mut problems: Vec<Error>,
        pick: u16,
        mask_into: impl FnOnce(&mut [u64]) -> Result<T, Error>,
        want: impl FnOnce() -> Vec<ObjectId>,
    ) {
        const UNWRITTEN: u64 = 0x5555_5555_5555_5555;
        let (w, len) = (self.w(), self.dst_len(pick));
        if len != w {
            problems.push(Error::BufferSize {
                expected: w,
                got: len,
            });
        }
        let mut dst = vec![UNWRITTEN; len];
        let got = mask_into(&mut dst);
        check_justified(
            &format_args!("{name}({what}, {len} words)"),
            &got,
            &problems,
        );
        if got.is_err() {
            assert!(dst.iter().all(|&x| x == UNWRITTEN), "wrote on error");
        } else if self.valid {
            let bm = self.ix.bm().expect("BM");
            let mut want = want();
            want.sort_unstable();
            assert_eq!(ids_of_mask(bm, &dst), want, "{name} vs {want_from}");
            if bm.in_id_order() {
                assert_eq!(dst, mask_of(&want, w), "{name} words");
            }
        }
    }

    fn dst_len(&self, pick: u16) -> usize {
        let w = self.w();
        match pick % 6 {
            0 => 0,
            1 => w - 1,
            2 => w + 1,
            3 => usize::from(pick / 6),
            _ => w,
        }
    }

    fn build(&mut self, boxes: &[Aabb<D>], before: &(Vec<u64>, usize)) {
        let grid = self.grid;
        let mut problems: Vec<Error> = boxes.iter().flat_map(|b| box_problems(&grid, b)).collect();
        if self.ix.fixed_capacity().is_some() && boxes.len() > self.capacity() {
            problems.push(Error::CapacityExhausted {
                capacity: self.capacity(),
            });
        }
        let got = self.ix.build(boxes);
        check_justified(
            &format_args!("build of {} boxes", boxes.len()),
            &got,
            &problems,
        );
        if got.is_ok() {
            assert_eq!(self.ix.len(), boxes.len(), "len after build");
            let ids = self.ix.bm().expect("BM").ids();
            assert!(
                ids.iter().copied().eq(0..boxes.len() as ObjectId),
                "build ids {ids:?}"
            );
            self.valid = true;
            self.model = boxes
                .iter()
                .enumerate()
                .map(|(i, b)| (i as ObjectId, grid.cover(b).expect("valid box")))
                .collect();
        }
        self.after("build", before, got.is_err());
    }

    /// Candidates of live objects whose range passes `keep`, from the model.
    fn oracle(&self, keep: impl Fn(&CellRange<D>) -> bool) -> Option<Vec<ObjectId>> {
        (self.valid && self.cheap()).then(|| {
            self.model
                .iter()
                .filter(|(_, r)| keep(r))
                .map(|(&id, _)| id)
                .collect()
        })
    }

    /// The checks every query answer passes: `all` (ids as visited) increasing where BM
    /// promises id order, count and any agreeing with it, an early stop after `stop` ids
    /// giving a prefix (a subset when unordered), and the model's answer (objects whose
    /// cells `keep` accepts) where it is cheap. Returns `all` sorted.
    fn check_answer(
        &self,
        what: &str,
        mut all: Vec<ObjectId>,
        (count, any): (Result<usize, Error>, Result<bool, Error>),
        early: &(Vec<ObjectId>, std::ops::ControlFlow<()>),
        stop: Option<usize>,
        keep: impl Fn(&CellRange<D>) -> bool,
    ) -> Vec<ObjectId> {
        let ordered = self.ix.bm().expect("BM").in_id_order();
        assert!(
            !ordered || all.windows(2).all(|p| p[0] < p[1]),
            "{what}: not in increasing order"
        );
        assert_eq!(count, Ok(all.len()), "{what}: count");
        assert_eq!(any, Ok(!all.is_empty()), "{what}: any");
        all.sort_unstable();
        if ordered {
            assert_eq!(
                *early,
                slicemask_fuzz::expected_prefix(&all, stop),
                "{what}: early stop"
            );
        } else if self.valid {
            slicemask_fuzz::check_unordered("BM", what, early, &all, stop);
        }
        if let Some(want) = self.oracle(keep) {
            assert_eq!(all, want, "{what}: against the model");
        }
        all
    }

    fn cell(&mut self, cell: [u32; MAX_DIMS], stop: u8) {
        let cell: [u32; D] = core::array::from_fn(|a| cell[a]);
        let grid = self.grid;
        let before = self.words();
        let problems = cell_problems(&grid, cell);
        let stop = early_stop(stop);
        let bm = self.ix.bm().expect("BM");
        let what = format!("cell {cell:?}");
        let visited = visit_cell(self.ix.as_ref(), cell, None);
        let counted = (bm.count_in_cell(cell), bm.any_in_cell(cell));
        check_query_justified("cell", &what, &visited, &counted, &problems);
        check_justified(
            &format_args!("cell_candidates({what})"),
            &bm.cell_candidates(cell),
            &problems,
        );
        if let Ok((all, _)) = visited {
            let mut cands = bm.cell_candidates(cell).expect("valid cell");
            cands.sort_unstable();
            let early = visit_cell(self.ix.as_ref(), cell, stop).expect("valid cell");
            let counted = (bm.count_in_cell(cell), bm.any_in_cell(cell));
            let all = self.check_answer(&what, all, counted, &early, stop, |r| r.contains(cell));
            assert_eq!(cands, all, "{what}: candidates");
        }
        self.after("cell query", &before, true);
    }

    fn query_box(&mut self, q: &Aabb<D>, stop: u8) {
        let grid = self.grid;
        let before = self.words();
        let problems = box_problems(&grid, q);
        let stop = early_stop(stop);
        let bm = self.ix.bm().expect("BM");
        let what = format!("box {q:?}");
        let visited = visit_box(self.ix.as_ref(), q, None);
        let counted = (bm.count_in_box(q), bm.any_in_box(q));
        check_query_justified("box", &what, &visited, &counted, &problems);
        let cover = grid.cover(q);
        check_justified(&format_args!("cover({what})"), &cover, &problems);
        if let (Ok((all, _)), Ok(range)) = (visited, cover) {
            let m = grid.slices();
            assert!(
                (0..D).all(|a| range.lo[a] <= range.hi[a] && range.hi[a] < m[a]),
                "cover = {range:?}"
            );
            let early = visit_box(self.ix.as_ref(), q, stop).expect("valid box");
            let counted = (bm.count_in_box(q), bm.any_in_box(q));
            self.check_answer(&what, all, counted, &early, stop, |r| r.overlaps(&range));
        }
        self.after("box query", &before, true);
    }
}

/// The early stop a fuzzed byte asks for: after `stop % 8` ids, or none for 0.
fn early_stop(stop: u8) -> Option<usize> {
    (!stop.is_multiple_of(8)).then_some(usize::from(stop % 8))
}

/// `visit_{kind}`, `count_in_{kind}` and `any_in_{kind}` of the query `what` each fail only
/// with one of `problems` (or succeed where there is none).
fn check_query_justified(
    kind: &str,
    what: &str,
    visited: &Result<(Vec<ObjectId>, std::ops::ControlFlow<()>), Error>,
    (count, any): &(Result<usize, Error>, Result<bool, Error>),
    problems: &[Error],
) {
    check_justified(&format_args!("visit_{kind}({what})"), visited, problems);
    check_justified(&format_args!("count_in_{kind}({what})"), count, problems);
    check_justified(&format_args!("any_in_{kind}({what})"), any, problems);
}

fn kernel(pick: u8) -> AnyKernel {
    let available: Vec<Backend> = Backend::available().collect();
    AnyKernel::new(available[usize::from(pick) % available.len()]).expect("available")
}

/// Curve ids on every dimension (1-D grids once overflowed the Morton key: see
/// tests/tests/fuzz_regressions.rs, curve_ids_on_a_one_dimensional_grid).
fn curve_ok<const D: usize>(on: bool) -> bool {
    on
}

fn run<const D: usize>(input: &Input) {
    let domain = Aabb::<D>::new(
        core::array::from_fn(|a| input.domain_lo[a].value()),
        core::array::from_fn(|a| input.domain_hi[a].value()),
    );
    let slices: [usize; D] = if input.uniform {
        [input.slices[0].value(); D]
    } else {
        core::array::from_fn(|a| input.slices[a].value())
    };
    let problems = grid_problems(&domain, &slices);
    let got = if input.uniform {
        Grid::uniform(domain, slices[0])
    } else {
        Grid::new(domain, slices)
    };
    check_justified(
        &format_args!("Grid::new({domain:?}, {slices:?})"),
        &got,
        &problems,
    );
    let Ok(grid) = got else { return };
    assert_eq!(grid.slices().map(|m| m as usize), slices, "Grid::slices");
    assert_eq!(
        grid.total_slices(),
        slices.iter().sum::<usize>(),
        "total_slices"
    );
    let want = slices
        .iter()
        .map(|&m| m as u128)
        .try_fold(1u128, |n, m| n.checked_mul(m));
    let want = want.and_then(|n| u64::try_from(n).ok());
    assert_eq!(grid.checked_cell_count(), want, "checked_cell_count");
    assert_eq!(grid.cell_count(), want.unwrap_or(u64::MAX), "cell_count");

    let layout = if input.layout_prefix {
        Layout::PrefixSuffix
    } else {
        Layout::Slices
    };
    let k = kernel(input.kernel);
    let needed = Options::PLAIN.with_layout(layout).masks(&grid);
    let mut buf: Vec<u64>;
    let ix: Box<dyn Subject<D> + '_> = match input.storage {
        StorageSpec::Buffer {
            w,
            masks_delta,
            len_delta,
            huge_masks,
        } => {
            let w = 1 + usize::from(w % 3);
            let masks = if huge_masks {
                usize::MAX - w
            } else {
                adjust(needed, masks_delta)
            };
            let len = adjust(w.saturating_mul(masks.saturating_add(1)), len_delta);
            if len > MAX_BUFFER {
                return;
            }
            buf = vec![0; len];
            let per = masks.saturating_add(1);
            damage(
                &mut buf,
                input.garbage.unwrap_or(0),
                len / per,
                input.edits(),
            );
            let ok = len > 0 && len.is_multiple_of(per) && len / per <= MAX_WORDS;
            let want = (!ok).then_some(Error::BufferNotMultiple {
                unit: per,
                got: len,
            });
            let storage = BufferStorage::new(&mut buf, masks);
            check_open(
                &format!("BufferStorage::new({len} words, {masks} masks)"),
                &storage,
                want,
            );
            let Ok(storage) = storage else { return };
            let options = Options::PLAIN.with_layout(layout);
            let w = len / per;
            let want = open_problem(&grid, options, w, masks, 0, 0);
            let Some(bm) = open_or_new(grid, storage, options, input.garbage.is_some(), want)
            else {
                return;
            };
            Box::new(bm.with_kernel(k))
        }
        StorageSpec::Shaped {
            w,
            masks_delta,
            len_delta,
            summaries,
            curve_ids,
        } => {
            let w = [1, 2, 64, 65][usize::from(w % 4)];
            let masks = adjust(
                Options::PLAIN
                    .with_layout(layout)
                    .with_summaries(summaries)
                    .masks(&grid),
                masks_delta,
            );
            let curve_ids = curve_ok::<D>(curve_ids);
            let shape = Shape {
                masks,
                words_per_mask: w,
                summaries,
                id_map: curve_ids,
            };
            let len = adjust(shape.words(), len_delta);
            if len > MAX_BUFFER {
                return;
            }
            buf = vec![0; len];
            damage(&mut buf, input.garbage.unwrap_or(0), w, input.edits());
            let want = (len != shape.words()).then_some(Error::BufferSize {
                expected: shape.words(),
                got: len,
            });
            let storage = BufferStorage::with_shape(&mut buf, shape);
            check_open(
                &format!("BufferStorage::with_shape({len} words, {shape:?})"),
                &storage,
                want,
            );
            let Ok(storage) = storage else { return };
            // The storage's id map and the options' curve ids may disagree (then the map is
            // missing, or unused).
            let options = Options::PLAIN
                .with_layout(layout)
                .with_summaries(summaries)
                .with_curve_ids(curve_ok::<D>(curve_ids != input.uniform));
            let sw = shape.summary_words_per_mask() * masks;
            let want = open_problem(&grid, options, w, masks, sw, shape.id_map_words());
            let Some(bm) = open_or_new(grid, storage, options, input.garbage.is_some(), want)
            else {
                return;
            };
            Box::new(bm.with_kernel(k))
        }
        StorageSpec::Array { summaries } => {
            let options = Options::PLAIN.with_layout(layout).with_summaries(summaries);
            let want = open_problem(
                &grid,
                options,
                1,
                4 * D,
                if summaries { 4 * D } else { 0 },
                0,
            );
            if summaries {
                let storage = ArrayStorage::<D, 4, 1, 1>::new();
                let got = BinaryMasks::with_options(grid, storage, options);
                check_open(
                    "BinaryMasks::with_options(ArrayStorage<4, 1, 1>)",
                    &got,
                    want,
                );
                let Ok(bm) = got else { return };
                Box::new(bm.with_kernel(k))
            } else {
                let storage = ArrayStorage::<D, 4, 1>::new();
                let got = BinaryMasks::with_options(grid, storage, options);
                check_open("BinaryMasks::with_options(ArrayStorage<4, 1>)", &got, want);
                let Ok(bm) = got else { return };
                Box::new(bm.with_kernel(k))
            }
        }
        StorageSpec::Growable { capacity, huge } => {
            let capacity = if huge {
                capacity as usize
            } else {
                (capacity % 1000) as usize
            };
            let options = Options::PLAIN
                .with_layout(layout)
                .with_summaries(capacity % 2 == 1)
                .with_curve_ids(curve_ok::<D>(capacity % 4 >= 2));
            if capacity > 64 * MAX_WORDS {
                let got = GrowableMasks::build_empty(grid, capacity, options, k);
                let want = Some(Error::CapacityExhausted {
                    capacity: 64 * MAX_WORDS,
                });
                check_open(
                    &format!("GrowableMasks::build_empty(capacity {capacity})"),
                    &got,
                    want,
                );
                return;
            }
            if capacity.div_ceil(64).max(1) * (options.masks(&grid) + 1) > MAX_BUFFER {
                return;
            }
            let got = GrowableMasks::build_empty(grid, capacity, options, k);
            check_open(
                &format!("GrowableMasks::build_empty(capacity {capacity})"),
                &got,
                None,
            );
            let Ok(g) = got else { return };
            assert!(g.capacity() >= capacity, "GrowableMasks capacity");
            Box::new(g)
        }
    };

    let valid = ix.bm().expect("BM").validate().is_ok();
    if input.garbage.is_none()
        || matches!(
            input.storage,
            StorageSpec::Array { .. } | StorageSpec::Growable { .. }
        )
    {
        assert!(valid, "a new index does not validate");
        assert!(ix.is_empty(), "a new index is not empty");
    }
    let mut state = State {
        grid,
        ix,
        valid: false,
        model: BTreeMap::new(),
    };
    let words = state.words();
    state.after("creation", &words, false);
    // Huge grids make every step cost O(masks): fewer steps there keep the target fast.
    let steps = if grid.total_slices() > 10_000 { 12 } else { 48 };
    for op in input.ops.iter().take(steps) {
        state.apply(op);
    }
    // Whatever happened, the index still answers without panicking.
    let _ = visit_pairs(state.ix.as_ref(), Some(3));
    let _ = state.ix.bm().expect("BM").validate();
}

/// `BinaryMasks::open` over the storage's words as they are (garbage), or `with_options`.
fn open_or_new<S: slicemask::StorageMut + std::fmt::Debug, const D: usize>(
    grid: Grid<D>,
    storage: S,
    options: Options,
    garbage: bool,
    want: Option<Error>,
) -> Option<BinaryMasks<D, S>> {
    let got = if garbage {
        BinaryMasks::open(grid, storage, options)
    } else {
        BinaryMasks::with_options(grid, storage, options)
    };
    check_open(
        &format!("BinaryMasks::open/with_options({options:?})"),
        &got,
        want,
    );
    got.ok()
}

fuzz_target!(|input: Input| {
    // Every dimension the core takes, 1 to MAX_DIMS (8): at k = 8 the cell counts pass
    // 2^64 from M = 256 on.
    match input.dims % 8 {
        0 => run::<1>(&input),
        1 => run::<2>(&input),
        2 => run::<3>(&input),
        3 => run::<4>(&input),
        4 => run::<5>(&input),
        5 => run::<6>(&input),
        6 => run::<7>(&input),
        _ => run::<8>(&input),
    }
});
