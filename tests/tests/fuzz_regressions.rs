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
            report.objects_per_cell, want,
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
