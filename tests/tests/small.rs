//! Small indexes (issue 11): the fast path (`W <= 4`, words straight from the slice range)
//! against brute force for `W = 1..=5`, so the switch-over to the general path at `W = 5`
//! is covered, the medium path (`W <= 16`) for `W = 6..=17` over fixed arrays (`W` a
//! constant), and the summarized path (`W <= 256` with summaries) for `W = 17..=257` over a
//! caller's buffers, in every layout and option (curve ids and
//! stored boxes included), through random updates; stored boxes equal the boxes given and
//! give the same exact answers as the caller's; `validate()` catches a corrupted stored
//! box; and bad boxes are typed errors that change nothing.

use std::collections::BTreeSet;
use std::ops::ControlFlow;

use proptest::prelude::*;
use slicemask::storage::{box_floats, ArrayStorage, BufferStorage};
use slicemask::{
    Aabb, BinaryMasks, CellRange, Error, Grid, Inconsistency, Layout, ObjectId, Options, Storage,
    StorageMut,
};

const BASE_OPTIONS: [Options; 6] = [
    Options::PLAIN,
    Options::PLAIN.with_layout(Layout::PrefixSuffix),
    Options::PLAIN.with_summaries(true),
    Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true),
    Options::PLAIN.with_curve_ids(true),
    Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true)
        .with_curve_ids(true),
];

/// Every base option, without and with stored boxes.
fn options(which: usize) -> Options {
    let base = BASE_OPTIONS[which % BASE_OPTIONS.len()];
    base.with_stored_boxes(which >= BASE_OPTIONS.len())
}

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

/// Every way of consuming the answer `$answer` of a query of `$bm` (iterating, counting,
/// `any`, visiting, writing a mask) gives the ids `$want`. A macro: a cell's `Candidates`
/// and the `ExactCandidates` over stored boxes have these methods but share no trait.
macro_rules! assert_every_way {
    ($bm:expr, $answer:expr, $want:expr, $($what:tt)+) => {{
        let (bm, c, want) = ($bm, $answer, &$want);
        assert_eq!(&c.iter().collect::<BTreeSet<ObjectId>>(), want, $($what)+);
        assert_eq!(c.count(), want.len());
        assert_eq!(c.any(), !want.is_empty());
        let mut visited = BTreeSet::new();
        let _ = c.for_each(|id| {
            visited.insert(id);
            ControlFlow::<()>::Continue(())
        });
        assert_eq!(&visited, want);
        let mut mask = vec![0u64; bm.words_per_mask()];
        c.write_mask(&mut mask).unwrap();
        assert_eq!(&ids_of_mask(bm, &mask), want);
    }};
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
        assert_every_way!(bm, bm.cell(cell).unwrap(), want, "cell {cell:?}");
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
        let by_caller = c.exact(boxes.as_slice());
        assert_eq!(by_caller.iter().collect::<BTreeSet<_>>(), exact);
        assert_eq!(by_caller.count(), exact.len());
        if bm.keeps_boxes() {
            // The stored boxes: every way of consuming the exact answer agrees.
            let own = c.exact(bm.boxes().unwrap());
            assert_every_way!(bm, own, exact, "stored, box {q:?}");
        } else {
            assert_eq!(bm.boxes().err(), Some(Error::NoStoredBoxes));
        }
    }
    let mut want = BTreeSet::new();
    let covers: Vec<Option<CellRange<3>>> = model
        .iter()
        .map(|b| b.map(|b| grid.cover(&b).unwrap()))
        .collect();
    for (a, ra) in covers.iter().enumerate() {
        for (b, rb) in covers.iter().enumerate().skip(a + 1) {
            if let (Some(ra), Some(rb)) = (ra, rb) {
                if ra.overlaps(rb) {
                    want.insert((a as ObjectId, b as ObjectId));
                }
            }
        }
    }
    let mut in_order = Vec::new();
    let _ = bm.pairs().for_each(|a, b| {
        in_order.push((a, b));
        ControlFlow::<()>::Continue(())
    });
    let got: BTreeSet<_> = in_order.iter().copied().collect();
    assert_eq!(got, want, "pairs");
    if !bm.options().curve_ids {
        // Slots are ids: pairs come in increasing order, `a` first (the fuzz harness and
        // early stops rely on it), whatever the number of words.
        assert!(
            in_order.windows(2).all(|p| p[0] < p[1]),
            "pairs out of order: {in_order:?}"
        );
    }
    assert_eq!(bm.pairs().count(), want.len(), "pair count");
    let mut want_exact = BTreeSet::new();
    for &(a, b) in &want {
        if boxes[a as usize].intersects(&boxes[b as usize]) {
            want_exact.insert((a, b));
        }
    }
    let mut by_caller = BTreeSet::new();
    let _ = bm.pairs().exact(boxes.as_slice()).for_each(|a, b| {
        assert!(by_caller.insert((a, b)), "pair ({a}, {b}) visited twice");
        ControlFlow::<()>::Continue(())
    });
    assert_eq!(by_caller, want_exact, "exact pairs, caller's boxes");
    assert_eq!(bm.pairs().exact(boxes.as_slice()).count(), want_exact.len());
    if bm.keeps_boxes() {
        let mut own = BTreeSet::new();
        let _ = bm.pairs().exact(bm.boxes().unwrap()).for_each(|a, b| {
            assert!(own.insert((a, b)), "pair ({a}, {b}) visited twice");
            ControlFlow::<()>::Continue(())
        });
        assert_eq!(own, want_exact, "exact pairs, stored boxes");
        assert_eq!(
            bm.pairs().exact(bm.boxes().unwrap()).count(),
            want_exact.len()
        );
        for (id, b) in model.iter().enumerate() {
            assert_eq!(bm.stored_box(id as ObjectId), *b, "stored box of {id}");
        }
        let report = bm.memory_report();
        assert_eq!(report.bm_box_bytes, 2 * 3 * bm.capacity() * 4);
    } else {
        assert_eq!(bm.memory_report().bm_box_bytes, 0);
    }
    bm.validate().unwrap();
}

/// The ids of the slots set in `mask`.
fn ids_of_mask<S: Storage>(bm: &BinaryMasks<3, S>, mask: &[u64]) -> BTreeSet<ObjectId> {
    (0..64 * mask.len())
        .filter(|&i| mask[i / 64] >> (i % 64) & 1 == 1)
        .map(|i| bm.id_of_slot(i).expect("a set bit is a live slot"))
        .collect()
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
/// first, so the objects land in the last word) and checks it at the end.
/// The storage has room for summaries, the id map and boxes whatever the options; the
/// options decide what is kept.
fn run<const W: usize>(options: Options, ops: &[Op], queries: &[Aabb<3>]) {
    let bm = BinaryMasks::with_options(grid(), ArrayStorage::<3, 12, W, 1, W, W>::new(), options)
        .unwrap();
    exercise(bm, 64 * (W - 1), 1, ops, queries);
}

/// [`run`] over a caller's buffers of `w` words a mask (`W` known at run time, room for
/// every option), the fillers spread over every word: all but every 37th removed again.
fn run_buffers(options: Options, w: usize, ops: &[Op], queries: &[Aabb<3>]) {
    let shape = options.shape(&grid(), 64 * w);
    let mut words = vec![0u64; shape.words()];
    let mut floats = vec![0f32; box_floats(3, w)];
    let storage = BufferStorage::with_shape(&mut words, shape)
        .unwrap()
        .with_boxes(&mut floats);
    let bm = BinaryMasks::with_options(grid(), storage, options).unwrap();
    exercise(bm, 64 * (w - 1), 37, ops, queries);
}

/// Inserts `fillers` small boxes into `bm` (removing all but every `keep_every`-th again),
/// runs `ops`, and checks every query against brute force, and that bad boxes change
/// nothing.
fn exercise<S: StorageMut>(
    mut bm: BinaryMasks<3, S>,
    fillers: usize,
    keep_every: usize,
    ops: &[Op],
    queries: &[Aabb<3>],
) {
    let mut model: Model = Vec::new();
    for i in 0..fillers {
        // Small boxes on a lattice: every cell gets some, few pairs overlap (a thousand
        // boxes in one place would make every pair a candidate).
        let at = [i % 10, i / 10 % 10, i / 100 % 10].map(|k| k as f32 / 10.0 + 0.05);
        let filler = Aabb::new(at, at.map(|x| x + 0.01));
        let id = bm.insert(&filler).unwrap();
        assert_eq!(id as usize, model.len());
        model.push(Some(filler));
    }
    for id in (0..fillers).filter(|id| id % keep_every != 0) {
        bm.remove(id as ObjectId).unwrap();
        model[id] = None;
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
    let boxes_before = bm.as_storage().boxes().to_vec();
    let nan = Aabb::new([0.1, f32::NAN, 0.1], [0.2; 3]);
    let inverted = Aabb::new([0.5, 0.1, 0.1], [0.4, 0.2, 0.2]);
    assert_eq!(bm.insert(&nan), Err(Error::NonFinite { axis: 1 }));
    assert_eq!(bm.insert(&inverted), Err(Error::InvertedBox { axis: 0 }));
    assert_eq!(bm.move_to(0, &nan), Err(Error::NonFinite { axis: 1 }));
    assert!(bm.overlapping(&inverted).is_err());
    let after: Vec<u64> = [bm.live_mask(), bm.mask_words(), bm.summary_words()].concat();
    assert_eq!(before, after, "a rejected call changed the index");
    assert_eq!(
        boxes_before,
        bm.as_storage().boxes(),
        "a rejected call changed the stored boxes"
    );
    check(&bm, &model, queries);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    #[test]
    fn fast_path_equals_brute_force_for_w_1_to_5(
        ops in ops(),
        queries in prop::collection::vec(boxes(), 4),
        which in 0usize..2 * BASE_OPTIONS.len(),
    ) {
        let options = options(which);
        run::<1>(options, &ops, &queries);
        run::<2>(options, &ops, &queries);
        run::<3>(options, &ops, &queries);
        run::<4>(options, &ops, &queries);
        run::<5>(options, &ops, &queries);
    }

    /// The medium path (`4 < W <= 16`, words computed when the query is consumed) and its
    /// switch-over to the planned path at `W = 17`; `W = 6` and `15` leave its array part
    /// empty, `16` fills it.
    #[test]
    fn medium_path_equals_brute_force_for_w_6_to_17(
        ops in ops(),
        queries in prop::collection::vec(boxes(), 4),
        which in 0usize..2 * BASE_OPTIONS.len(),
    ) {
        let options = options(which);
        run::<6>(options, &ops, &queries);
        run::<15>(options, &ops, &queries);
        run::<16>(options, &ops, &queries);
        run::<17>(options, &ops, &queries);
    }
}

proptest! {
    // Fewer cases: each fills indexes of up to 16,448 slots (about 10 s a case unoptimised).
    #![proptest_config(ProptestConfig::with_cases(3))]

    /// The summarized path (`16 < W <= 256` with summaries: the summary words name the
    /// mask words worth computing) and its switch-over to the plan at `W = 257` (five
    /// summary words), `W` known at run time; 65 and 256 use two and four summary words.
    #[test]
    fn summarized_path_equals_brute_force_for_w_17_to_257(
        ops in ops(),
        queries in prop::collection::vec(boxes(), 4),
        which in 0usize..2 * BASE_OPTIONS.len(),
    ) {
        let options = options(which);
        for w in [17, 64, 65, 256, 257] {
            run_buffers(options, w, &ops, &queries);
        }
    }
}

/// Curve ids move slots under `reorder`; the stored boxes move with them.
#[test]
fn stored_boxes_follow_reorder() {
    let options = Options::PLAIN.with_curve_ids(true).with_stored_boxes(true);
    let mut bm =
        BinaryMasks::with_options(grid(), ArrayStorage::<3, 12, 2, 0, 2, 2>::new(), options)
            .unwrap();
    let boxes: Vec<Aabb<3>> = (0..70)
        .map(|i| {
            let t = (i as f32 * 0.37) % 0.9;
            let u = (i as f32 * 0.61) % 0.9;
            Aabb::new([t, u, 1.0 - t - 0.05], [t + 0.05, u + 0.08, 1.0 - t])
        })
        .collect();
    for b in &boxes {
        bm.insert(b).unwrap();
    }
    bm.reorder(&boxes).unwrap();
    bm.validate().unwrap();
    for (id, b) in boxes.iter().enumerate() {
        assert_eq!(bm.stored_box(id as ObjectId), Some(*b));
    }
    let model: Model = boxes.iter().copied().map(Some).collect();
    check(&bm, &model, &boxes[..4]);
}

/// A stored box changed behind the index's back is found by `validate()`, naming its slot.
#[test]
fn validate_catches_a_corrupted_stored_box() {
    let options = Options::PLAIN.with_stored_boxes(true);
    let mut storage = ArrayStorage::<3, 12, 1, 0, 0, 1>::new();
    let boxes = [
        Aabb::new([0.1; 3], [0.2; 3]),
        Aabb::new([0.5; 3], [0.7; 3]),
        Aabb::new([0.3, 0.6, 0.1], [0.35, 0.9, 0.15]),
    ];
    {
        let mut bm = BinaryMasks::with_options(grid(), &mut storage, options).unwrap();
        bm.build(&boxes).unwrap();
        bm.validate().unwrap();
    }
    // Slot 1's upper face on axis 2 (float 2D · 1 + D + 2) moved to another slice.
    let at = 2 * 3 + 3 + 2;
    storage.boxes_mut()[at] = 0.95;
    let bm = BinaryMasks::open(grid(), &storage, options).unwrap();
    assert_eq!(bm.validate(), Err(Inconsistency::StoredBox { slot: 1 }));
    // A NaN there is caught too.
    storage.boxes_mut()[at] = f32::NAN;
    let bm = BinaryMasks::open(grid(), &storage, options).unwrap();
    assert_eq!(bm.validate(), Err(Inconsistency::StoredBox { slot: 1 }));
    // Put back, the index is sound again.
    storage.boxes_mut()[at] = 0.7;
    let bm = BinaryMasks::open(grid(), &storage, options).unwrap();
    bm.validate().unwrap();
}

/// Stored boxes need room: a storage without it is a typed error when the index is made.
#[test]
fn stored_boxes_need_room_in_the_storage() {
    let options = Options::PLAIN.with_stored_boxes(true);
    let no_room = BinaryMasks::with_options(grid(), ArrayStorage::<3, 12, 1>::new(), options);
    assert_eq!(
        no_room.err(),
        Some(Error::BoxFloats {
            needed: box_floats(3, 1),
            got: 0
        })
    );
    let shape = options.shape(&grid(), 64);
    let mut words = vec![0u64; shape.words()];
    let mut short = vec![0f32; box_floats(3, 1) - 1];
    let storage = BufferStorage::with_shape(&mut words, shape)
        .unwrap()
        .with_boxes(&mut short);
    assert_eq!(
        BinaryMasks::with_options(grid(), storage, options).err(),
        Some(Error::BoxFloats {
            needed: box_floats(3, 1),
            got: box_floats(3, 1) - 1
        })
    );
    let mut floats = vec![0f32; box_floats(3, 1)];
    let storage = BufferStorage::with_shape(&mut words, shape)
        .unwrap()
        .with_boxes(&mut floats);
    let mut bm = BinaryMasks::with_options(grid(), storage, options).unwrap();
    let b = Aabb::new([0.2; 3], [0.4; 3]);
    let id = bm.insert(&b).unwrap();
    assert_eq!(bm.stored_box(id), Some(b));
    bm.remove(id).unwrap();
    assert_eq!(bm.stored_box(id), None);
}
