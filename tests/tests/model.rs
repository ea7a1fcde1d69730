//! Insert / remove / move / build / clear sequences against the brute-force model, with
//! every error compared and the index checked unchanged after each failed call.

use proptest::prelude::*;
use slicemask::storage::ArrayStorage;
use slicemask::{Aabb, BinaryMasks, Error, Grid, Layout, ObjectId, Options};
use slicemask_std::baseline::{BruteForce, ResidencyMasks, UniformGrid};
use slicemask_std::GrowableMasks;
use slicemask_std::SpatialIndex;
use slicemask_tests::{answers, any_box, box_in_unit, cell_ids};

#[derive(Clone, Debug)]
enum Op {
    Insert(Aabb<2>),
    Remove(ObjectId),
    Move(ObjectId, Aabb<2>),
    Build(Vec<Aabb<2>>),
    Clear,
    Cell([u32; 2]),
    Query(Aabb<2>),
    Reorder,
}

fn op() -> impl Strategy<Value = Op> {
    let good = box_in_unit::<2>(6);
    prop_oneof![
        6 => good.clone().prop_map(Op::Insert),
        2 => any_box::<2>(6).prop_map(Op::Insert),
        3 => (0u32..80).prop_map(Op::Remove),
        4 => (0u32..80, good.clone()).prop_map(|(i, b)| Op::Move(i, b)),
        1 => (0u32..80, any_box::<2>(6)).prop_map(|(i, b)| Op::Move(i, b)),
        1 => proptest::collection::vec(good.clone(), 0..40).prop_map(Op::Build),
        1 => proptest::collection::vec(any_box::<2>(6), 1..4).prop_map(Op::Build),
        1 => Just(Op::Clear),
        2 => (0u32..8, 0u32..8).prop_map(|(x, y)| Op::Cell([x, y])),
        2 => any_box::<2>(6).prop_map(Op::Query),
        1 => Just(Op::Reorder),
    ]
}

type Fixed = BinaryMasks<2, ArrayStorage<2, 6, 2>>;
/// Prefix/suffix masks with summaries, in arrays (12 masks per axis, 1 summary word).
type FixedPs = BinaryMasks<2, ArrayStorage<2, 12, 2, 1>>;
/// Curve-ordered ids with summaries, in arrays.
type FixedCurve = BinaryMasks<2, ArrayStorage<2, 6, 2, 1, 2>>;

/// Every word of an index: live mask, masks, summaries.
fn words<S: slicemask::Storage, K: slicemask::Kernel>(bm: &BinaryMasks<2, S, K>) -> Vec<u64> {
    [bm.live_mask(), bm.mask_words(), bm.summary_words()].concat()
}

fn apply(ix: &mut dyn SpatialIndex<2>, op: &Op) -> Result<Vec<ObjectId>, Error> {
    match op {
        Op::Insert(b) => ix.insert(b).map(|id| vec![id]),
        Op::Remove(id) => ix.remove(*id).map(|()| vec![]),
        Op::Move(id, b) => ix.move_to(*id, b).map(|()| vec![]),
        Op::Build(boxes) => ix.build(boxes).map(|()| vec![]),
        Op::Clear => {
            ix.clear();
            Ok(vec![])
        }
        Op::Cell(c) => cell_ids(ix, *c),
        Op::Query(q) => slicemask_tests::box_ids(ix, q),
        Op::Reorder => Ok(vec![]),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn sequences_agree_with_the_model(ops in proptest::collection::vec(op(), 1..60)) {
        let grid = Grid::new(Aabb::new([0.0; 2], [1.0; 2]), [6, 5]).unwrap();
        let mut model = BruteForce::new(grid);
        let mut fixed: Fixed = BinaryMasks::new(grid, ArrayStorage::new()).unwrap();
        let options = Options::PLAIN.with_layout(Layout::PrefixSuffix).with_summaries(true);
        let mut fixed_ps: FixedPs = BinaryMasks::with_options(grid, ArrayStorage::new(), options).unwrap();
        let mut grow_summaries = GrowableMasks::with_options(grid, 1, Options::PLAIN.with_summaries(true)).unwrap();
        let curve = Options::PLAIN.with_summaries(true).with_curve_ids(true);
        let mut fixed_curve: FixedCurve = BinaryMasks::with_options(grid, ArrayStorage::new(), curve).unwrap();
        let mut grow_curve = GrowableMasks::with_options(grid, 1, curve.with_layout(Layout::PrefixSuffix)).unwrap();
        // Every live object's box, by id, for `reorder`.
        let mut boxes: Vec<Aabb<2>> = Vec::new();
        let mut grow = GrowableMasks::new(grid);
        let mut ss = UniformGrid::new(grid).unwrap();
        let mut rm = ResidencyMasks::new(grid).unwrap();
        let queries = [Aabb::new([0.2, 0.2], [0.6, 0.9])];
        for op in &ops {
            let before_words = words(&fixed);
            let before_ps = words(&fixed_ps);
            let before_grown = [words(&grow), words(&grow_summaries), words(&grow_curve)];
            let before = answers(&model, &queries, 130);
            let want = apply(&mut model, op);
            match (op, &want) {
                (Op::Insert(b), Ok(ids)) => {
                    let id = ids[0] as usize;
                    boxes.resize(boxes.len().max(id + 1), *b);
                    boxes[id] = *b;
                }
                (Op::Move(id, b), Ok(_)) => boxes[*id as usize] = *b,
                (Op::Build(new), Ok(_)) => boxes = new.clone(),
                (Op::Reorder, _) => {
                    fixed_curve.reorder(&boxes).unwrap();
                    grow_curve.reorder(&boxes).unwrap();
                }
                _ => {}
            }
            // At most 60 inserts or 40 boxes a build: the fixed index (128 slots) never fills
            // here; capacity has its own test.
            let got_fixed = apply(&mut fixed, op);
            prop_assert_eq!(&got_fixed, &want, "fixed BM on {:?}", op);
            prop_assert_eq!(&apply(&mut fixed_ps, op), &want, "fixed prefix/suffix BM on {:?}", op);
            if want.is_err() {
                prop_assert_eq!(words(&fixed), before_words.clone(), "fixed BM changed by failed {:?}", op);
                prop_assert_eq!(words(&fixed_ps), before_ps.clone(), "prefix/suffix BM changed by failed {:?}", op);
            }
            let before_curve = words(&fixed_curve);
            let got_curve = if matches!(op, Op::Reorder) { want.clone() } else { apply(&mut fixed_curve, op) };
            prop_assert_eq!(&got_curve, &want, "curve-ordered BM on {:?}", op);
            if want.is_err() {
                prop_assert_eq!(words(&fixed_curve), before_curve, "curve BM changed by failed {:?}", op);
            }
            for ix in [&mut grow as &mut dyn SpatialIndex<2>, &mut grow_summaries, &mut grow_curve, &mut ss, &mut rm] {
                let got = apply(ix, op);
                prop_assert_eq!(&got, &want, "{} on {:?}", ix.method(), op);
                if want.is_err() {
                    prop_assert_eq!(answers(ix, &queries, 130), before.clone(), "{} changed by failed {:?}", ix.method(), op);
                }
            }
            if want.is_err() {
                let grown = [words(&grow), words(&grow_summaries), words(&grow_curve)];
                for (name, (after, before)) in ["growable", "growable with summaries", "growable curve-ordered"].iter().zip(grown.iter().zip(&before_grown)) {
                    prop_assert_eq!(after, before, "{} BM's words changed by failed {:?}", name, op);
                }
            }
            fixed.validate().unwrap();
            fixed_ps.validate().unwrap();
            grow.validate().unwrap();
            grow_summaries.validate().unwrap();
            fixed_curve.validate().unwrap();
            grow_curve.validate().unwrap();
        }
        let want = answers(&model, &queries, 130);
        prop_assert_eq!(answers(&fixed, &queries, 130), want.clone());
        prop_assert_eq!(answers(&fixed_ps, &queries, 130), want.clone());
        prop_assert_eq!(answers(&grow_summaries, &queries, 130), want.clone());
        prop_assert_eq!(answers(&fixed_curve, &queries, 130), want.clone());
        prop_assert_eq!(answers(&grow_curve, &queries, 130), want.clone());
        prop_assert_eq!(answers(&grow, &queries, 130), want.clone());
        prop_assert_eq!(answers(&ss, &queries, 130), want.clone());
        prop_assert_eq!(answers(&rm, &queries, 130), want);
    }
}

proptest! {
    /// Moves on the general path (an axis of more than 64 slices, where a move finds the
    /// old slices and rewrites runs of masks, or more than 4 words a mask) leave exactly the
    /// words a fresh build of the final boxes has: both layouts, with and without
    /// summaries, one and five words a mask.
    #[test]
    fn moves_leave_the_words_a_build_gives(
        n in prop_oneof![Just(40usize), Just(300usize)],
        seed in 0u64..1000,
        moves in proptest::collection::vec((0usize..300, box_in_unit::<2>(70)), 1..40),
        prefix_suffix in any::<bool>(),
        summaries in any::<bool>(),
    ) {
        let grid = Grid::new(Aabb::new([0.0; 2], [1.0; 2]), [70, 9]).unwrap();
        let layout = if prefix_suffix { Layout::PrefixSuffix } else { Layout::Slices };
        let options = Options::PLAIN.with_layout(layout).with_summaries(summaries);
        let mut boxes = slicemask_std::synthetic::uniform_boxes::<2>(n, 0.1, seed);
        let mut moved = GrowableMasks::with_options(grid, n, options).unwrap();
        moved.build(&boxes).unwrap();
        for (id, b) in &moves {
            let id = id % n;
            moved.move_to(id as ObjectId, b).unwrap();
            boxes[id] = *b;
        }
        let mut built = GrowableMasks::with_options(grid, n, options).unwrap();
        built.build(&boxes).unwrap();
        prop_assert!(moved.validate().is_ok());
        prop_assert_eq!(words(&moved), words(&built));
    }
}
