//! Regression tests for what the cargo-fuzz harness (`fuzz/`) found: each test is the
//! smallest input that showed the bug, written against the public API.

use slicemask::storage::ArrayStorage;
use slicemask::{Aabb, BinaryMasks, CellRange, Grid, Layout, Options};

/// Found by `index_ops`: with curve ids, `memory_report` handed object ids to a helper that
/// takes slots. When an id's number is a slot that holds nothing, the prefix/suffix layout
/// reads an inverted cell range and `CellRange::cell_count` overflows (a panic in debug
/// builds); in the plain layout the report is silently wrong (the empty slot reads as one
/// cell).
#[test]
fn memory_report_with_curve_ids_counts_by_slot() {
    let grid = Grid::uniform(Aabb::new([0.0; 2], [1.0; 2]), 4).unwrap();
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        let options = Options::PLAIN.with_layout(layout).with_curve_ids(true);
        let storage = ArrayStorage::<2, 8, 1, 0, 1>::new();
        let mut bm = BinaryMasks::with_options(grid, storage, options).unwrap();
        // Object 0 lies far along the curve, object 1 at its start: after the build, slot 0
        // holds object 1 and slot 1 holds object 0.
        let far = Aabb::new([0.55, 0.55], [0.9, 0.9]);
        let near = Aabb::new([0.05, 0.05], [0.3, 0.3]);
        bm.build(&[far, near]).unwrap();
        assert_eq!(
            bm.slot_of(0),
            Some(1),
            "{layout:?}: the curve order this test relies on"
        );
        // Free slot 0; id 0 now names an empty slot.
        bm.remove(1).unwrap();
        bm.validate().unwrap();
        let report = bm.memory_report();
        let cells = bm.cells_of(0).unwrap();
        assert_eq!(
            cells,
            CellRange {
                lo: [2, 2],
                hi: [3, 3]
            }
        );
        let want = cells.cell_count() as f64 / grid.cell_count() as f64;
        assert_eq!(report.objects, 1, "{layout:?}");
        assert_eq!(
            report.objects_per_cell(),
            want,
            "{layout:?}: objects per cell"
        );
    }
}

/// Found by `hostile_input`: the Morton key of a 1-D grid shifts a `u32` by 32 bits
/// (`1u32 << (32 / D)`), a panic in debug builds (and every key 0 in release, so no curve
/// order at all).
#[test]
fn curve_ids_on_a_one_dimensional_grid() {
    let grid = Grid::uniform(Aabb::new([0.0], [1.0]), 4).unwrap();
    let options = Options::PLAIN.with_curve_ids(true);
    let mut bm =
        BinaryMasks::with_options(grid, ArrayStorage::<1, 4, 1, 0, 1>::new(), options).unwrap();
    let boxes = [Aabb::new([0.9], [0.95]), Aabb::new([0.1], [0.2])];
    bm.build(&boxes).unwrap();
    bm.validate().unwrap();
    // Ids are kept; the object at the start of the line gets the first slot.
    assert_eq!(bm.cells_of(0).unwrap(), CellRange { lo: [3], hi: [3] });
    assert_eq!(bm.cells_of(1).unwrap(), CellRange { lo: [0], hi: [0] });
    assert_eq!(
        bm.slot_of(1),
        Some(0),
        "curve order on a line: low coordinates first"
    );
}

/// Found by `hostile_input`: storage reopened from garbage words, with curve ids. An id
/// whose map entry names a slot that is dead, or that does not name the id back, was taken
/// as live (`cells_of` answered `Ok`), instead of `UnknownId`.
#[test]
fn curve_ids_reopened_from_garbage_check_the_map_both_ways() {
    use slicemask::storage::BufferStorage;
    use slicemask::Error;
    let grid = Grid::uniform(Aabb::new([0.0], [1.0]), 4).unwrap();
    let options = Options::PLAIN.with_curve_ids(true);
    let shape = options.shape(&grid, 256);
    let mut buf = vec![0u64; shape.words()];
    // Live slots 0 and 1; masks say slice 0; the map: id 5 -> slot 0 (slot 0 names id 9),
    // id 7 -> slot 3 (dead), id 9 <-> slot 0 (consistent).
    let (w, masks) = (shape.words_per_mask, shape.masks);
    buf[0] = 0b11;
    buf[w] = 0b11;
    let map = w * (1 + masks);
    for word in &mut buf[map..] {
        *word = !0;
    }
    buf[map + 5] = 0xffff_ffff; // high half 0: slot 0
    buf[map + 7] = (3u64 << 32) | 0xffff_ffff;
    buf[map] = 9;
    buf[map + 9] = 0xffff_ffff; // high half 0: slot 0
    let bm = BinaryMasks::open(
        grid,
        BufferStorage::with_shape(&mut buf, shape).unwrap(),
        options,
    )
    .unwrap();
    assert_eq!(bm.cells_of(5), Err(Error::UnknownId { id: 5 }));
    assert_eq!(bm.cells_of(7), Err(Error::UnknownId { id: 7 }));
    assert_eq!(bm.cells_of(193), Err(Error::UnknownId { id: 193 }));
    assert_eq!(bm.slot_of(9), Some(0));
    assert!(bm.validate().is_err(), "slot 1 is live but names no id");
}

/// Found by `hostile_input`: a corrupt reopened id map that gives two live, overlapping slots
/// the same id made `for_each_pair` report the pair `(id, id)`.
#[test]
fn pairs_never_pair_an_id_with_itself() {
    use slicemask::storage::BufferStorage;
    let grid = Grid::uniform(Aabb::new([0.0], [1.0]), 4).unwrap();
    let options = Options::PLAIN.with_curve_ids(true);
    let shape = options.shape(&grid, 64);
    let mut buf = vec![0u64; shape.words()];
    let (w, masks) = (shape.words_per_mask, shape.masks);
    buf[0] = 0b11; // slots 0 and 1 live
    buf[w] = 0b11; // both in slice 0
    let map = w * (1 + masks);
    for word in &mut buf[map..] {
        *word = !0;
    }
    buf[map] = 3; // slot 0 -> id 3
    buf[map + 1] = 3; // slot 1 -> id 3 as well
    let bm = BinaryMasks::open(
        grid,
        BufferStorage::with_shape(&mut buf, shape).unwrap(),
        options,
    )
    .unwrap();
    let mut pairs = Vec::new();
    let _ = bm.pairs().for_each(|a, b| {
        pairs.push((a, b));
        std::ops::ControlFlow::<()>::Continue(())
    });
    assert!(pairs.iter().all(|&(a, b)| a < b), "{pairs:?}");
    assert_eq!(bm.pairs().count(), pairs.len());
    assert!(bm.validate().is_err());
}

/// Found by `hostile_input`: the word count of an absurd `Shape` overflowed (a panic in
/// debug builds) instead of the buffer being refused.
#[test]
fn absurd_shapes_are_refused_not_overflowed() {
    use slicemask::storage::{BufferStorage, Shape};
    use slicemask::Error;
    let shape = Shape {
        masks: usize::MAX / 2,
        words_per_mask: 1 << 40,
        summaries: true,
        id_map: true,
    };
    assert_eq!(shape.words(), usize::MAX);
    let mut buf = [0u64; 8];
    assert!(matches!(
        BufferStorage::with_shape(&mut buf, shape),
        Err(Error::WordsPerMask {
            words: 1_099_511_627_776
        })
    ));
    assert_eq!(
        BufferStorage::words_needed(usize::MAX, usize::MAX),
        usize::MAX
    );
}
