//! The core's optional features, enabled by this crate: `mint` conversions of boxes and rays.

use mint::{Point2, Point3, Vector2, Vector3};
use slicemask::ray::{Ray, RayError};
use slicemask::Aabb;

#[test]
fn mint_boxes_convert_both_ways() {
    let lo = Point3 {
        x: 0.1,
        y: 0.2,
        z: 0.3,
    };
    let hi = Point3 {
        x: 0.4,
        y: 0.5,
        z: 0.6,
    };
    let b: Aabb<3> = (lo, hi).into();
    assert_eq!(b, Aabb::new([0.1, 0.2, 0.3], [0.4, 0.5, 0.6]));
    let (back_lo, back_hi): (Point3<f32>, Point3<f32>) = b.into();
    assert_eq!((back_lo, back_hi), (lo, hi));

    let flat: Aabb<2> = (Point2 { x: -1.0, y: 2.0 }, Point2 { x: 3.0, y: 4.0 }).into();
    assert_eq!(flat, Aabb::new([-1.0, 2.0], [3.0, 4.0]));
    let (flat_lo, flat_hi): (Point2<f32>, Point2<f32>) = flat.into();
    assert_eq!(
        (flat_lo.x, flat_lo.y, flat_hi.x, flat_hi.y),
        (-1.0, 2.0, 3.0, 4.0)
    );
}

#[test]
fn mint_rays_are_checked_like_ray_new() {
    let origin = Point3 {
        x: 0.0,
        y: 0.5,
        z: 1.0,
    };
    let direction = Vector3 {
        x: 1.0,
        y: 0.0,
        z: -2.0,
    };
    let ray = Ray::<3>::try_from((origin, direction)).expect("valid ray");
    assert_eq!(ray.origin(), [0.0, 0.5, 1.0]);
    assert_eq!(ray.direction(), [1.0, 0.0, -2.0]);
    assert_eq!(
        Ray::<3>::try_from((origin, direction)).ok(),
        Ray::new([0.0, 0.5, 1.0], [1.0, 0.0, -2.0]).ok()
    );

    let zero = Vector3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    assert_eq!(
        Ray::<3>::try_from((origin, zero)).err(),
        Ray::<3>::new([0.0, 0.5, 1.0], [0.0; 3]).err(),
        "a zero direction is the same typed error"
    );
    assert!(Ray::<3>::try_from((origin, zero)).is_err());

    let nan_origin = Point2 {
        x: f32::NAN,
        y: 0.0,
    };
    let err = Ray::<2>::try_from((nan_origin, Vector2 { x: 1.0, y: 0.0 })).unwrap_err();
    assert!(
        matches!(err, RayError::NonFiniteOrigin { axis: 0 }),
        "{err:?}"
    );
}

// ---- serde ----

use serde_json::json;
use slicemask::config::{Config, Workload};
use slicemask::storage::Shape;
use slicemask::{Error, Grid, IdOrder, Inconsistency, Layout, Options};
use slicemask_std::snapshot::{OwnedSnapshot, SnapshotError};
use slicemask_std::GrowableMasks;

/// Writes `value` as JSON and reads it back.
fn json_round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(value: &T) -> T {
    let text = serde_json::to_string(value).expect("serializes");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("reads back {text}: {e}"))
}

#[test]
fn serde_round_trips_every_value_type() {
    let b = Aabb::new([0.25, -1.5, 3.0], [0.5, 2.0, 3.0]);
    assert_eq!(json_round_trip(&b), b);
    assert_eq!(
        serde_json::to_value(b).unwrap(),
        json!({"lo": [0.25, -1.5, 3.0], "hi": [0.5, 2.0, 3.0]}),
        "corners are plain arrays"
    );

    let grid = Grid::new(Aabb::new([0.0, -2.0], [4.0, 2.0]), [7, 300]).unwrap();
    assert_eq!(json_round_trip(&grid), grid);

    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        assert_eq!(json_round_trip(&layout), layout);
    }
    for order in [IdOrder::Hilbert, IdOrder::Morton, IdOrder::Sweep] {
        assert_eq!(json_round_trip(&order), order);
    }
    let options = Options {
        layout: Layout::PrefixSuffix,
        summaries: true,
        curve_ids: true,
        id_order: IdOrder::Sweep,
        stored_boxes: false,
    };
    assert_eq!(json_round_trip(&options), options);
    assert_eq!(json_round_trip(&Options::PLAIN), Options::PLAIN);

    let shape = Shape {
        masks: 12,
        words_per_mask: 3,
        summaries: true,
        id_map: false,
    };
    assert_eq!(json_round_trip(&shape), shape);

    let config = Config {
        domain: Aabb::new([0.0; 3], [1.0, 2.0, 3.0]),
        slices: [8, 16, 24],
        options,
        objects: 1234,
        estimated_ns: 5.5e6,
        estimated_bytes: 98_765,
    };
    assert!(json_round_trip(&config) == config, "config round trip");
    let workload = Workload {
        memory_budget: Some(1 << 20),
        pairs: 3.0,
        ..Workload::BOXES
    };
    assert_eq!(json_round_trip(&workload), workload);
    assert_eq!(json_round_trip(&Workload::BOXES), Workload::BOXES);
}

#[test]
fn serde_writes_errors_by_name() {
    assert_eq!(
        serde_json::to_value(Error::ZeroSubdivisions { axis: 2 }).unwrap(),
        json!({"ZeroSubdivisions": {"axis": 2}})
    );
    assert_eq!(
        serde_json::to_value(Error::Ray(RayError::ZeroDirection)).unwrap(),
        json!({"Ray": "ZeroDirection"})
    );
    assert_eq!(
        serde_json::to_value(Inconsistency::LenMismatch {
            recorded: 3,
            live: 4
        })
        .unwrap(),
        json!({"LenMismatch": {"recorded": 3, "live": 4}})
    );
}

#[test]
fn serde_rejects_bad_grids_and_wrong_axis_counts() {
    let good = json!({"domain": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [4, 4]});
    assert!(serde_json::from_value::<Grid<2>>(good).is_ok());

    let cases = [
        (
            json!({"domain": {"lo": [0.0, 1.0], "hi": [1.0, 0.0]}, "slices": [4, 4]}),
            "inverted domain",
            "axis 1",
        ),
        (
            json!({"domain": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [0, 4]}),
            "zero slices",
            "axis 0",
        ),
        (
            json!({"domain": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [4, 1_000_000]}),
            "too many slices",
            "axis 1",
        ),
        (
            json!({"domain": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [4]}),
            "one axis short",
            "2 elements",
        ),
        (
            json!({"domain": {"lo": [0.0, 0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [4, 4]}),
            "one coordinate too many",
            "2 elements",
        ),
        (
            json!({"domain": {"lo": [null, 0.0], "hi": [1.0, 1.0]}, "slices": [4, 4]}),
            "NaN written as null",
            "",
        ),
    ];
    for (value, what, says) in cases {
        let err = serde_json::from_value::<Grid<2>>(value).expect_err(what);
        assert!(err.to_string().contains(says), "{what}: {err}");
    }
    // What `Grid::new` says is what the reader says.
    let text = r#"{"domain": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]}, "slices": [4, 0]}"#;
    let err = serde_json::from_str::<Grid<2>>(text).unwrap_err();
    let direct = Grid::<2>::new(Aabb::new([0.0; 2], [1.0; 2]), [4, 0]).unwrap_err();
    assert!(err.to_string().contains(&direct.to_string()), "{err}");
}

/// Boxes from a fixed linear congruential sequence: scattered, some overlapping.
fn scattered_boxes(n: usize) -> Vec<Aabb<3>> {
    let mut state = 0x2545_f491_u32;
    let mut next = move || {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (state >> 8) as f32 / (1u32 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let lo = [next() * 9.0, next() * 9.0, next() * 9.0];
            let size = [next() * 1.5, next() * 1.5, next() * 1.5];
            Aabb::new(lo, [lo[0] + size[0], lo[1] + size[1], lo[2] + size[2]])
        })
        .collect()
}

fn overlaps(a: &Aabb<3>, b: &Aabb<3>) -> bool {
    (0..3).all(|i| a.lo[i] <= b.hi[i] && b.lo[i] <= a.hi[i])
}

fn sorted(mut v: Vec<u32>) -> Vec<u32> {
    v.sort_unstable();
    v
}

fn snapshot_index(options: Options, boxes: &[Aabb<3>]) -> GrowableMasks<3> {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [10.0; 3]), 6).unwrap();
    let mut index = GrowableMasks::with_options(grid, 100, options).unwrap();
    index.build(boxes).unwrap();
    index
}

#[test]
fn snapshot_round_trip_answers_the_same_queries() {
    let boxes = scattered_boxes(90);
    let all_options = [
        Options::PLAIN,
        Options {
            layout: Layout::PrefixSuffix,
            summaries: true,
            curve_ids: true,
            id_order: IdOrder::Morton,
            stored_boxes: false,
        },
        Options {
            curve_ids: true,
            ..Options::PLAIN
        },
        Options {
            summaries: true,
            curve_ids: true,
            id_order: IdOrder::Sweep,
            ..Options::PLAIN
        },
    ];
    for options in all_options {
        let index = snapshot_index(options, &boxes);
        let text = serde_json::to_string(&index.snapshot()).unwrap();
        let read: OwnedSnapshot<3> = serde_json::from_str(&text).unwrap();
        assert_eq!(read, OwnedSnapshot::from(index.snapshot()), "{options:?}");
        let restored = read.into_index().unwrap();
        assert_eq!(restored.len(), boxes.len());
        assert_eq!(restored.options(), options);
        assert_eq!(restored.grid(), index.grid());

        for i in 0..6u32 {
            for j in 0..6u32 {
                for k in [0u32, 2, 5] {
                    let want = sorted(index.cell([i, j, k]).unwrap().iter().collect());
                    let got = sorted(restored.cell([i, j, k]).unwrap().iter().collect());
                    assert_eq!(got, want, "{options:?}: cell {i} {j} {k}");
                }
            }
        }
        for q in scattered_boxes(25) {
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&id| overlaps(&boxes[id as usize], &q))
                .collect();
            let got = sorted(
                restored
                    .overlapping(&q)
                    .unwrap()
                    .exact(&boxes[..])
                    .iter()
                    .collect(),
            );
            assert_eq!(got, want, "{options:?}: box {q:?}");
        }
        let mut want_pairs = Vec::new();
        for a in 0..boxes.len() {
            for b in a + 1..boxes.len() {
                if overlaps(&boxes[a], &boxes[b]) {
                    want_pairs.push((a as u32, b as u32));
                }
            }
        }
        assert!(!want_pairs.is_empty(), "the scene has overlapping boxes");
        let mut got_pairs = Vec::new();
        let _ = restored
            .pairs()
            .exact(&boxes[..])
            .for_each(|a, b| -> std::ops::ControlFlow<()> {
                got_pairs.push((a.min(b), a.max(b)));
                std::ops::ControlFlow::Continue(())
            });
        got_pairs.sort_unstable();
        assert_eq!(got_pairs, want_pairs, "{options:?}: pairs");
        assert_eq!(
            restored.pairs().count(),
            index.pairs().count(),
            "{options:?}"
        );
    }
}

#[test]
fn corrupt_snapshots_are_typed_errors() {
    let boxes = scattered_boxes(40);
    let index = snapshot_index(Options::PLAIN.with_summaries(true), &boxes);
    let good = OwnedSnapshot::from(index.snapshot());
    assert!(good.clone().into_index().is_ok());
    let w = good.words_per_mask;

    // A dead slot (id 70 of 128) appears in mask 0: the live mask disagrees.
    let mut ghost = good.clone();
    ghost.masks[1] |= 1 << (70 - 64);
    match ghost.into_index() {
        Err(SnapshotError::Inconsistent(Inconsistency::Ghost { object: 70, .. })) => {}
        other => panic!("ghost bit: {other:?}"),
    }

    // Object 5 vanishes from every slice of axis 0.
    let mut uncovered = good.clone();
    let slices_x = good.grid.slices()[0] as usize;
    for mask in 0..slices_x {
        uncovered.masks[mask * w] &= !(1 << 5);
    }
    assert!(
        matches!(uncovered.into_index(), Err(SnapshotError::Inconsistent(_))),
        "uncovered object"
    );

    // Truncated and padded parts.
    let mut short = good.clone();
    short.masks.pop();
    assert_eq!(
        short.into_index().err(),
        Some(SnapshotError::Shape(Error::BufferSize {
            expected: good.masks.len(),
            got: good.masks.len() - 1
        })),
        "truncated masks"
    );
    // A word moved from one part to another keeps the total but not the parts.
    let mut moved = good.clone();
    let word = moved.masks.pop().unwrap();
    moved.summaries.push(word);
    assert!(
        matches!(
            moved.into_index(),
            Err(SnapshotError::Shape(Error::BufferSize { .. }))
        ),
        "a word moved between parts"
    );
    let mut long = good.clone();
    long.summaries.push(0);
    assert!(
        matches!(
            long.into_index(),
            Err(SnapshotError::Shape(Error::BufferSize { .. }))
        ),
        "padded summaries"
    );
    let mut no_words = good.clone();
    no_words.words_per_mask = 0;
    assert_eq!(
        no_words.into_index().err(),
        Some(SnapshotError::Shape(Error::WordsPerMask { words: 0 }))
    );

    // A grid that `Grid::new` refuses, and bytes cut short: reading fails, no panic.
    let text = serde_json::to_string(&index.snapshot()).unwrap();
    let bad_grid = text.replacen("\"slices\":[6,6,6]", "\"slices\":[6,0,6]", 1);
    assert_ne!(bad_grid, text, "the grid is written as expected");
    let err = serde_json::from_str::<OwnedSnapshot<3>>(&bad_grid).unwrap_err();
    assert!(err.to_string().contains("axis 1"), "{err}");
    for cut in [1, text.len() / 3, text.len() - 1] {
        assert!(serde_json::from_str::<OwnedSnapshot<3>>(&text[..cut]).is_err());
    }
    // A 2-axis snapshot is not a 3-axis one.
    assert!(serde_json::from_str::<OwnedSnapshot<2>>(&text).is_err());
}
