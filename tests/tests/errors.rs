//! Every error case returns its typed error and leaves the index exactly as it was.

use slicemask::storage::{ArrayStorage, BufferStorage};
use slicemask::{Aabb, BinaryMasks, Error, Grid, Inconsistency, Storage};
use slicemask_std::baseline::PaperFormulas;

type Fixed = BinaryMasks<3, ArrayStorage<3, 4, 1>>;

fn unit() -> Aabb<3> {
    Aabb::new([0.0; 3], [1.0; 3])
}

fn scene() -> Fixed {
    let grid = Grid::uniform(unit(), 4).unwrap();
    let mut bm = BinaryMasks::new(grid, ArrayStorage::new()).unwrap();
    bm.insert(&Aabb::new([0.1; 3], [0.3; 3])).unwrap();
    bm.insert(&Aabb::new([0.5; 3], [0.9; 3])).unwrap();
    bm
}

fn words(bm: &Fixed) -> Vec<u64> {
    [bm.live_mask(), bm.mask_words(), bm.summary_words()].concat()
}

/// Runs the update `f` on a copy of the scene, checks it fails with `want`, changes no
/// word, and that the message names what was wrong.
fn rejects(want: Error, f: impl FnOnce(&mut Fixed) -> Result<(), Error>) {
    let mut bm = scene();
    let before = words(&bm);
    assert_eq!(f(&mut bm), Err(want));
    assert_eq!(words(&bm), before, "{want} changed the index");
    assert_eq!(bm.len(), 2);
    bm.validate().unwrap();
    names_what_was_wrong(&want);
}

/// Runs the query `f` (it borrows the index shared, so it cannot change it) and checks it
/// fails with `want`, with a message naming what was wrong.
fn refuses(want: Error, f: impl FnOnce(&Fixed) -> Result<(), Error>) {
    assert_eq!(f(&scene()), Err(want));
    names_what_was_wrong(&want);
}

/// Every number the error carries (axis, id, index, lengths) appears in its message, an
/// axis as "axis N", so the message points at the bad input.
fn names_what_was_wrong(e: &Error) {
    let message = e.to_string();
    let debug = format!("{e:?}");
    let fields = debug
        .split(['{', '}', ','])
        .filter_map(|field| field.split_once(':'))
        .map(|(name, value)| (name.trim(), value.trim()));
    let mut numbers = 0;
    for (name, value) in fields {
        assert!(
            value.parse::<u64>().is_ok(),
            "{debug}: field {name} is not a number"
        );
        numbers += 1;
        let wanted = if name == "axis" {
            format!("axis {value}")
        } else {
            value.to_string()
        };
        assert!(
            message.contains(&wanted),
            "the message of {debug} does not name {name}: {message:?}"
        );
    }
    assert!(numbers > 0, "{debug} carries nothing to name");
}

#[test]
fn messages_name_the_bad_input() {
    for e in [
        Error::NonFinite { axis: 2 },
        Error::InvertedBox { axis: 1 },
        Error::EmptyDomain { axis: 2 },
        Error::ZeroSubdivisions { axis: 1 },
        Error::TooManySubdivisions {
            axis: 2,
            requested: 70,
            max: 64,
        },
        Error::CapacityExhausted { capacity: 128 },
        Error::UnknownId { id: 77 },
        Error::CellOutOfRange {
            axis: 1,
            index: 9,
            slices: 8,
        },
    ] {
        names_what_was_wrong(&e);
    }
    // Different axes give different messages.
    assert_ne!(
        Error::NonFinite { axis: 0 }.to_string(),
        Error::NonFinite { axis: 1 }.to_string()
    );
}

#[test]
fn bad_boxes() {
    let nan = Aabb::new([0.1, f32::NAN, 0.1], [0.2; 3]);
    let inf = Aabb::new([0.1; 3], [0.2, 0.2, f32::INFINITY]);
    let inverted = Aabb::new([0.1, 0.5, 0.1], [0.2, 0.4, 0.2]);
    for (b, e) in [
        (nan, Error::NonFinite { axis: 1 }),
        (inf, Error::NonFinite { axis: 2 }),
        (inverted, Error::InvertedBox { axis: 1 }),
    ] {
        rejects(e, |bm| bm.insert(&b).map(drop));
        rejects(e, |bm| bm.move_to(0, &b));
        rejects(e, |bm| bm.build(&[unit(), b]));
        refuses(e, |bm| bm.overlapping(&b).map(drop));
    }
}

#[test]
fn partly_outside_is_clamped() {
    let mut bm = scene();
    let id = bm
        .insert(&Aabb::new([-5.0, 0.9, 0.0], [0.1, 7.0, 0.0]))
        .unwrap();
    let r = bm.cells_of(id).unwrap();
    assert_eq!((r.lo, r.hi), ([0, 3, 0], [0, 3, 0]));
}

#[test]
fn unknown_ids() {
    for id in [2, 3, 63, 64, 1 << 31, u32::MAX] {
        rejects(Error::UnknownId { id }, |bm| bm.remove(id));
        rejects(Error::UnknownId { id }, |bm| bm.move_to(id, &unit()));
        refuses(Error::UnknownId { id }, |bm| bm.cells_of(id).map(drop));
    }
    // Already removed.
    let mut bm = scene();
    bm.remove(0).unwrap();
    let before = words(&bm);
    assert_eq!(bm.remove(0), Err(Error::UnknownId { id: 0 }));
    assert_eq!(words(&bm), before);
}

#[test]
fn cells_out_of_range() {
    let e = Error::CellOutOfRange {
        axis: 1,
        index: 4,
        slices: 4,
    };
    refuses(e, |bm| bm.cell([0, 4, 0]).map(drop));
    let e = Error::CellOutOfRange {
        axis: 2,
        index: u32::MAX,
        slices: 4,
    };
    refuses(e, |bm| bm.cell([0, 0, u32::MAX]).map(drop));
}

#[test]
fn capacity_exhausted() {
    let mut bm = scene();
    for _ in 2..64 {
        bm.insert(&unit()).unwrap();
    }
    let before = words(&bm);
    assert_eq!(
        bm.insert(&unit()),
        Err(Error::CapacityExhausted { capacity: 64 })
    );
    assert_eq!(words(&bm), before);
    let mut small = scene();
    let before = words(&small);
    assert_eq!(
        small.build(&[unit(); 65]),
        Err(Error::CapacityExhausted { capacity: 64 })
    );
    assert_eq!(words(&small), before);
    // A freed slot is reused, lowest first.
    bm.remove(17).unwrap();
    bm.remove(5).unwrap();
    assert_eq!(bm.insert(&unit()), Ok(5));
    assert_eq!(bm.insert(&unit()), Ok(17));
}

#[test]
fn bad_grids() {
    let d = unit();
    assert_eq!(
        Grid::new(d, [4, 0, 4]),
        Err(Error::ZeroSubdivisions { axis: 1 })
    );
    assert!(matches!(
        Grid::new(d, [4, 4, 1 << 17]),
        Err(Error::TooManySubdivisions { axis: 2, .. })
    ));
    assert_eq!(
        Grid::new(Aabb::new([0.0; 3], [1.0, 0.0, 1.0]), [2; 3]),
        Err(Error::EmptyDomain { axis: 1 })
    );
    assert_eq!(
        Grid::new(Aabb::new([0.0; 3], [1.0, 1.0, f32::NAN]), [2; 3]),
        Err(Error::EmptyDomain { axis: 2 })
    );
    assert_eq!(
        Grid::new(Aabb::new([2.0; 3], [1.0; 3]), [2; 3]),
        Err(Error::EmptyDomain { axis: 0 })
    );
    // More slices than the fixed storage holds.
    let g = Grid::new(d, [4, 4, 5]).unwrap();
    assert_eq!(
        BinaryMasks::new(g, ArrayStorage::<3, 4, 1>::new()).err(),
        Some(Error::TooManySubdivisions {
            axis: 2,
            requested: 5,
            max: 4
        })
    );
}

#[test]
fn buffers_of_the_wrong_size() {
    let total = 12;
    for len in [0, 1, 12, 14, 25] {
        let mut buf = vec![0u64; len];
        assert_eq!(
            BufferStorage::new(&mut buf, total).err(),
            Some(Error::BufferNotMultiple { unit: 13, got: len })
        );
    }
    let mut buf = vec![0u64; 26];
    assert!(BufferStorage::new(&mut buf, total).is_ok());
    let bm = scene();
    let mut out = [0u64; 2];
    assert_eq!(
        bm.cell([0; 3]).unwrap().write_mask(&mut out),
        Err(Error::BufferSize {
            expected: 1,
            got: 2
        })
    );
    assert_eq!(
        bm.overlapping(&unit()).unwrap().write_mask(&mut []),
        Err(Error::BufferSize {
            expected: 1,
            got: 0
        })
    );
}

/// A buffer index, its words corrupted by hand, reopened: `validate()` names the fault.
#[test]
fn validate_catches_corruption() {
    let grid = Grid::new(unit(), [4, 3, 2]).unwrap();
    let total = grid.total_slices();
    let build = || {
        let mut buf = vec![0u64; BufferStorage::words_needed(total, 128)];
        let mut bm = BinaryMasks::new(grid, BufferStorage::new(&mut buf, total).unwrap()).unwrap();
        for i in 0..70 {
            let x = i as f32 / 70.0;
            bm.insert(&Aabb::new([x, 0.0, 0.0], [x, 0.5, 1.0])).unwrap();
        }
        bm.validate().unwrap();
        buf
    };
    let w = 2; // words per mask
    let mask = |axis_first: usize, s: usize| w * (1 + axis_first + s); // word offset of a mask
    let reopen = |buf: &mut Vec<u64>| {
        let bm = BinaryMasks::open(
            grid,
            BufferStorage::new(buf, total).unwrap(),
            slicemask::Options::PLAIN,
        )
        .unwrap();
        bm.validate()
    };
    // Object 5 vanishes from every slice of axis 1 (axis 1 masks start after axis 0's 4).
    let mut buf = build();
    for s in 0..3 {
        buf[mask(4, s)] &= !(1 << 5);
    }
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Uncovered { object: 5, axis: 1 })
    );
    // A dead object 100 appears in slice 1 of axis 2.
    let mut buf = build();
    buf[mask(7, 1) + 1] |= 1 << (100 - 64);
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Ghost {
            object: 100,
            axis: 2,
            slice: 1
        })
    );
    // Object 66 spans slices 0..=1 of axis 1; give it slice 2 but drop slice 1: a gap.
    let mut buf = build();
    buf[mask(4, 1) + 1] &= !(1 << 2);
    buf[mask(4, 2) + 1] |= 1 << 2;
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Gap {
            object: 66,
            axis: 1,
            slice: 2
        })
    );
    // The paper's check on a clean index passes; on one with a live bit set by hand it fails.
    let mut buf = build();
    assert_eq!(reopen(&mut buf), Ok(()));
    buf[1] |= 1 << 20; // object 84 live, in no slice
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Uncovered {
            object: 84,
            axis: 0
        })
    );
}

#[test]
fn memory_is_k_m_w_8_exactly() {
    for (slices, cap) in [
        ([4usize, 4, 4], 64usize),
        ([7, 3, 9], 200),
        ([1, 1, 1], 1000),
    ] {
        let grid = Grid::new(unit(), slices).unwrap();
        let mut g = slicemask_std::GrowableMasks::with_capacity(grid, cap).unwrap();
        let boxes = slicemask_std::synthetic::uniform_boxes::<3>(cap, 0.1, 1);
        g.build(&boxes).unwrap();
        let r = g.memory_report();
        let w = cap.div_ceil(64);
        assert_eq!(r.bm_mask_bytes, slices.iter().sum::<usize>() * w * 8);
        assert_eq!(r.bm_live_bytes, w * 8);
        let m = slices.iter().sum::<usize>() as f64;
        assert_eq!(PaperFormulas::of(&r).bm, m * cap as f64 / 8.0);
    }
    // The paper's formulas and ratios, by hand: k = 3, M = 10, p = 800, pq = 2.
    let r = PaperFormulas::new(30, 1000, 800, 2.0);
    assert_eq!(r.ss, 4.0 * 1000.0 * 4.0);
    assert_eq!(r.rm, 800.0 * 1000.0 / 8.0);
    assert_eq!(r.bm, 30.0 * 800.0 / 8.0);
    assert!((r.nu3() - 100.0 / 3.0).abs() < 1e-9); // M^(k-1) / k
}

/// Prefix/suffix masks and summaries, corrupted by hand: `validate()` names the fault.
#[test]
fn validate_catches_corruption_in_prefix_suffix_and_summaries() {
    use slicemask::{Layout, Options};
    let grid = Grid::new(unit(), [4, 3, 2]).unwrap();
    let options = Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true);
    let shape = options.shape(&grid, 100);
    let build = || {
        let mut buf = vec![0u64; shape.words()];
        let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
        let mut bm = BinaryMasks::with_options(grid, storage, options).unwrap();
        for i in 0..70 {
            let x = i as f32 / 70.0;
            bm.insert(&Aabb::new([x, 0.0, 0.0], [x, 0.5, 1.0])).unwrap();
        }
        bm.validate().unwrap();
        buf
    };
    let w = 2;
    // Axis 0 has masks L[0..4], H[0..4]; axis 1 starts at mask 8: L[0..3], H[0..3].
    let mask = |m: usize| w * (1 + m);
    let summary = |m: usize| w * (1 + 18) + m; // after 18 masks, one summary word each
    let reopen = |buf: &mut Vec<u64>| {
        let storage = BufferStorage::with_shape(buf, shape).unwrap();
        BinaryMasks::open(grid, storage, options)
            .unwrap()
            .validate()
    };
    // Object 3 (x = 3/70, slice 0 of axis 0) dropped from L[1] of axis 0: it leaves L.
    let mut buf = build();
    buf[mask(1)] &= !(1 << 3);
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Gap {
            object: 3,
            axis: 0,
            slice: 1
        })
    );
    // A dead object 90 in H[2] of axis 1 (mask 8 + 3 + 2).
    let mut buf = build();
    buf[mask(13) + 1] |= 1 << (90 - 64);
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Ghost {
            object: 90,
            axis: 1,
            slice: 2
        })
    );
    // A summary bit cleared for a non-zero word, then one set for an empty word.
    let mut buf = build();
    buf[summary(5)] &= !1;
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Summary { mask: 5, word: 0 })
    );
    let mut buf = build();
    buf[summary(0)] |= 1 << 1; // L[0] of axis 0 holds objects 0..18 only: word 1 is zero
    assert_eq!(
        reopen(&mut buf),
        Err(Inconsistency::Summary { mask: 0, word: 1 })
    );
}

/// A 4-slice grid, curve ids on, and a zeroed buffer shaped for 64 objects.
fn curve_id_buffer() -> (
    Grid<3>,
    slicemask::Options,
    slicemask::storage::Shape,
    Vec<u64>,
) {
    let grid = Grid::uniform(unit(), 4).unwrap();
    let options = slicemask::Options::PLAIN.with_curve_ids(true);
    let shape = options.shape(&grid, 64);
    (grid, options, shape, vec![0u64; shape.words()])
}

/// A reopened id map in which every id names a slot although slots are free: `insert`
/// must not hand out an id twice; it says the map is corrupt and changes nothing.
#[test]
fn insert_on_a_corrupt_id_map_is_an_error() {
    let (grid, options, shape, mut buf) = curve_id_buffer();
    {
        let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
        let mut bm = BinaryMasks::with_options(grid, storage, options).unwrap();
        assert_eq!(bm.insert(&Aabb::new([0.1; 3], [0.2; 3])), Ok(0));
    }
    let map = shape.words() - 64;
    for w in &mut buf[map + 1..] {
        *w &= 0xffff_ffff; // id i now names slot 0: no id is free
    }
    let before = buf.clone();
    let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
    let mut bm = BinaryMasks::open(grid, storage, options).unwrap();
    assert_eq!(
        bm.insert(&Aabb::new([0.5; 3], [0.6; 3])),
        Err(Error::CorruptIdMap)
    );
    assert_eq!(bm.len(), 1);
    let after = bm.into_storage();
    assert_eq!(after.parts().live, &before[..1]);
    assert_eq!(buf, before, "a failed insert changed the storage");
}

#[test]
fn storage_errors_name_the_part() {
    let grid = Grid::uniform(unit(), 4).unwrap();
    // Summaries asked of a storage without summary words.
    let plain = slicemask::Options::PLAIN.shape(&grid, 64);
    let mut buf = vec![0u64; plain.words()];
    let storage = BufferStorage::with_shape(&mut buf, plain).unwrap();
    let with_summaries = slicemask::Options::PLAIN.with_summaries(true);
    assert_eq!(
        BinaryMasks::with_options(grid, storage, with_summaries).err(),
        Some(Error::SummaryWords { needed: 12, got: 0 })
    );
    let storage = BufferStorage::with_shape(&mut buf, plain).unwrap();
    let with_ids = slicemask::Options::PLAIN.with_curve_ids(true);
    assert_eq!(
        BinaryMasks::with_options(grid, storage, with_ids).err(),
        Some(Error::IdMapWords { needed: 64, got: 0 })
    );
    let zero = slicemask::storage::Shape {
        words_per_mask: 0,
        ..plain
    };
    assert_eq!(
        BufferStorage::with_shape(&mut buf, zero).err(),
        Some(Error::WordsPerMask { words: 0 })
    );
}

#[test]
fn reorder_names_the_object_without_a_box() {
    let (grid, options, shape, mut buf) = curve_id_buffer();
    let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
    let mut bm = BinaryMasks::with_options(grid, storage, options).unwrap();
    let boxes = [unit(), Aabb::new([0.1; 3], [0.2; 3]), unit()];
    bm.build(&boxes).unwrap();
    let before = bm.mask_words().to_vec();
    assert_eq!(
        bm.reorder(&boxes[..2]),
        Err(Error::MissingBox { id: 2, boxes: 2 })
    );
    assert_eq!(bm.mask_words(), before);
}

#[test]
fn inverted_and_huge_ranges_do_not_overflow() {
    let inverted = slicemask::CellRange {
        lo: [3, 0, 0],
        hi: [1, 4, 4],
    };
    assert_eq!(inverted.cell_count(), 0);
    let huge = slicemask::CellRange {
        lo: [0; 5],
        hi: [u32::MAX; 5],
    };
    assert_eq!(huge.cell_count(), u64::MAX);
    let grid = Grid::uniform(Aabb::new([0.0; 5], [1.0; 5]), 1 << 16).unwrap();
    assert_eq!(grid.cell_count(), u64::MAX);
}

#[test]
fn ray_errors_convert() {
    let e = slicemask::ray::Ray::new([0.0; 3], [0.0; 3]).unwrap_err();
    let converted: Error = e.into();
    assert_eq!(
        converted,
        Error::Ray(slicemask::ray::RayError::ZeroDirection)
    );
    assert_eq!(converted.to_string(), e.to_string());
}
