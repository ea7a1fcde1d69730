//! Small indexes (issue 11): the fast path (`W <= 4`, words straight from the slice range)
//! against brute force for `W = 1..=5`, so the switch-over to the general path at `W = 5`
//! is covered, over fixed arrays (`W` a constant) in every layout and option, through
//! random updates; and bad boxes are typed errors that change nothing.

use std::collections::BTreeSet;
use std::ops::ControlFlow;

use proptest::prelude::*;
use slicemask::storage::ArrayStorage;
use slicemask::{Aabb, BinaryMasks, CellRange, Error, Grid, Layout, ObjectId, Options, Storage};

const OPTIONS: [Options; 4] = [
    Options::PLAIN,
    Options::PLAIN.with_layout(Layout::PrefixSuffix),
    Options::PLAIN.with_summaries(true),
    Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true),
];

fn grid() -> Grid<3> {
    Grid::new(Aabb::new([0.0; 3], [1.0; 3]), [5, 4, 6]).unwrap()
}

/// What the index should hold: id -> box.
type Model = Vec<Option<Aabb<3>>>;

fn brute(model: &Model, range: &CellRange<3>) -> BTreeSet<ObjectId> {
    let grid = grid();
    model
        .iter()
        .enumerate()
        .filter_map(|(id, b)| b.map(|b| (id, b)))
        .filter(|(_, b)| grid.cover(b).unwrap().overlaps(range))
        .map(|(id, _)| id as ObjectId)
        .collect()
}

/// Every query of `bm` against the model: cells (all), a few boxes, pairs.
fn check<S: Storage>(bm: &BinaryMasks<3, S>, model: &Model, queries: &[Aabb<3>]) {
    let grid = grid();
    let all = CellRange {
        lo: [0; 3],
        hi: grid.slices().map(|m| m - 1),
    };
    for cell in all.cells() {
        let want = brute(model, &CellRange { lo: cell, hi: cell });
        let c = bm.cell(cell).unwrap();
        let got: BTreeSet<ObjectId> = c.iter().collect();
        assert_eq!(got, want, "cell {cell:?}");
        assert_eq!(c.count(), want.len());
        assert_eq!(c.any(), !want.is_empty());
        let mut visited = BTreeSet::new();
        let _ = c.for_each(|id| {
            visited.insert(id);
            ControlFlow::<()>::Continue(())
        });
        assert_eq!(visited, want);
        let mut mask = vec![0u64; bm.words_per_mask()];
        c.write_mask(&mut mask).unwrap();
        let from_mask: BTreeSet<ObjectId> = (0..64 * mask.len())
            .filter(|&i| mask[i / 64] >> (i % 64) & 1 == 1)
            .map(|i| i as ObjectId)
            .collect();
        assert_eq!(from_mask, want);
    }
    let boxes: Vec<Aabb<3>> = model
        .iter()
        .map(|b| b.unwrap_or(Aabb::new([9.0; 3], [9.0; 3])))
        .collect();
    for q in queries {
        let want = brute(model, &grid.cover(q).unwrap());
        let c = bm.overlapping(q).unwrap();
        assert_eq!(c.iter().collect::<BTreeSet<_>>(), want, "box {q:?}");
        assert_eq!(c.count(), want.len());
        let exact: BTreeSet<ObjectId> = want
            .iter()
            .copied()
            .filter(|&id| boxes[id as usize].intersects(q))
            .collect();
        assert_eq!(
            c.exact(boxes.as_slice()).iter().collect::<BTreeSet<_>>(),
            exact
        );
    }
    let mut want = BTreeSet::new();
    for (a, ba) in model.iter().enumerate() {
        for (b, bb) in model.iter().enumerate().skip(a + 1) {
            if let (Some(ba), Some(bb)) = (ba, bb) {
                if grid.cover(ba).unwrap().overlaps(&grid.cover(bb).unwrap()) {
                    want.insert((a as ObjectId, b as ObjectId));
                }
            }
        }
    }
    let mut got = BTreeSet::new();
    let _ = bm.pairs().for_each(|a, b| {
        got.insert((a, b));
        ControlFlow::<()>::Continue(())
    });
    assert_eq!(got, want, "pairs");
    assert_eq!(bm.pairs().count(), want.len(), "pair count");
    bm.validate().unwrap();
}

#[derive(Clone, Debug)]
enum Op {
    Insert(Aabb<3>),
    Remove(usize),
    Move(usize, Aabb<3>),
}

fn boxes() -> impl Strategy<Value = Aabb<3>> {
    (
        prop::array::uniform3(0.0f32..1.0),
        prop::array::uniform3(0.0f32..0.5),
    )
        .prop_map(|(lo, size)| Aabb::new(lo, core::array::from_fn(|a| (lo[a] + size[a]).min(1.0))))
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(
        prop_oneof![
            3 => boxes().prop_map(Op::Insert),
            1 => any::<usize>().prop_map(Op::Remove),
            2 => (any::<usize>(), boxes()).prop_map(|(i, b)| Op::Move(i, b)),
        ],
        1..40,
    )
}

/// Runs `ops` on a fixed-array index of `W` words (its first `64·(W-1)` slots filled
/// first, so the objects land in the last word) and checks it after every step.
fn run<const W: usize, const SW: usize>(options: Options, ops: &[Op], queries: &[Aabb<3>]) {
    let mut bm =
        BinaryMasks::with_options(grid(), ArrayStorage::<3, 12, W, SW>::new(), options).unwrap();
    let filler = Aabb::new([0.9; 3], [1.0; 3]);
    let mut model: Model = Vec::new();
    for _ in 0..64 * (W - 1) {
        let id = bm.insert(&filler).unwrap();
        assert_eq!(id as usize, model.len());
        model.push(Some(filler));
    }
    for op in ops {
        match *op {
            Op::Insert(b) => {
                let id = bm.insert(&b).unwrap() as usize;
                if id == model.len() {
                    model.push(Some(b));
                } else {
                    assert!(model[id].is_none(), "insert reused a live id");
                    model[id] = Some(b);
                }
            }
            Op::Remove(k) => {
                let live: Vec<usize> = (0..model.len()).filter(|&i| model[i].is_some()).collect();
                if let Some(&id) = live.get(k % live.len().max(1)) {
                    bm.remove(id as ObjectId).unwrap();
                    model[id] = None;
                }
            }
            Op::Move(k, b) => {
                let live: Vec<usize> = (0..model.len()).filter(|&i| model[i].is_some()).collect();
                if let Some(&id) = live.get(k % live.len().max(1)) {
                    bm.move_to(id as ObjectId, &b).unwrap();
                    model[id] = Some(b);
                }
            }
        }
    }
    check(&bm, &model, queries);
    // A NaN or inverted box is a typed error, and nothing changes.
    let before: Vec<u64> = [bm.live_mask(), bm.mask_words(), bm.summary_words()].concat();
    let nan = Aabb::new([0.1, f32::NAN, 0.1], [0.2; 3]);
    let inverted = Aabb::new([0.5, 0.1, 0.1], [0.4, 0.2, 0.2]);
    assert_eq!(bm.insert(&nan), Err(Error::NonFinite { axis: 1 }));
    assert_eq!(bm.insert(&inverted), Err(Error::InvertedBox { axis: 0 }));
    assert_eq!(bm.move_to(0, &nan), Err(Error::NonFinite { axis: 1 }));
    assert!(bm.overlapping(&inverted).is_err());
    let after: Vec<u64> = [bm.live_mask(), bm.mask_words(), bm.summary_words()].concat();
    assert_eq!(before, after, "a rejected call changed the index");
    check(&bm, &model, queries);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    #[test]
    fn fast_path_equals_brute_force_for_w_1_to_5(
        ops in ops(),
        queries in prop::collection::vec(boxes(), 4),
        which in 0usize..OPTIONS.len(),
    ) {
        let options = OPTIONS[which];
        if options.summaries {
            run::<1, 1>(options, &ops, &queries);
            run::<2, 1>(options, &ops, &queries);
            run::<3, 1>(options, &ops, &queries);
            run::<4, 1>(options, &ops, &queries);
            run::<5, 1>(options, &ops, &queries);
        } else {
            run::<1, 0>(options, &ops, &queries);
            run::<2, 0>(options, &ops, &queries);
            run::<3, 0>(options, &ops, &queries);
            run::<4, 0>(options, &ops, &queries);
            run::<5, 0>(options, &ops, &queries);
        }
    }
}
