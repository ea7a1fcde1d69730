//! Small scenes (issue 11): 64 to 4,096 boxes in the unit cube, box queries of the objects'
//! size (about two exact hits each), all pairs, cell count, cell ids into a caller's
//! buffer (iterator and visitor), and moving one object (anywhere, and a small step);
//! slicemask in each option (with the caller's boxes, and with the boxes stored in the
//! index, `Options::stored_boxes`) beside a brute-force loop over structure-of-arrays `f32`
//! boxes, parry3d's `Bvh` and rstar.
//!
//! - `cargo bench -p slicemask-benches --bench small`: every size, 25 rounds; writes
//!   `benches/results/small.md`.
//! - `... --bench small -- --test` (CI): the two smallest sizes, one round, answers
//!   checked, nothing written.
//!
//! Every contender's answer to every workload is checked equal to the brute-force answer
//! before anything is timed. Times are the minimum over rounds of a batch (the machine is
//! shared: the minimum is the least disturbed run), all measured in the same run.

use std::fmt::Write as _;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use parry3d::bounding_volume::Aabb as PAabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{RTree, AABB};
use slicemask::config::{self, SceneSummary, Workload};
use slicemask::storage::{box_floats, ArrayStorage, BufferStorage};
use slicemask::{Aabb, BinaryMasks, CellRange, Grid, Kernel, Layout, Options, StorageMut};
use slicemask_benches::{record, scene};
use slicemask_std::synthetic::{uniform_boxes, SplitMix64};
use slicemask_std::GrowableMasks;

fn quick() -> bool {
    std::env::args().any(|a| a == "--test")
}

fn rounds() -> usize {
    if quick() {
        1
    } else {
        25
    }
}

/// Minimum over rounds of the time of one call of `f`, divided by `per` (ns per op).
fn time<R>(per: usize, mut f: impl FnMut() -> R) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..rounds() {
        let start = Instant::now();
        black_box(f());
        best = best.min(start.elapsed().as_nanos() as f64 / per.max(1) as f64);
    }
    best
}

/// Object side for about two exact hits per same-sized query: `p · (2s)^3 = 2`.
fn side(p: usize) -> f32 {
    0.5 * (2.0 / p as f32).cbrt()
}

/// Slices per axis: about one object side per slice, a power of two.
fn slices(p: usize) -> usize {
    (1.0 / side(p)).ceil().max(1.0) as usize
}

/// The scene and its queries.
struct Case {
    p: usize,
    grid: Grid<3>,
    boxes: Vec<Aabb<3>>,
    queries: Vec<Aabb<3>>,
    cells: Vec<[u32; 3]>,
    /// Two boxes per moved object, alternated: its own and one anywhere (a teleport).
    moves: Vec<(u32, Aabb<3>, Aabb<3>)>,
    /// The same objects and their own boxes, alternated with the box a hundredth of a side
    /// away on every axis (one frame of a slow body in a broad phase).
    steps: Vec<(u32, Aabb<3>, Aabb<3>)>,
}

fn case(p: usize) -> Case {
    let s = side(p);
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), slices(p)).expect("grid");
    let boxes = uniform_boxes::<3>(p, s, 11 + p as u64);
    let queries = uniform_boxes::<3>(1000, s, 7 + p as u64);
    let m = grid.slices();
    let mut rng = SplitMix64::new(3 + p as u64);
    let cells = (0..1000)
        .map(|_| core::array::from_fn(|a| rng.below(u64::from(m[a])) as u32))
        .collect();
    let targets = uniform_boxes::<3>(256, s, 5 + p as u64);
    let moves = targets
        .iter()
        .enumerate()
        .map(|(i, &to)| {
            let id = (i * 7919 % p) as u32;
            (id, boxes[id as usize], to)
        })
        .collect::<Vec<_>>();
    let step = 0.01 * s;
    let steps = moves
        .iter()
        .map(|&(id, from, _)| {
            let to = Aabb::new(from.lo.map(|x| x + step), from.hi.map(|x| x + step));
            (id, from, to)
        })
        .collect();
    Case {
        p,
        grid,
        boxes,
        queries,
        cells,
        moves,
        steps,
    }
}

/// Whether object `i` of the structure-of-arrays faces `lo`/`hi` meets `qlo..=qhi` on all
/// three axes: no branch (`&`, not `&&`), so the passes over it vectorise.
#[inline(always)]
fn meets<T: PartialOrd>(
    lo: &[&[T]; 3],
    hi: &[&[T]; 3],
    i: usize,
    qlo: &[T; 3],
    qhi: &[T; 3],
) -> bool {
    (lo[0][i] <= qhi[0])
        & (hi[0][i] >= qlo[0])
        & (lo[1][i] <= qhi[1])
        & (hi[1][i] >= qlo[1])
        & (lo[2][i] <= qhi[2])
        & (hi[2][i] >= qlo[2])
}

/// Boxes as structure-of-arrays `f32`, the brute-force contender; also their slice ranges
/// as SoA `u32` for the cell questions.
struct Soa {
    lo: [Vec<f32>; 3],
    hi: [Vec<f32>; 3],
    slo: [Vec<u32>; 3],
    shi: [Vec<u32>; 3],
}

impl Soa {
    fn new(grid: &Grid<3>, boxes: &[Aabb<3>]) -> Self {
        let ranges: Vec<CellRange<3>> = boxes.iter().map(|b| grid.cover(b).unwrap()).collect();
        Self {
            lo: core::array::from_fn(|a| boxes.iter().map(|b| b.lo[a]).collect()),
            hi: core::array::from_fn(|a| boxes.iter().map(|b| b.hi[a]).collect()),
            slo: core::array::from_fn(|a| ranges.iter().map(|r| r.lo[a]).collect()),
            shi: core::array::from_fn(|a| ranges.iter().map(|r| r.hi[a]).collect()),
        }
    }

    /// Exact overlaps of `q`: one pass the compiler vectorises (no early exit).
    #[inline]
    fn count_box(&self, q: &Aabb<3>) -> usize {
        let n = self.lo[0].len();
        let lo: [&[f32]; 3] = core::array::from_fn(|a| &self.lo[a][..n]);
        let hi: [&[f32]; 3] = core::array::from_fn(|a| &self.hi[a][..n]);
        // A `u32` count: with a `usize` one LLVM keeps the loop scalar (64-bit lanes
        // for 32-bit compares), 2.5x slower at every p here.
        let mut count = 0u32;
        for i in 0..n {
            let hit = meets(&lo, &hi, i, &q.lo, &q.hi);
            count += u32::from(hit);
        }
        count as usize
    }

    /// All exactly overlapping pairs `a < b`.
    fn count_pairs(&self) -> usize {
        let n = self.lo[0].len();
        let lo: [&[f32]; 3] = core::array::from_fn(|a| &self.lo[a][..n]);
        let hi: [&[f32]; 3] = core::array::from_fn(|a| &self.hi[a][..n]);
        let mut count = 0u32;
        for a in 0..n {
            let q = Aabb::new(
                [lo[0][a], lo[1][a], lo[2][a]],
                [hi[0][a], hi[1][a], hi[2][a]],
            );
            for b in a + 1..n {
                let hit = meets(&lo, &hi, b, &q.lo, &q.hi);
                count += u32::from(hit);
            }
        }
        count as usize
    }

    /// Objects whose slice range holds `cell` (the candidates of the cell).
    #[inline]
    fn count_cell(&self, cell: [u32; 3]) -> usize {
        let n = self.slo[0].len();
        let lo: [&[u32]; 3] = core::array::from_fn(|a| &self.slo[a][..n]);
        let hi: [&[u32]; 3] = core::array::from_fn(|a| &self.shi[a][..n]);
        let mut count = 0u32;
        for i in 0..n {
            let hit = meets(&lo, &hi, i, &cell, &cell);
            count += u32::from(hit);
        }
        count as usize
    }

    /// The candidates of `cell` into `out`; returns how many.
    #[inline]
    fn cell_ids(&self, cell: [u32; 3], out: &mut [u32]) -> usize {
        let n = self.slo[0].len();
        let lo: [&[u32]; 3] = core::array::from_fn(|a| &self.slo[a][..n]);
        let hi: [&[u32]; 3] = core::array::from_fn(|a| &self.shi[a][..n]);
        let mut k = 0;
        for i in 0..n {
            let hit = meets(&lo, &hi, i, &cell, &cell);
            if let Some(slot) = out.get_mut(k) {
                *slot = i as u32;
            }
            k += usize::from(hit);
        }
        k
    }

    fn write(&mut self, id: usize, b: &Aabb<3>) {
        for a in 0..3 {
            self.lo[a][id] = b.lo[a];
            self.hi[a][id] = b.hi[a];
        }
    }
}

/// One row of the table: ns per operation for each contender (NaN: not offered).
#[derive(Default)]
struct Row {
    workload: &'static str,
    p: usize,
    times: Vec<(String, f64)>,
}

impl Row {
    fn get(&self, name: &str) -> f64 {
        self.times
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |&(_, t)| t)
    }
}

/// Answers of the brute-force contender, the reference.
struct Truth {
    box_hits: usize,
    pairs: usize,
    cell_count: usize,
}

fn truth(c: &Case, soa: &Soa) -> Truth {
    Truth {
        box_hits: c.queries.iter().map(|q| soa.count_box(q)).sum(),
        pairs: soa.count_pairs(),
        cell_count: c.cells.iter().map(|&cell| soa.count_cell(cell)).sum(),
    }
}

/// Times every workload on one slicemask index (built from `c.boxes`, ids = indices). The
/// exact tests use the index's stored boxes when it keeps them, else the caller's slice.
fn time_bm<S: StorageMut, K: Kernel>(
    name: &str,
    bm: &mut BinaryMasks<3, S, K>,
    c: &Case,
    want: &Truth,
    rows: &mut [Row; 7],
) {
    time_bm_on(name, bm, c, want, rows, true);
}

/// `time_bm`, with the cell workloads only when `bm` is over the case's grid (`same_grid`):
/// an automatically configured index has a grid of its own, and the case's cells name
/// cells of the case's grid.
fn time_bm_on<S: StorageMut, K: Kernel>(
    name: &str,
    bm: &mut BinaryMasks<3, S, K>,
    c: &Case,
    want: &Truth,
    rows: &mut [Row; 7],
    same_grid: bool,
) {
    let boxes = c.boxes.as_slice();
    let stored = bm.keeps_boxes();
    // Check every answer first.
    let box_hits: usize = c
        .queries
        .iter()
        .map(|q| {
            let cands = bm.overlapping(q).unwrap();
            if stored {
                cands.exact(bm.boxes().unwrap()).count()
            } else {
                cands.exact(boxes).count()
            }
        })
        .sum();
    assert_eq!(box_hits, want.box_hits, "{name}: box query");
    let pairs = if stored {
        bm.pairs().exact(bm.boxes().unwrap()).count()
    } else {
        bm.pairs().exact(boxes).count()
    };
    assert_eq!(pairs, want.pairs, "{name}: pairs");
    let mut buf = vec![0u32; c.p];
    if same_grid {
        let cells: usize = c.cells.iter().map(|&x| bm.cell(x).unwrap().count()).sum();
        assert_eq!(cells, want.cell_count, "{name}: cell count");
        let by_iter: usize = c
            .cells
            .iter()
            .map(|&x| {
                let mut k = 0;
                for id in bm.cell(x).unwrap().iter() {
                    buf[k] = id;
                    k += 1;
                }
                k
            })
            .sum();
        assert_eq!(by_iter, want.cell_count, "{name}: cell ids (iter)");
    }

    let nq = c.queries.len();
    let box_time = if stored {
        time(nq, || {
            let mut n = 0;
            if let Ok(own) = bm.boxes() {
                for q in &c.queries {
                    n += bm.overlapping(q).map_or(0, |x| x.exact(own).count());
                }
            }
            n
        })
    } else {
        time(nq, || {
            let mut n = 0;
            for q in &c.queries {
                n += bm.overlapping(q).map_or(0, |x| x.exact(boxes).count());
            }
            n
        })
    };
    rows[0].times.push((name.into(), box_time));
    let pairs_time = if stored {
        time(1, || {
            bm.boxes().map_or(0, |own| bm.pairs().exact(own).count())
        })
    } else {
        time(1, || bm.pairs().exact(boxes).count())
    };
    rows[1].times.push((name.into(), pairs_time));
    if same_grid {
        let nc = c.cells.len();
        rows[2].times.push((
            name.into(),
            time(nc, || {
                let mut n = 0;
                for &x in &c.cells {
                    n += bm.cell(black_box(x)).map_or(0, |x| x.count());
                }
                n
            }),
        ));
        rows[3].times.push((
            name.into(),
            time(nc, || {
                let mut n = 0;
                for &x in &c.cells {
                    if let Ok(cands) = bm.cell(black_box(x)) {
                        let mut k = 0;
                        for id in cands.iter() {
                            if let Some(slot) = buf.get_mut(k) {
                                *slot = id;
                            }
                            k += 1;
                        }
                        n += k;
                    }
                }
                black_box(&buf);
                n
            }),
        ));
        rows[4].times.push((
            name.into(),
            time(nc, || {
                let mut n = 0;
                for &x in &c.cells {
                    if let Ok(cands) = bm.cell(black_box(x)) {
                        let mut k = 0;
                        let _ = cands.for_each(|id| {
                            if let Some(slot) = buf.get_mut(k) {
                                *slot = id;
                            }
                            k += 1;
                            ControlFlow::<()>::Continue(())
                        });
                        n += k;
                    }
                }
                black_box(&buf);
                n
            }),
        ));
    }
    for (row, moves) in [(5, &c.moves), (6, &c.steps)] {
        rows[row].times.push((
            name.into(),
            time(2 * moves.len(), || {
                for (id, from, to) in moves {
                    let _ = bm.move_to(*id, to);
                    let _ = bm.move_to(*id, from);
                }
            }),
        ));
        bm.validate().expect("consistent after the moves");
    }
}

const WORKLOADS: [&str; 7] = [
    "box query, exact",
    "all pairs, exact",
    "cell count",
    "cell ids into a buffer (iter)",
    "cell ids into a buffer (for_each)",
    "move one object",
    "move one object a small step",
];

fn p_aabb(b: &Aabb<3>) -> PAabb {
    PAabb::new(Vector::from(b.lo), Vector::from(b.hi))
}

type RItem = GeomWithData<Rectangle<[f32; 3]>, u32>;

fn peers(c: &Case, soa: &mut Soa, want: &Truth, rows: &mut [Row; 7]) {
    let nq = c.queries.len();
    let nc = c.cells.len();
    // Brute force.
    rows[0].times.push((
        "brute SoA".into(),
        time(nq, || {
            c.queries.iter().map(|q| soa.count_box(q)).sum::<usize>()
        }),
    ));
    rows[1]
        .times
        .push(("brute SoA".into(), time(1, || soa.count_pairs())));
    rows[2].times.push((
        "brute SoA".into(),
        time(nc, || {
            c.cells
                .iter()
                .map(|&x| soa.count_cell(black_box(x)))
                .sum::<usize>()
        }),
    ));
    let mut buf = vec![0u32; c.p];
    let ids_time = time(nc, || {
        let n: usize = c
            .cells
            .iter()
            .map(|&x| soa.cell_ids(black_box(x), &mut buf))
            .sum();
        n
    });
    rows[3].times.push(("brute SoA".into(), ids_time));
    rows[4].times.push(("brute SoA".into(), ids_time));
    for (row, moves) in [(5, &c.moves), (6, &c.steps)] {
        rows[row].times.push((
            "brute SoA".into(),
            time(2 * moves.len(), || {
                for (id, from, to) in moves {
                    soa.write(*id as usize, black_box(to));
                    soa.write(*id as usize, black_box(from));
                }
            }),
        ));
    }

    // parry3d's Bvh: box queries (its AABB test is the exact test for boxes).
    let leaves: Vec<PAabb> = c.boxes.iter().map(p_aabb).collect();
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
    let pq: Vec<PAabb> = c.queries.iter().map(p_aabb).collect();
    let hits: usize = pq.iter().map(|q| bvh.intersect_aabb(q).count()).sum();
    assert_eq!(hits, want.box_hits, "parry3d box query");
    rows[0].times.push((
        "parry3d Bvh".into(),
        time(nq, || {
            pq.iter()
                .map(|q| bvh.intersect_aabb(q).count())
                .sum::<usize>()
        }),
    ));

    // rstar.
    let items: Vec<RItem> = c
        .boxes
        .iter()
        .enumerate()
        .map(|(i, b)| GeomWithData::new(Rectangle::from_corners(b.lo, b.hi), i as u32))
        .collect();
    let mut tree = RTree::bulk_load(items);
    let envelopes: Vec<AABB<[f32; 3]>> = c
        .queries
        .iter()
        .map(|q| AABB::from_corners(q.lo, q.hi))
        .collect();
    let hits: usize = envelopes
        .iter()
        .map(|e| tree.locate_in_envelope_intersecting(*e).count())
        .sum();
    assert_eq!(hits, want.box_hits, "rstar box query");
    rows[0].times.push((
        "rstar".into(),
        time(nq, || {
            envelopes
                .iter()
                .map(|e| tree.locate_in_envelope_intersecting(*e).count())
                .sum::<usize>()
        }),
    ));
    let pairs = || {
        tree.intersection_candidates_with_other_tree(&tree)
            .filter(|(a, b)| a.data < b.data)
            .count()
    };
    assert_eq!(pairs(), want.pairs, "rstar pairs");
    rows[1].times.push(("rstar".into(), time(1, pairs)));
    let moves = |tree: &mut RTree<RItem>, moves: &[(u32, Aabb<3>, Aabb<3>)]| {
        for (id, from, to) in moves {
            let old = GeomWithData::new(Rectangle::from_corners(from.lo, from.hi), *id);
            let new = GeomWithData::new(Rectangle::from_corners(to.lo, to.hi), *id);
            tree.remove(&old);
            tree.insert(new);
            tree.remove(&new);
            tree.insert(old);
        }
    };
    for (row, list) in [(5, &c.moves), (6, &c.steps)] {
        let nm = 2 * list.len();
        rows[row]
            .times
            .push(("rstar".into(), time(nm, || moves(&mut tree, list))));
    }
    assert_eq!(tree.size(), c.p, "rstar moves kept every object");
}

/// The slicemask configurations measured at `p`.
fn slicemask_rows(c: &Case, want: &Truth, rows: &mut [Row; 7]) {
    let grid = c.grid;
    // The no_std core over fixed arrays, scalar kernel: W a constant.
    macro_rules! fixed {
        ($w:literal, $s:literal) => {{
            let mut bm = BinaryMasks::new(grid, ArrayStorage::<3, $s, $w>::new())
                .expect("fixed storage fits");
            bm.build(&c.boxes).unwrap();
            time_bm("fixed, plain", &mut bm, c, want, rows);
            let mut bm = BinaryMasks::with_options(
                grid,
                ArrayStorage::<3, $s, $w>::new(),
                Options::PLAIN.with_layout(Layout::PrefixSuffix),
            )
            .expect("fixed storage fits");
            bm.build(&c.boxes).unwrap();
            time_bm("fixed, prefix/suffix", &mut bm, c, want, rows);
            let mut bm = BinaryMasks::with_options(
                grid,
                ArrayStorage::<3, $s, $w, 0, 0, $w>::new(),
                Options::PLAIN.with_stored_boxes(true),
            )
            .expect("fixed storage fits");
            bm.build(&c.boxes).unwrap();
            time_bm("fixed, plain, stored boxes", &mut bm, c, want, rows);
            let mut bm = BinaryMasks::with_options(
                grid,
                ArrayStorage::<3, $s, $w, 0, 0, $w>::new(),
                Options::PLAIN
                    .with_layout(Layout::PrefixSuffix)
                    .with_stored_boxes(true),
            )
            .expect("fixed storage fits");
            bm.build(&c.boxes).unwrap();
            time_bm("fixed, prefix/suffix, stored boxes", &mut bm, c, want, rows);
        }};
    }
    // The core over fixed arrays with the chooser's grid and options (`config::choose`,
    // what a no_std user gets without tuning): where they fit 256 masks an axis and no
    // summaries or id map (every size this bench has up to 4 words per mask).
    macro_rules! fixed_auto {
        ($w:literal) => {{
            let config = config::choose(&SceneSummary::from_boxes(&c.boxes), &Workload::BOXES);
            let built = config.grid().and_then(|g| {
                BinaryMasks::with_options(g, ArrayStorage::<3, 256, $w>::new(), config.options)
            });
            match built {
                Ok(mut bm) => {
                    bm.build(&c.boxes).unwrap();
                    time_bm_on("fixed, auto", &mut bm, c, want, rows, false);
                }
                Err(e) => eprintln!("fixed, auto at p = {}: {config} does not fit ({e})", c.p),
            }
        }};
    }
    match c.p {
        64 => fixed!(1, 32),
        256 => fixed!(4, 32),
        1024 => fixed!(16, 32),
        4096 => fixed!(64, 64),
        _ => {}
    }
    match c.p {
        64 => fixed_auto!(1),
        256 => fixed_auto!(4),
        _ => {}
    }
    // The std index with the dispatched SIMD kernel, each option.
    let options = [
        ("growable, plain", Options::PLAIN),
        (
            "growable, prefix/suffix",
            Options::PLAIN.with_layout(Layout::PrefixSuffix),
        ),
        (
            "growable, summaries + curve ids",
            Options::PLAIN.with_summaries(true).with_curve_ids(true),
        ),
    ];
    for (name, o) in options {
        let mut g = GrowableMasks::with_options(grid, c.p, o).expect("growable");
        g.build(&c.boxes).unwrap();
        let mut bm = g.as_inner().clone();
        time_bm(name, &mut bm, c, want, rows);
    }
    // What a user gets without tuning: the chooser's grid and options for box queries
    // (its own grid, so the cell workloads are left out).
    let g = GrowableMasks::auto(&c.boxes).expect("auto");
    let mut bm = g.as_inner().clone();
    time_bm_on("growable, auto", &mut bm, c, want, rows, false);
    // The same for a caller who says the pair pass is the question.
    let (g, _) = GrowableMasks::auto_with(&c.boxes, &Workload::PAIRS).expect("auto");
    let mut bm = g.as_inner().clone();
    time_bm_on("growable, auto for pairs", &mut bm, c, want, rows, false);
    // A caller's buffers (W known only at run time) with stored boxes and the dispatched
    // kernel: the growable index does not offer stored boxes yet.
    let o = Options::PLAIN.with_stored_boxes(true);
    let shape = o.shape(&grid, c.p);
    let mut words = vec![0u64; shape.words()];
    let mut floats = vec![0f32; box_floats(3, shape.words_per_mask)];
    let storage = BufferStorage::with_shape(&mut words, shape)
        .expect("buffer fits")
        .with_boxes(&mut floats);
    let mut bm = BinaryMasks::with_options(grid, storage, o)
        .expect("buffer fits")
        .with_kernel(slicemask_std::DefaultKernel::default());
    bm.build(&c.boxes).unwrap();
    time_bm("buffer, plain, stored boxes", &mut bm, c, want, rows);
}

fn header() -> String {
    record::machine_line("dispatched kernel")
}

fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Small scenes (`small`)\n");
    let _ = writeln!(
        out,
        "{}\n\nUniform boxes in the unit cube, side `0.5·(2/p)^(1/3)` (about two exact hits \
         per query of the same size), `M = ceil(1/side)` slices per axis; 1,000 box queries, \
         1,000 random cells, 256 objects moved there and back (to a box anywhere, and by \
         a hundredth of their side on every axis). ns per operation (minimum of \
         25 rounds); in brackets the brute-force time divided by this one (above 1: faster \
         than brute force). `fixed` is the no_std core over `ArrayStorage` (scalar kernel, \
         W a constant); `growable` is slicemask-std's index with the dispatched SIMD kernel; \
         `buffer` is the core over a caller's buffers (W known at run time) with the \
         dispatched kernel. `stored boxes`: the exact tests read the boxes the index keeps \
         (`.exact(index.boxes()?)`), the others the caller's `&[Aabb]`. `growable, auto` \
         is what a user gets without tuning: `GrowableMasks::auto(&boxes)`, the chooser's \
         grid and options for box queries (its grid is its own, so it has no cell rows); \
         `growable, auto for pairs` is `GrowableMasks::auto_with(&boxes, &Workload::PAIRS)`; \
         `fixed, auto` the core over `ArrayStorage` with `config::choose`'s grid and options \
         for box queries (p <= 256, where they fit 256 masks an axis). \
         Every answer was checked equal to brute force before timing. Generated by \
         `cargo bench -p slicemask-benches --bench small`.\n",
        header()
    );
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (n, _) in &r.times {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
    }
    let _ = write!(out, "| workload | p |");
    for n in &names {
        let _ = write!(out, " {n} |");
    }
    let _ = write!(out, "\n|---|---:|");
    for _ in &names {
        let _ = write!(out, "---:|");
    }
    out.push('\n');
    for r in rows {
        let brute = r.get("brute SoA");
        let _ = write!(out, "| {} | {} |", r.workload, r.p);
        for n in &names {
            let t = r.get(n);
            if t.is_nan() {
                let _ = write!(out, " – |");
            } else if n == "brute SoA" {
                let _ = write!(out, " {t:.1} |");
            } else {
                let _ = write!(out, " {t:.1} ({:.2}×) |", brute / t);
            }
        }
        out.push('\n');
    }
    out
}

fn suite() {
    // SMALL_ONLY_P=64 runs one size for profiling; the table is then not written.
    let only: Option<usize> = std::env::var("SMALL_ONLY_P")
        .ok()
        .and_then(|v| v.parse().ok());
    let one = [only.unwrap_or(64)];
    let sizes: &[usize] = if only.is_some() {
        &one
    } else if quick() {
        &[64, 256]
    } else {
        &[64, 256, 1024, 4096]
    };
    let mut all = Vec::new();
    for &p in sizes {
        let c = case(p);
        let mut soa = Soa::new(&c.grid, &c.boxes);
        let want = truth(&c, &soa);
        let mut rows: [Row; 7] = core::array::from_fn(|i| Row {
            workload: WORKLOADS[i],
            p,
            ..Row::default()
        });
        slicemask_rows(&c, &want, &mut rows);
        peers(&c, &mut soa, &want, &mut rows);
        eprintln!(
            "p={p}: box query: fixed plain {:.1} ns, brute {:.1} ns, parry {:.1} ns",
            rows[0].get("fixed, plain"),
            rows[0].get("brute SoA"),
            rows[0].get("parry3d Bvh")
        );
        all.extend(rows);
    }
    let text = table(&all);
    if quick() || only.is_some() {
        eprintln!("--test or SMALL_ONLY_P: small.md not written");
    } else {
        let path = scene::workspace_root().join("benches/results/small.md");
        let _ = std::fs::create_dir_all(path.parent().expect("a parent"));
        std::fs::write(&path, &text).expect("write the result table");
        eprintln!("wrote {}", path.display());
    }
    println!("{text}");
}

/// A criterion group over the p = 64 workloads, so `--test` runs them through criterion too.
fn criterion_group_small(c: &mut Criterion) {
    let case = case(64);
    let mut bm =
        BinaryMasks::new(case.grid, ArrayStorage::<3, 32, 1>::new()).expect("fixed storage");
    bm.build(&case.boxes).unwrap();
    let boxes = case.boxes.as_slice();
    let mut group = c.benchmark_group("small");
    group.bench_function("box query exact p=64", |b| {
        b.iter(|| {
            case.queries
                .iter()
                .map(|q| bm.overlapping(q).map_or(0, |x| x.exact(boxes).count()))
                .sum::<usize>()
        })
    });
    group.bench_function("cell count p=64", |b| {
        b.iter(|| {
            case.cells
                .iter()
                .map(|&x| bm.cell(x).map_or(0, |x| x.count()))
                .sum::<usize>()
        })
    });
    group.bench_function("pairs exact p=64", |b| {
        b.iter(|| bm.pairs().exact(boxes).count())
    });
    let mut stored = BinaryMasks::with_options(
        case.grid,
        ArrayStorage::<3, 32, 1, 0, 0, 1>::new(),
        Options::PLAIN.with_stored_boxes(true),
    )
    .expect("fixed storage");
    stored.build(&case.boxes).unwrap();
    let own = stored.boxes().expect("stored boxes");
    group.bench_function("box query exact, stored boxes p=64", |b| {
        b.iter(|| {
            case.queries
                .iter()
                .map(|q| stored.overlapping(q).map_or(0, |x| x.exact(own).count()))
                .sum::<usize>()
        })
    });
    group.bench_function("pairs exact, stored boxes p=64", |b| {
        b.iter(|| stored.pairs().exact(own).count())
    });
    group.finish();
}

criterion_group!(benches, criterion_group_small);

fn main() {
    suite();
    if quick() {
        benches();
    }
}
