//! One trait over every index that is measured ([`Contender`]), the questions it may be
//! asked ([`Question`]), and the contenders of this workspace: the BM variants
//! ([`bm_variants`]), SS and RM.
//!
//! Every query that returns objects does the exact box test (the paper's `DET_TEST`) on the
//! caller's boxes, whatever the index, so all contenders give the same answer and do the
//! same work. Answers go to a [`Sink`]: counted while timing, collected while checking.

use std::any::Any;
use std::ops::ControlFlow;

use slicemask::{
    Aabb, BinaryMasks, CellRange, Error, Grid, Kernel, MemoryReport, ObjectId, Options, StorageMut,
};
use slicemask_simd::Dispatched;
use slicemask_std::baseline::{ResidencyMasks, UniformGrid};
use slicemask_std::SpatialIndex;
use slicemask_std::{GrowableMasks, VecStorage};

use crate::scene::{Scene, MOVE_SHARES, QUERY_CELLS};

/// What a rebuild replaced: dropped outside the timed region.
pub type Garbage = Box<dyn Any>;

/// The questions, one criterion group each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Question {
    /// Build from the scene's boxes, from nothing (allocation included).
    Build,
    /// The candidates of every cell of the grid (Q2 over the whole grid).
    Cells,
    /// A batch of box queries of size class `i` of [`QUERY_CELLS`], exact test included.
    Box(usize),
    /// The cells of a batch of objects (Q1).
    Q1,
    /// Self candidate pairs (broad phase), exact test included.
    Pairs,
    /// Move share `i` of [`MOVE_SHARES`] of the objects, then run the small box queries.
    Move(usize),
}

impl Question {
    /// Every question, in the order the groups run.
    pub const ALL: [Question; 9] = [
        Question::Build,
        Question::Cells,
        Question::Box(0),
        Question::Box(1),
        Question::Box(2),
        Question::Q1,
        Question::Pairs,
        Question::Move(0),
        Question::Move(1),
    ];

    /// The criterion group name.
    pub fn group(self) -> String {
        match self {
            Question::Build => "build".into(),
            Question::Cells => "cells".into(),
            Question::Box(i) => format!("box_{}", QUERY_CELLS[i].0),
            Question::Q1 => "q1".into(),
            Question::Pairs => "pairs".into(),
            Question::Move(i) => format!("move_{}", MOVE_SHARES[i].0),
        }
    }
}

/// Which side of the comparison a contender is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A Binary Masks variant.
    Bm,
    /// The paper's baselines, SS and RM.
    Baseline,
    /// An index from another crate.
    Peer,
}

impl Kind {
    /// Short name for the records.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Bm => "bm",
            Kind::Baseline => "baseline",
            Kind::Peer => "peer",
        }
    }
}

/// Where object answers go: always counted, also collected when checking. Groups (one
/// per query or per cell) are closed with [`Sink::end_group`].
#[derive(Clone, Debug, Default)]
pub struct Sink {
    /// Answers seen.
    pub count: usize,
    ids: Option<Vec<u32>>,
}

const GROUP_END: u32 = u32::MAX;

impl Sink {
    /// A sink that only counts (timing).
    pub fn counting() -> Self {
        Self::default()
    }

    /// A sink that also keeps the answers (checking).
    pub fn collecting() -> Self {
        Self {
            count: 0,
            ids: Some(Vec::new()),
        }
    }

    /// One answer.
    #[inline(always)]
    pub fn hit(&mut self, id: u32) {
        self.count += 1;
        if let Some(v) = &mut self.ids {
            v.push(id);
        }
    }

    /// Ends the answers of one query (or cell).
    #[inline(always)]
    pub fn end_group(&mut self) {
        if let Some(v) = &mut self.ids {
            v.push(GROUP_END);
        }
    }

    /// The collected answers, one sorted list per group.
    pub fn groups(&self) -> Vec<Vec<u32>> {
        let ids = self.ids.as_deref().unwrap_or(&[]);
        let mut out: Vec<Vec<u32>> = ids
            .split(|&x| x == GROUP_END)
            .map(|g| {
                let mut g = g.to_vec();
                g.sort_unstable();
                g
            })
            .collect();
        out.pop(); // after the last separator
        out
    }
}

/// Where pair answers go: always counted, also collected when checking.
#[derive(Clone, Debug, Default)]
pub struct PairSink {
    /// Pairs seen.
    pub count: usize,
    pairs: Option<Vec<(u32, u32)>>,
}

impl PairSink {
    /// A sink that only counts.
    pub fn counting() -> Self {
        Self::default()
    }

    /// A sink that also keeps the pairs.
    pub fn collecting() -> Self {
        Self {
            count: 0,
            pairs: Some(Vec::new()),
        }
    }

    /// One pair, in either order.
    #[inline(always)]
    pub fn hit(&mut self, a: u32, b: u32) {
        self.count += 1;
        if let Some(v) = &mut self.pairs {
            v.push((a.min(b), a.max(b)));
        }
    }

    /// The collected pairs, sorted.
    pub fn sorted(&self) -> Vec<(u32, u32)> {
        let mut v = self.pairs.clone().unwrap_or_default();
        v.sort_unstable();
        v
    }
}

/// What BM's own memory report says, for the `k·M·W·8` check and the formulas.
#[derive(Clone, Copy, Debug)]
pub struct BmFacts {
    /// Masks kept (`k·M` in the plain layout).
    pub masks: usize,
    /// Words per mask, `W = ceil(p/64)` (or more, for a grown index).
    pub words_per_mask: usize,
    /// The core's memory report.
    pub report: MemoryReport,
    /// `SpatialIndex::memory_bytes` (masks, live mask, summaries, id map).
    pub self_reported: usize,
}

/// An index under measurement. The methods of a question are called only when
/// [`Contender::offers`] says so.
pub trait Contender<const D: usize> {
    /// Name in the tables (and the criterion function name).
    fn name(&self) -> &'static str;
    /// Which side it is on.
    fn kind(&self) -> Kind;
    /// Whether it answers `q` on `scene` (RM, say, only where its `p·M^k` bits fit).
    fn offers(&self, q: Question, scene: &Scene<D>) -> bool;
    /// Builds from `scene.boxes` on `scene.grid`, from nothing, replacing what was there.
    fn build(&mut self, scene: &Scene<D>) -> Garbage;
    /// Runs every query of the batch; each query's exact answers go to `sink`, then
    /// `sink.end_group()`. `boxes` are the objects' current boxes.
    fn box_queries(&mut self, queries: &[Aabb<D>], boxes: &[Aabb<D>], sink: &mut Sink);
    /// The candidates of every cell, x fastest, one group per cell.
    fn all_cells(&mut self, _sink: &mut Sink) {
        unreachable!("{} answers no cell queries", self.name())
    }
    /// The cell ranges of `ids`, pushed to `out` (Q1).
    fn cells_of(&mut self, _ids: &[u32], _out: &mut Vec<CellRange<D>>) {
        unreachable!("{} answers no Q1", self.name())
    }
    /// Every pair of objects whose boxes overlap, once.
    fn pairs(&mut self, _boxes: &[Aabb<D>], _sink: &mut PairSink) {
        unreachable!("{} answers no pair queries", self.name())
    }
    /// Moves objects `ids` from their boxes in `from` to their boxes in `to`, leaving the
    /// index ready for queries.
    fn move_objects(&mut self, _ids: &[u32], _from: &[Aabb<D>], _to: &[Aabb<D>]) {
        unreachable!("{} does not move objects", self.name())
    }
    /// BM's memory facts (BM variants only).
    fn bm_facts(&self) -> Option<BmFacts> {
        None
    }
    /// What the index says it holds, when it says (besides the measured heap bytes).
    fn self_reported_bytes(&self) -> Option<usize> {
        None
    }
}

/// Visits every cell of `grid`, x fastest.
pub fn for_each_cell<const D: usize>(grid: &Grid<D>, mut f: impl FnMut([u32; D])) {
    let range = CellRange {
        lo: [0; D],
        hi: grid.slices().map(|m| m - 1),
    };
    range.cells().for_each(&mut f);
}

// ---------------------------------------------------------------------------------------
// BM

/// A BM index the bench can drive: the core's [`BinaryMasks`] over some storage and
/// kernel, or anything that derefs to one and builds and moves like it.
pub trait MaskIndex<const D: usize>: 'static {
    /// Storage of the inner index.
    type S: StorageMut;
    /// Kernel of the inner index.
    type K: Kernel;
    /// The core index.
    fn masks(&self) -> &BinaryMasks<D, Self::S, Self::K>;
    /// Replaces the contents with `boxes`.
    fn build_boxes(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error>;
    /// Moves one object.
    fn move_one(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error>;
}

impl<const D: usize, S: StorageMut + 'static, K: Kernel> MaskIndex<D> for BinaryMasks<D, S, K> {
    type S = S;
    type K = K;
    fn masks(&self) -> &BinaryMasks<D, S, K> {
        self
    }
    fn build_boxes(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        self.build(boxes)
    }
    fn move_one(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        self.move_to(id, b)
    }
}

impl<const D: usize, K: Kernel> MaskIndex<D> for GrowableMasks<D, K> {
    type S = VecStorage;
    type K = K;
    fn masks(&self) -> &BinaryMasks<D, VecStorage, K> {
        self.as_inner()
    }
    fn build_boxes(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        self.build(boxes)
    }
    fn move_one(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        self.move_to(id, b)
    }
}

/// A BM variant: a name and how to make an empty index for a grid and a capacity.
pub struct Bm<const D: usize, I> {
    name: &'static str,
    make: fn(&Grid<D>, usize) -> I,
    index: Option<I>,
}

/// A BM contender from a name and a constructor (see [`bm_variants`]).
pub fn bm<const D: usize, I: MaskIndex<D>>(
    name: &'static str,
    make: fn(&Grid<D>, usize) -> I,
) -> Box<dyn Contender<D>> {
    Box::new(Bm {
        name,
        make,
        index: None,
    })
}

/// The core index over `Vec` storage sized at run time for `capacity` objects (fixed: it
/// never grows), with `options`, and the core's own kernel ([`slicemask::Scalar`]).
pub fn fixed<const D: usize>(
    grid: &Grid<D>,
    capacity: usize,
    options: Options,
) -> BinaryMasks<D, VecStorage> {
    let storage = VecStorage::new(options.shape(grid, capacity));
    BinaryMasks::with_options(*grid, storage, options).expect("storage shaped for the grid")
}

/// The BM variants every group runs; the first is the reference the ratios are taken
/// against. **One line per variant**: a name and a constructor of an empty index for
/// `(grid, capacity)`; any `BinaryMasks<D, S, K>` (or a type that implements
/// [`MaskIndex`]) fits, e.g.
/// `bm("BM prefix/suffix", |g, n| fixed(g, n, Options::PLAIN.with_layout(Layout::PrefixSuffix)))`.
pub fn bm_variants<const D: usize>() -> Vec<Box<dyn Contender<D>>> {
    vec![
        bm("BM", |g, n| fixed(g, n, Options::PLAIN)),
        bm("BM simd", |g, n| {
            fixed(g, n, Options::PLAIN).with_kernel(Dispatched)
        }),
        bm("BM growable", |g, _| GrowableMasks::new(*g)),
        bm("BM summaries+curve", |g, n| {
            fixed(
                g,
                n,
                Options::PLAIN.with_summaries(true).with_curve_ids(true),
            )
            .with_kernel(Dispatched)
        }),
        bm("BM prefix/suffix+summaries+curve", |g, n| {
            let options = Options::PLAIN
                .with_layout(slicemask::Layout::PrefixSuffix)
                .with_summaries(true)
                .with_curve_ids(true);
            fixed(g, n, options).with_kernel(Dispatched)
        }),
        Box::new(ColumnSweep::<D>::default()),
    ]
}

/// The column sweep (`slicemask_std::broad_phase::ColumnPairs`): pairs only, built from
/// the boxes alone (it needs no grid).
#[derive(Default)]
pub struct ColumnSweep<const D: usize> {
    pairs: Option<slicemask_std::broad_phase::ColumnPairs<D>>,
}

impl<const D: usize> Contender<D> for ColumnSweep<D> {
    fn name(&self) -> &'static str {
        "BM column sweep"
    }
    fn kind(&self) -> Kind {
        Kind::Bm
    }
    fn offers(&self, q: Question, _scene: &Scene<D>) -> bool {
        matches!(q, Question::Build | Question::Pairs)
    }
    fn build(&mut self, scene: &Scene<D>) -> Garbage {
        let fresh = slicemask_std::broad_phase::ColumnPairs::new(&scene.boxes)
            .expect("scene boxes are finite");
        Box::new(self.pairs.replace(fresh))
    }
    fn box_queries(&mut self, _q: &[Aabb<D>], _b: &[Aabb<D>], _sink: &mut Sink) {
        unreachable!("the column sweep is measured on pairs")
    }
    fn pairs(&mut self, _boxes: &[Aabb<D>], sink: &mut PairSink) {
        let _ = self.pairs.as_ref().expect("built").for_each_pair(|a, b| {
            sink.hit(a, b);
            core::ops::ControlFlow::<()>::Continue(())
        });
    }
    fn self_reported_bytes(&self) -> Option<usize> {
        self.pairs.as_ref().map(|p| p.heap_bytes())
    }
}

impl<const D: usize, I: MaskIndex<D>> Bm<D, I> {
    fn index(&self) -> &BinaryMasks<D, I::S, I::K> {
        self.index.as_ref().expect("built").masks()
    }
}

impl<const D: usize, I: MaskIndex<D>> Contender<D> for Bm<D, I> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn kind(&self) -> Kind {
        Kind::Bm
    }
    fn offers(&self, _q: Question, _scene: &Scene<D>) -> bool {
        true
    }
    fn build(&mut self, scene: &Scene<D>) -> Garbage {
        let mut index = (self.make)(&scene.grid, scene.len());
        index.build_boxes(&scene.boxes).expect("scene boxes fit");
        Box::new(self.index.replace(index))
    }
    fn box_queries(&mut self, queries: &[Aabb<D>], boxes: &[Aabb<D>], sink: &mut Sink) {
        let index = self.index();
        for q in queries {
            let _ = index
                .overlapping(q)
                .expect("query inside the domain")
                .exact(index.boxes_or(boxes))
                .for_each(|id| {
                    sink.hit(id);
                    ControlFlow::<()>::Continue(())
                });
            sink.end_group();
        }
    }
    fn all_cells(&mut self, sink: &mut Sink) {
        let index = self.index();
        for_each_cell(index.grid(), |cell| {
            if let Ok(candidates) = index.cell(cell) {
                let _ = candidates.for_each(|id| {
                    sink.hit(id);
                    ControlFlow::<()>::Continue(())
                });
            }
            sink.end_group();
        });
    }
    fn cells_of(&mut self, ids: &[u32], out: &mut Vec<CellRange<D>>) {
        let index = self.index();
        out.extend(ids.iter().map(|&id| index.cells_of(id).expect("live id")));
    }
    fn pairs(&mut self, boxes: &[Aabb<D>], sink: &mut PairSink) {
        let _ = self
            .index()
            .pairs()
            .exact(self.index().boxes_or(boxes))
            .for_each(|a, b| {
                sink.hit(a, b);
                ControlFlow::<()>::Continue(())
            });
    }
    fn move_objects(&mut self, ids: &[u32], _from: &[Aabb<D>], to: &[Aabb<D>]) {
        let index = self.index.as_mut().expect("built");
        for &id in ids {
            index
                .move_one(id, &to[id as usize])
                .expect("move inside the domain");
        }
    }
    fn bm_facts(&self) -> Option<BmFacts> {
        let index = self.index();
        Some(BmFacts {
            masks: index.mask_count(),
            words_per_mask: index.words_per_mask(),
            report: index.memory_report(),
            self_reported: SpatialIndex::memory_bytes(index),
        })
    }
    fn self_reported_bytes(&self) -> Option<usize> {
        Some(SpatialIndex::memory_bytes(self.index()))
    }
}

// ---------------------------------------------------------------------------------------
// SS and RM

/// The most RM rows' bytes (`p · ceil(M^k/64) · 8`) a scene may ask for.
pub const RM_MAX_BYTES: f64 = 64.0 * 1024.0 * 1024.0;
/// The most bit or word tests one RM bench iteration may cost (RM scans every object's
/// row for every cell it is asked about).
pub const RM_MAX_WORK: f64 = 1.1e8;
/// The most cells SS may have.
pub const SS_MAX_CELLS: u64 = 20_000_000;

/// Whether RM's rows for `p` objects on `grid` fit in [`RM_MAX_BYTES`].
pub fn rm_fits<const D: usize>(grid: &Grid<D>, p: usize) -> bool {
    let cells = grid.cell_count() as f64;
    p as f64 * (cells / 64.0).ceil() * 8.0 <= RM_MAX_BYTES
}

/// About how many bit or word tests RM spends on one iteration of question `q`.
pub fn rm_work<const D: usize>(q: Question, scene: &Scene<D>) -> f64 {
    let p = scene.len() as f64;
    let cells = scene.grid.cell_count() as f64;
    let query_cells = |k: usize| {
        let edge = (QUERY_CELLS[k].1 as f64 + 1.0).min(scene.m as f64);
        edge.powi(D as i32) * scene.queries[k].len() as f64
    };
    match q {
        Question::Build => p * (cells / 64.0).ceil(),
        Question::Cells => p * cells,
        Question::Box(k) => p * query_cells(k),
        Question::Q1 => scene.q1_ids.len() as f64 * (cells / 64.0).ceil(),
        Question::Pairs => p * p / 2.0 * (cells / 64.0).ceil(),
        Question::Move(_) => p * query_cells(0),
    }
}

/// The paper's baselines behind [`SpatialIndex`]: how each is made and its natural cell
/// query.
pub trait BaselineIndex<const D: usize>: SpatialIndex<D> + 'static {
    /// An empty index over `grid`.
    fn make(grid: &Grid<D>) -> Self;
    /// Calls `f` with the ids of one cell.
    fn for_cell(&self, cell: [u32; D], f: &mut dyn FnMut(u32));
}

impl<const D: usize> BaselineIndex<D> for UniformGrid<D> {
    fn make(grid: &Grid<D>) -> Self {
        UniformGrid::new(*grid).expect("SS grid fits")
    }
    fn for_cell(&self, cell: [u32; D], f: &mut dyn FnMut(u32)) {
        // SS's cell query is its cell list.
        for &id in self.cell(cell).expect("cell in range") {
            f(id);
        }
    }
}

impl<const D: usize> BaselineIndex<D> for ResidencyMasks<D> {
    fn make(grid: &Grid<D>) -> Self {
        ResidencyMasks::new(*grid).expect("RM grid fits")
    }
    fn for_cell(&self, cell: [u32; D], f: &mut dyn FnMut(u32)) {
        let _ = self.visit_cell(cell, &mut |id| {
            f(id);
            ControlFlow::Continue(())
        });
    }
}

/// SS or RM as a contender.
pub struct Baseline<const D: usize, T> {
    name: &'static str,
    index: Option<T>,
}

/// SS: the uniform grid with a list of ids per cell.
pub fn ss<const D: usize>() -> Box<dyn Contender<D>> {
    Box::new(Baseline::<D, UniformGrid<D>> {
        name: "SS",
        index: None,
    })
}

/// RM: residency masks, a row of `M^k` bits per object.
pub fn rm<const D: usize>() -> Box<dyn Contender<D>> {
    Box::new(Baseline::<D, ResidencyMasks<D>> {
        name: "RM",
        index: None,
    })
}

impl<const D: usize, T: BaselineIndex<D>> Baseline<D, T> {
    fn index(&self) -> &T {
        self.index.as_ref().expect("built")
    }
}

impl<const D: usize, T: BaselineIndex<D>> Contender<D> for Baseline<D, T> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn kind(&self) -> Kind {
        Kind::Baseline
    }
    fn offers(&self, q: Question, scene: &Scene<D>) -> bool {
        let p = scene.len();
        if self.name == "RM" {
            return rm_fits(&scene.grid, p) && rm_work(q, scene) <= RM_MAX_WORK;
        }
        scene.grid.cell_count() <= SS_MAX_CELLS
    }
    fn build(&mut self, scene: &Scene<D>) -> Garbage {
        let mut index = T::make(&scene.grid);
        index.build(&scene.boxes).expect("scene boxes fit");
        Box::new(self.index.replace(index))
    }
    fn box_queries(&mut self, queries: &[Aabb<D>], boxes: &[Aabb<D>], sink: &mut Sink) {
        let index = self.index();
        for q in queries {
            let _ = index
                .visit_box(q, &mut |id| {
                    if boxes[id as usize].intersects(q) {
                        sink.hit(id);
                    }
                    ControlFlow::Continue(())
                })
                .expect("query inside the domain");
            sink.end_group();
        }
    }
    fn all_cells(&mut self, sink: &mut Sink) {
        let index = self.index();
        for_each_cell(index.grid(), |cell| {
            index.for_cell(cell, &mut |id| sink.hit(id));
            sink.end_group();
        });
    }
    fn cells_of(&mut self, ids: &[u32], out: &mut Vec<CellRange<D>>) {
        let index = self.index();
        out.extend(ids.iter().map(|&id| index.cells_of(id).expect("live id")));
    }
    fn pairs(&mut self, boxes: &[Aabb<D>], sink: &mut PairSink) {
        let _ = self.index().visit_pairs(&mut |a, b| {
            if boxes[a as usize].intersects(&boxes[b as usize]) {
                sink.hit(a, b);
            }
            ControlFlow::Continue(())
        });
    }
    fn move_objects(&mut self, ids: &[u32], _from: &[Aabb<D>], to: &[Aabb<D>]) {
        let index = self.index.as_mut().expect("built");
        for &id in ids {
            index
                .move_to(id, &to[id as usize])
                .expect("move inside the domain");
        }
    }
    fn self_reported_bytes(&self) -> Option<usize> {
        Some(self.index().memory_bytes())
    }
}
