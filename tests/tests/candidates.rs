//! The one query shape: every way of consuming a `Candidates` or `Pairs` value gives the
//! same answer, and that answer is the brute-force one (objects whose slice ranges meet the
//! query's, by the grid's boundary rule), for every layout and option and for `W` on both
//! sides of the inline, fused, chunked and summary paths.

use std::collections::BTreeSet;
use std::ops::ControlFlow;

use slicemask::storage::BufferStorage;
use slicemask::{
    Aabb, BinaryMasks, BoxSource, CellRange, Grid, Layout, ObjectId, Options, Storage,
};
use slicemask::{BufferMasks, Kernel};
use slicemask_simd::{AnyKernel, Backend};
use slicemask_std::synthetic::{uniform_boxes, SplitMix64 as Rng};
use slicemask_std::GrowableMasks;

const OPTIONS: [Options; 6] = [
    Options::PLAIN,
    Options::PLAIN.with_summaries(true),
    Options::PLAIN.with_curve_ids(true),
    Options::PLAIN.with_summaries(true).with_curve_ids(true),
    Options::PLAIN.with_layout(Layout::PrefixSuffix),
    Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true)
        .with_curve_ids(true),
];

/// Object counts giving `W` = 1, 2, 3, 4 (every arm of the fast path's match on a runtime
/// `W`), 5 and 70 (past one summary word and one stack chunk).
const COUNTS: [usize; 6] = [40, 100, 150, 250, 300, 4_420];

fn grid() -> Grid<3> {
    Grid::new(Aabb::new([0.0; 3], [1.0; 3]), [6, 5, 7]).unwrap()
}

/// Ids whose slice range meets `range` on every axis, from the boxes alone.
fn brute(grid: &Grid<3>, boxes: &[Aabb<3>], range: &CellRange<3>) -> BTreeSet<ObjectId> {
    (0..boxes.len() as ObjectId)
        .filter(|&id| grid.cover(&boxes[id as usize]).unwrap().overlaps(range))
        .collect()
}

/// Checks every consumer of `c` against `want` (and `exact_want` after `.exact(boxes)`).
fn check_candidates<S: Storage, K: Kernel>(
    bm: &BinaryMasks<3, S, K>,
    c: slicemask::Candidates<'_, 3, S, K>,
    boxes: &[Aabb<3>],
    want: &BTreeSet<ObjectId>,
    what: &str,
) {
    let iterated: Vec<ObjectId> = c.iter().collect();
    let mut visited = Vec::new();
    let flow = c.for_each(|id| {
        visited.push(id);
        ControlFlow::<()>::Continue(())
    });
    assert!(flow.is_continue(), "{what}");
    assert_eq!(iterated, visited, "{what}: iter vs for_each");
    assert_eq!(
        iterated.iter().copied().collect::<BTreeSet<_>>(),
        *want,
        "{what}: vs brute force"
    );
    assert_eq!(iterated.len(), want.len(), "{what}: an id twice");
    assert_eq!(c.count(), want.len(), "{what}: count");
    assert_eq!(c.any(), !want.is_empty(), "{what}: any");
    // Stopping returns the visitor's value, at the first id.
    let first = c.for_each(ControlFlow::Break);
    assert_eq!(
        first.break_value(),
        iterated.first().copied(),
        "{what}: break"
    );
    // The third id, if any, stops the walk and is returned.
    let mut seen = 0;
    let third = c.for_each(|id| {
        seen += 1;
        if seen == 3 {
            ControlFlow::Break(id)
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(
        third.break_value(),
        iterated.get(2).copied(),
        "{what}: break at 3"
    );
    // The mask names the same objects through the slots.
    let mut mask = vec![!0u64; bm.words_per_mask()];
    c.write_mask(&mut mask).unwrap();
    let from_mask: BTreeSet<ObjectId> = (0..64 * mask.len())
        .filter(|&slot| mask[slot / 64] >> (slot % 64) & 1 == 1)
        .map(|slot| bm.id_of_slot(slot).expect("mask bit of a live slot"))
        .collect();
    assert_eq!(from_mask, *want, "{what}: write_mask");
    let mut short = vec![7u64; bm.words_per_mask() + 1];
    assert!(c.write_mask(&mut short).is_err(), "{what}: long buffer");
    assert!(short.iter().all(|&w| w == 7), "{what}: wrote on error");

    let query = c.query();
    let exact_want: BTreeSet<ObjectId> = want
        .iter()
        .copied()
        .filter(|&id| boxes[id as usize].intersects(&query))
        .collect();
    let exact = c.exact(boxes);
    let exact_iter: Vec<ObjectId> = exact.iter().collect();
    let mut exact_visited = Vec::new();
    let _ = exact.for_each(|id| {
        exact_visited.push(id);
        ControlFlow::<()>::Continue(())
    });
    assert_eq!(exact_iter, exact_visited, "{what}: exact iter vs for_each");
    // The exact visit tests a batch of words ahead of the visitor: stopping at the k-th
    // id still returns exactly that id, for a k in the first word, a later one and the last.
    for k in [1, 3, 70, exact_iter.len()] {
        let mut seen = 0;
        let stopped = exact.for_each(|id| {
            seen += 1;
            if seen == k {
                ControlFlow::Break(id)
            } else {
                ControlFlow::Continue(())
            }
        });
        assert_eq!(
            stopped.break_value(),
            exact_iter.get(k.wrapping_sub(1)).copied(),
            "{what}: exact break at {k}"
        );
        assert_eq!(
            seen,
            k.min(exact_iter.len()),
            "{what}: visits before break at {k}"
        );
    }
    assert_eq!(
        exact_iter.iter().copied().collect::<BTreeSet<_>>(),
        exact_want,
        "{what}: exact"
    );
    assert_eq!(exact.count(), exact_want.len(), "{what}: exact count");
    assert_eq!(exact.any(), !exact_want.is_empty(), "{what}: exact any");
    let mut exact_mask = vec![0u64; bm.words_per_mask()];
    exact.write_mask(&mut exact_mask).unwrap();
    let exact_from_mask: BTreeSet<ObjectId> = (0..64 * exact_mask.len())
        .filter(|&slot| exact_mask[slot / 64] >> (slot % 64) & 1 == 1)
        .filter_map(|slot| bm.id_of_slot(slot))
        .collect();
    assert_eq!(exact_from_mask, exact_want, "{what}: exact write_mask");
    // A caller's own box source (neither a slice nor stored boxes) gives the same answers.
    let own = c.exact(ById(boxes.to_vec()));
    let own_iter: Vec<ObjectId> = own.iter().collect();
    let mut own_visited = Vec::new();
    let _ = own.for_each(|id| {
        own_visited.push(id);
        ControlFlow::<()>::Continue(())
    });
    assert_eq!(own_iter, exact_iter, "{what}: own source iter");
    assert_eq!(own_visited, exact_iter, "{what}: own source for_each");
    assert_eq!(own.count(), exact_want.len(), "{what}: own source count");
    let mut own_mask = vec![0u64; bm.words_per_mask()];
    own.write_mask(&mut own_mask).unwrap();
    assert_eq!(own_mask, exact_mask, "{what}: own source write_mask");
}

/// A box source of the caller's own: boxes by id in a `Vec` it owns.
struct ById(Vec<Aabb<3>>);

impl BoxSource<3> for ById {
    fn overlaps(&self, id: ObjectId, query: &Aabb<3>) -> bool {
        self.0.get(id as usize).is_some_and(|b| b.intersects(query))
    }

    fn get(&self, id: ObjectId) -> Option<Aabb<3>> {
        self.0.get(id as usize).copied()
    }
}

fn check_scene<S: Storage, K: Kernel>(bm: &BinaryMasks<3, S, K>, boxes: &[Aabb<3>], seed: u64) {
    let grid = *bm.grid();
    let what = format!("{:?}, {} objects", bm.options(), boxes.len());
    // A sample of cells, and every cell on small scenes.
    let mut rng = Rng::new(seed);
    let all: Vec<[u32; 3]> = CellRange {
        lo: [0; 3],
        hi: grid.slices().map(|m| m - 1),
    }
    .cells()
    .collect();
    let step = if boxes.len() > 500 { 17 } else { 1 };
    for &cell in all.iter().step_by(step) {
        let want = brute(&grid, boxes, &CellRange { lo: cell, hi: cell });
        let c = bm.cell(cell).unwrap();
        check_candidates(bm, c, boxes, &want, &format!("{what}: cell {cell:?}"));
    }
    for size in [0.05f32, 0.3, 0.9] {
        for q in uniform_boxes::<3>(6, size, rng.next_u64()) {
            let want = brute(&grid, boxes, &grid.cover(&q).unwrap());
            let c = bm.overlapping(&q).unwrap();
            check_candidates(bm, c, boxes, &want, &format!("{what}: box {q:?}"));
        }
    }
    // Pairs: every two objects whose slice ranges meet, once, as (a, b) with a < b.
    if boxes.len() <= 500 {
        let ranges: Vec<CellRange<3>> = boxes.iter().map(|b| grid.cover(b).unwrap()).collect();
        let mut want = BTreeSet::new();
        let mut exact_want = BTreeSet::new();
        for a in 0..boxes.len() {
            for b in a + 1..boxes.len() {
                if ranges[a].overlaps(&ranges[b]) {
                    want.insert((a as ObjectId, b as ObjectId));
                    if boxes[a].intersects(&boxes[b]) {
                        exact_want.insert((a as ObjectId, b as ObjectId));
                    }
                }
            }
        }
        let mut got = Vec::new();
        let _ = bm.pairs().for_each(|a, b| {
            got.push((a, b));
            ControlFlow::<()>::Continue(())
        });
        assert_eq!(got.len(), want.len(), "{what}: a pair twice");
        assert_eq!(
            got.into_iter().collect::<BTreeSet<_>>(),
            want,
            "{what}: pairs"
        );
        assert_eq!(bm.pairs().count(), want.len(), "{what}: pair count");
        let mut exact = BTreeSet::new();
        let _ = bm.pairs().exact(boxes).for_each(|a, b| {
            exact.insert((a, b));
            ControlFlow::<()>::Continue(())
        });
        assert_eq!(exact, exact_want, "{what}: exact pairs");
        assert_eq!(bm.pairs().exact(boxes).count(), exact_want.len());
        let first = bm.pairs().for_each(|a, b| ControlFlow::Break((a, b)));
        assert_eq!(first.break_value().is_some(), !want.is_empty());
    }
}

#[test]
fn every_consumer_agrees_with_brute_force() {
    let grid = grid();
    for (k, &n) in COUNTS.iter().enumerate() {
        let boxes = uniform_boxes::<3>(n, 0.15, 11 + k as u64);
        for options in OPTIONS {
            let shape = options.shape(&grid, n);
            let mut buf = vec![0u64; shape.words()];
            let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
            let mut bm: BufferMasks<'_, 3> =
                BinaryMasks::with_options(grid, storage, options).unwrap();
            bm.build(&boxes).unwrap();
            check_scene(&bm, &boxes, 5 + k as u64);
            // The same answers through every SIMD backend this CPU has.
            let mut bm = bm.with_kernel(AnyKernel::best());
            // (Every backend on the small scenes; the best one on the large scene, to
            // keep the debug-build test under a minute.)
            let backends: Vec<Backend> = if n > 500 {
                vec![Backend::best()]
            } else {
                Backend::available().collect()
            };
            for backend in backends {
                bm = bm.with_kernel(AnyKernel::new(backend).expect("available"));
                check_scene(&bm, &boxes, 5 + k as u64);
            }
        }
    }
}

#[test]
fn candidates_own_their_plan() {
    let grid = grid();
    let boxes = uniform_boxes::<3>(50, 0.2, 3);
    let mut bm = slicemask::FixedMasks::<3, 8, 1>::new(grid, Default::default()).unwrap();
    bm.build(&boxes).unwrap();
    // An iterator kept past the statement that made it.
    let ids = bm.cell([2, 2, 2]).unwrap().into_iter();
    let want = brute(
        &grid,
        &boxes,
        &CellRange {
            lo: [2; 3],
            hi: [2; 3],
        },
    );
    assert_eq!(ids.collect::<BTreeSet<_>>(), want);
    assert!(!want.is_empty());
}

/// Ids of `live` objects whose slice range meets `range`.
fn brute_live(
    grid: &Grid<3>,
    boxes: &[Aabb<3>],
    live: &[bool],
    range: &CellRange<3>,
) -> BTreeSet<ObjectId> {
    (0..boxes.len())
        .filter(|&id| live[id] && grid.cover(&boxes[id]).unwrap().overlaps(range))
        .map(|id| id as ObjectId)
        .collect()
}

/// Every consumer of small and large box queries and of a sample of cells against brute
/// force over the live objects.
fn check_live<S: Storage, K: Kernel>(
    bm: &BinaryMasks<3, S, K>,
    boxes: &[Aabb<3>],
    live: &[bool],
    seed: u64,
    what: &str,
) {
    let grid = *bm.grid();
    let mut rng = Rng::new(seed);
    for _ in 0..4 {
        let cell = grid.slices().map(|m| rng.below(u64::from(m)) as u32);
        let want = brute_live(&grid, boxes, live, &CellRange { lo: cell, hi: cell });
        let c = bm.cell(cell).unwrap();
        check_candidates(bm, c, boxes, &want, &format!("{what}: cell {cell:?}"));
    }
    for size in [0.01f32, 0.04, 0.3] {
        for q in uniform_boxes::<3>(3, size, rng.next_u64()) {
            let want = brute_live(&grid, boxes, live, &grid.cover(&q).unwrap());
            let c = bm.overlapping(&q).unwrap();
            check_candidates(bm, c, boxes, &want, &format!("{what}: box {q:?}"));
        }
    }
    bm.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
}

/// Over 16,384 objects a growable index keeps coarse summaries (one bit per summary word)
/// and queries start from them: every consumer agrees with brute force after a build, after
/// removing most objects (zero summary words), after moves, after growing by inserts (the
/// coarse words rebuilt at each reserve) and after a snapshot round trip; past 262,144
/// objects a mask has two coarse words.
#[test]
fn coarse_summaries_agree_with_brute_force() {
    let grid = Grid::new(Aabb::new([0.0; 3], [1.0; 3]), [24, 20, 28]).unwrap();
    let summaries = Options::PLAIN.with_summaries(true);
    let cases = [
        (20_000, summaries),
        (20_000, summaries.with_curve_ids(true)),
        (20_000, summaries.with_layout(Layout::PrefixSuffix)),
        (
            280_000,
            summaries
                .with_layout(Layout::PrefixSuffix)
                .with_curve_ids(true),
        ),
    ];
    for (k, (n, options)) in cases.into_iter().enumerate() {
        let what = format!("{options:?}, {n} objects");
        let mut boxes = uniform_boxes::<3>(n, 0.01, 40 + k as u64);
        let mut live = vec![true; n];
        let mut bm = GrowableMasks::with_options(grid, n, options).unwrap();
        bm.build(&boxes).unwrap();
        // The coarse words are there: the memory report counts them.
        let w = bm.words_per_mask();
        let (sw, cw) = (w.div_ceil(64), w.div_ceil(64 * 64));
        assert!(sw > 4);
        assert_eq!(
            bm.memory_report().bm_summary_bytes,
            bm.mask_count() * (sw + cw) * 8,
            "{what}"
        );
        check_live(&bm, &boxes, &live, k as u64, &format!("{what}: built"));
        // Nine in ten removed, in runs: whole summary words go to zero.
        let mut rng = Rng::new(k as u64);
        for id in 0..n {
            if (id / 700) % 10 != 0 || rng.below(4) == 0 {
                bm.remove(id as ObjectId).unwrap();
                live[id] = false;
            }
        }
        check_live(
            &bm,
            &boxes,
            &live,
            10 + k as u64,
            &format!("{what}: removed"),
        );
        // Moves of live objects, far and near.
        let targets = uniform_boxes::<3>(300, 0.01, 77 + k as u64);
        let movers: Vec<usize> = (0..n).filter(|&id| live[id]).step_by(7).take(300).collect();
        for (&id, b) in movers.iter().zip(&targets) {
            bm.move_to(id as ObjectId, b).unwrap();
            boxes[id] = *b;
        }
        check_live(&bm, &boxes, &live, 20 + k as u64, &format!("{what}: moved"));
        // A snapshot reopens with the same answers (its coarse words recomputed).
        let json = serde_json::to_string(&bm.snapshot()).unwrap();
        let read: slicemask_std::snapshot::OwnedSnapshot<3> = serde_json::from_str(&json).unwrap();
        let reopened = read.into_index().unwrap();
        check_live(
            &reopened,
            &boxes,
            &live,
            30 + k as u64,
            &format!("{what}: reopened"),
        );
    }
    // Growing by inserts from a small capacity: each reserve rebuilds the coarse words.
    let options = summaries.with_layout(Layout::PrefixSuffix);
    let boxes = uniform_boxes::<3>(40_000, 0.01, 9);
    let mut bm = GrowableMasks::with_options(grid, 64, options).unwrap();
    for b in &boxes {
        bm.insert(b).unwrap();
    }
    assert!(bm.words_per_mask() > 256);
    check_live(
        &bm,
        &boxes,
        &vec![true; boxes.len()],
        50,
        "grown by inserts",
    );
}

/// Live objects' exact answers by brute force, for `check_exact`.
fn brute_exact(boxes: &[Aabb<3>], live: &[bool], q: &Aabb<3>) -> Vec<ObjectId> {
    (0..boxes.len())
        .filter(|&i| live[i] && boxes[i].intersects(q))
        .map(|i| i as ObjectId)
        .collect()
}

/// Exact box queries and the exact pair count of a growable index that keeps its boxes:
/// from its own boxes, through `boxes_or`, and from the caller's, all as brute force.
fn check_exact(bm: &GrowableMasks<3>, boxes: &[Aabb<3>], live: &[bool], seed: u64, what: &str) {
    let own = bm.boxes().unwrap_or_else(|e| panic!("{what}: {e}"));
    for size in [0.01f32, 0.05, 0.3] {
        for q in uniform_boxes::<3>(12, size, seed ^ size.to_bits() as u64) {
            let want = brute_exact(boxes, live, &q);
            let sorted = |mut v: Vec<ObjectId>| {
                v.sort_unstable();
                v
            };
            let c = bm.overlapping(&q).unwrap();
            let stored = sorted(c.exact(own).iter().collect());
            assert_eq!(stored, want, "{what}: stored boxes, {q:?}");
            assert_eq!(c.exact(bm.boxes_or(boxes)).count(), want.len(), "{what}");
            assert_eq!(c.exact(boxes).count(), want.len(), "{what}: caller's");
        }
    }
    let mut pairs = 0;
    for a in 0..boxes.len() {
        for b in a + 1..boxes.len() {
            pairs += usize::from(live[a] && live[b] && boxes[a].intersects(&boxes[b]));
        }
    }
    assert_eq!(bm.pairs().exact(own).count(), pairs, "{what}: pairs");
    for (id, b) in boxes.iter().enumerate() {
        let kept = bm.stored_box(id as ObjectId);
        assert_eq!(kept, live[id].then_some(*b), "{what}: stored box of {id}");
    }
    bm.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
}

/// A growable index can keep its boxes (the chooser's pick for box queries on large
/// scenes): grown by inserts from one word (the box blocks carried over at each reserve),
/// after removals and moves, and reopened from a snapshot, its exact answers from its own
/// boxes are the brute-force ones. Without the option `boxes_or` hands on the caller's.
#[test]
fn growable_stored_boxes_answer_as_brute_force() {
    let grid = Grid::new(Aabb::new([0.0; 3], [1.0; 3]), [24, 20, 28]).unwrap();
    let cases = [
        Options::PLAIN.with_stored_boxes(true),
        Options::PLAIN
            .with_layout(Layout::PrefixSuffix)
            .with_summaries(true)
            .with_curve_ids(true)
            .with_stored_boxes(true),
    ];
    for (k, options) in cases.into_iter().enumerate() {
        let what = format!("{options:?}");
        let n = 2_000;
        let mut boxes = uniform_boxes::<3>(n, 0.03, 60 + k as u64);
        let mut live = vec![true; n];
        let mut bm = GrowableMasks::with_options(grid, 64, options).unwrap();
        for b in &boxes {
            bm.insert(b).unwrap();
        }
        assert!(bm.words_per_mask() >= n / 64, "{what}: grew");
        assert_eq!(
            bm.memory_report().bm_box_bytes,
            24 * 64 * bm.words_per_mask(),
            "{what}"
        );
        check_exact(&bm, &boxes, &live, k as u64, &format!("{what}: inserted"));
        let mut rng = Rng::new(k as u64);
        for id in (0..n).filter(|id| id % 5 == 0) {
            bm.remove(id as ObjectId).unwrap();
            live[id] = false;
        }
        let targets = uniform_boxes::<3>(200, 0.03, 90 + k as u64);
        for b in &targets {
            let id = loop {
                let id = rng.below(n as u64) as usize;
                if live[id] {
                    break id;
                }
            };
            bm.move_to(id as ObjectId, b).unwrap();
            boxes[id] = *b;
        }
        check_exact(&bm, &boxes, &live, 10 + k as u64, &format!("{what}: moved"));
        let json = serde_json::to_string(&bm.snapshot()).unwrap();
        let read: slicemask_std::snapshot::OwnedSnapshot<3> = serde_json::from_str(&json).unwrap();
        // A snapshot whose boxes were cut short is a shape error.
        let mut short = read.clone();
        short.boxes.pop();
        assert!(short.into_index().is_err(), "{what}: short boxes");
        let reopened = read.into_index().unwrap();
        assert!(reopened.keeps_boxes());
        check_exact(
            &reopened,
            &boxes,
            &live,
            20 + k as u64,
            &format!("{what}: reopened"),
        );
    }
    // Without stored boxes, `boxes_or` is the caller's slice.
    let boxes = uniform_boxes::<3>(300, 0.05, 5);
    let mut bm = GrowableMasks::with_options(grid, 300, Options::PLAIN).unwrap();
    bm.build(&boxes).unwrap();
    assert!(matches!(
        bm.boxes_or(&boxes),
        slicemask::ExactBoxes::Given(_)
    ));
    let q = Aabb::new([0.2; 3], [0.5; 3]);
    let want = brute_exact(&boxes, &[true; 300], &q);
    let mut got: Vec<ObjectId> = bm
        .overlapping(&q)
        .unwrap()
        .exact(bm.boxes_or(&boxes))
        .iter()
        .collect();
    got.sort_unstable();
    assert_eq!(got, want);
}
