//! BM (fixed arrays, caller buffer, growable, every backend) = SS = RM = brute force, on
//! random scenes including the degenerate ones.

use proptest::prelude::*;
use slicemask::storage::{ArrayStorage, BufferStorage};
use slicemask::{Aabb, BinaryMasks, Grid, IdOrder, Layout, Options};
use slicemask_simd::{AnyKernel, Backend};
use slicemask_std::baseline::{BruteForce, ResidencyMasks, UniformGrid};
use slicemask_std::GrowableMasks;
use slicemask_std::SpatialIndex;
use slicemask_tests::{answers, box_in_unit, Answers};

fn unit<const D: usize>() -> Aabb<D> {
    Aabb::new([0.0; D], [1.0; D])
}

/// Builds `boxes` into every index and checks each against the brute-force oracle.
fn check_all<const D: usize>(slices: [usize; D], boxes: &[Aabb<D>], queries: &[Aabb<D>]) {
    let grid = Grid::new(unit(), slices).unwrap();
    let probe = boxes.len() as u32 + 2;
    let mut oracle = BruteForce::new(grid);
    oracle.build(boxes).unwrap();
    let want: Answers<D> = answers(&oracle, queries, probe);

    let mut ss = UniformGrid::new(grid).unwrap();
    ss.build(boxes).unwrap();
    assert_eq!(answers(&ss, queries, probe), want, "SS");
    let mut rm = ResidencyMasks::new(grid).unwrap();
    rm.build(boxes).unwrap();
    assert_eq!(answers(&rm, queries, probe), want, "RM");

    for options in ALL_OPTIONS {
        // Grown from 64 slots one insert at a time, then rebuilt in one go.
        let mut grow = GrowableMasks::with_options(grid, 1, options).unwrap();
        for b in boxes {
            grow.insert(b).unwrap();
        }
        grow.validate().unwrap();
        assert_eq!(
            answers(&grow, queries, probe),
            want,
            "BM growable {options:?}"
        );
        grow.build(boxes).unwrap();
        assert_eq!(
            answers(&grow, queries, probe),
            want,
            "BM growable rebuilt {options:?}"
        );

        // W from the scene: W = 1 when it fits, W > 1 otherwise, plus one spare word.
        let shape = options.shape(&grid, boxes.len() + 64);
        let mut buf = vec![0xdead_beef_u64; shape.words()];
        let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
        let bm = BinaryMasks::with_options(grid, storage, options).unwrap();
        let mut bm = bm.with_kernel(AnyKernel::new(Backend::Scalar).unwrap());
        bm.build(boxes).unwrap();
        bm.validate().unwrap();
        assert_eq!(answers(&bm, queries, probe), want, "BM buffer {options:?}");

        // Every backend this CPU runs gives the same answers.
        for backend in Backend::available() {
            bm = bm.with_kernel(AnyKernel::new(backend).unwrap());
            assert_eq!(
                answers(&bm, queries, probe),
                want,
                "BM {} {options:?}",
                backend.name()
            );
        }
    }
}

/// Both layouts, with and without summaries, with and without curve-ordered ids.
const ALL_OPTIONS: [Options; 12] = {
    let mut all = [Options::PLAIN; 12];
    let mut i = 0;
    while i < 12 {
        let layout = if i & 1 == 0 {
            Layout::Slices
        } else {
            Layout::PrefixSuffix
        };
        all[i] = Options::PLAIN
            .with_layout(layout)
            .with_summaries(i & 2 != 0)
            .with_curve_ids(i & 4 != 0 || i >= 8);
        if i >= 8 {
            // The default curve is Hilbert's; Morton order stays an option.
            all[i] = all[i].with_id_order(IdOrder::Morton);
        }
        i += 1;
    }
    all
};

#[test]
fn all_options_are_distinct() {
    for (i, a) in ALL_OPTIONS.iter().enumerate() {
        for b in &ALL_OPTIONS[i + 1..] {
            assert_ne!(a, b);
        }
    }
    assert!(ALL_OPTIONS.iter().any(|o| o.curve_ids && o.summaries));
}

/// Fixed arrays with W = 1 (64 objects) and W = 3 (192).
fn check_arrays_3d(slices: [usize; 3], boxes: &[Aabb<3>], queries: &[Aabb<3>]) {
    let grid = Grid::new(unit(), slices).unwrap();
    let probe = boxes.len() as u32 + 2;
    let mut oracle = BruteForce::new(grid);
    oracle.build(boxes).unwrap();
    let want = answers(&oracle, queries, probe);
    if boxes.len() <= 64 {
        let mut bm = BinaryMasks::new(grid, ArrayStorage::<3, 9, 1>::new()).unwrap();
        bm.build(boxes).unwrap();
        assert_eq!(answers(&bm, queries, probe), want, "BM W=1");
    }
    let mut bm = BinaryMasks::new(grid, ArrayStorage::<3, 9, 3>::new()).unwrap();
    bm.build(boxes).unwrap();
    assert_eq!(answers(&bm, queries, probe), want, "BM W=3");
    for options in ALL_OPTIONS {
        let mut bm =
            BinaryMasks::with_options(grid, ArrayStorage::<3, 18, 3, 1, 3>::new(), options)
                .unwrap();
        bm.build(boxes).unwrap();
        bm.validate().unwrap();
        assert_eq!(
            answers(&bm, queries, probe),
            want,
            "BM W=3 arrays {options:?}"
        );
    }
}

fn slices3() -> impl Strategy<Value = [usize; 3]> {
    prop_oneof![
        Just([1, 1, 1]),
        Just([1, 9, 4]),
        (1usize..=9, 1usize..=9, 1usize..=9).prop_map(|(a, b, c)| [a, b, c]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn three_d_all_methods_agree(
        slices in slices3(),
        boxes in proptest::collection::vec(box_in_unit::<3>(8), 0..150),
        queries in proptest::collection::vec(box_in_unit::<3>(8), 0..12),
    ) {
        check_all(slices, &boxes, &queries);
        check_arrays_3d(slices, &boxes, &queries);
    }

    #[test]
    fn two_d_all_methods_agree(
        mx in 1usize..=12, my in 1usize..=12,
        boxes in proptest::collection::vec(box_in_unit::<2>(12), 0..200),
        queries in proptest::collection::vec(box_in_unit::<2>(12), 0..12),
    ) {
        check_all([mx, my], &boxes, &queries);
    }
}

#[test]
fn empty_scene() {
    check_all([4, 4, 4], &[], &[unit()]);
    check_arrays_3d([4, 4, 4], &[], &[unit()]);
}

#[test]
fn full_capacity_fixed_array() {
    let grid = Grid::uniform(unit::<3>(), 5).unwrap();
    let boxes = slicemask_std::synthetic::uniform_boxes::<3>(64, 0.3, 7);
    let mut bm = BinaryMasks::new(grid, ArrayStorage::<3, 5, 1>::new()).unwrap();
    bm.build(&boxes).unwrap();
    assert_eq!(bm.len(), 64);
    assert_eq!(
        bm.insert(&boxes[0]),
        Err(slicemask::Error::CapacityExhausted { capacity: 64 })
    );
    check_arrays_3d([5, 5, 5], &boxes, &[unit()]);
    check_all([5, 5, 5], &boxes, &[unit()]);
}

#[test]
fn boxes_covering_everything_and_on_faces() {
    let boxes = vec![
        unit::<3>(),
        Aabb::new([-1.0; 3], [2.0; 3]),
        Aabb::new([1.0; 3], [1.0; 3]),
        Aabb::new([0.0; 3], [0.0; 3]),
        Aabb::new([0.25, 0.5, 0.75], [0.25, 0.5, 0.75]),
        Aabb::new([0.0, 0.25, 0.5], [0.25, 0.5, 0.75]),
    ];
    check_all([4, 4, 4], &boxes, &boxes);
    check_arrays_3d([4, 4, 4], &boxes, &boxes);
}

#[test]
fn several_words_and_a_real_sized_scene() {
    let boxes = slicemask_std::synthetic::uniform_boxes::<3>(700, 0.08, 99);
    let queries = slicemask_std::synthetic::uniform_boxes::<3>(50, 0.2, 100);
    check_all([7, 5, 6], &boxes, &queries);
}

/// More than 4,096 objects: several summary words per mask and several stack chunks, for
/// every option and backend, against brute force.
#[test]
fn many_words_every_option() {
    let boxes = slicemask_std::synthetic::uniform_boxes::<3>(4200, 0.03, 5);
    let queries = slicemask_std::synthetic::uniform_boxes::<3>(40, 0.3, 6);
    let grid = Grid::new(unit(), [9, 7, 8]).unwrap();
    let mut oracle = BruteForce::new(grid);
    oracle.build(&boxes).unwrap();
    let want = answers(&oracle, &queries, 4210);
    for options in ALL_OPTIONS {
        let mut bm = GrowableMasks::with_options(grid, 100, options).unwrap();
        bm.build(&boxes).unwrap();
        bm.validate().unwrap();
        let mut bm =
            slicemask::BinaryMasks::open(grid, bm.as_inner().as_storage().clone(), options)
                .unwrap()
                .with_kernel(AnyKernel::new(Backend::Scalar).unwrap());
        for backend in Backend::available() {
            bm = bm.with_kernel(AnyKernel::new(backend).unwrap());
            assert_eq!(
                answers(&bm, &queries, 4210),
                want,
                "{} {options:?}",
                backend.name()
            );
        }
    }
}
