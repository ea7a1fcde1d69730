//! The broad phase against brute force: every layout and option, one word to many, the
//! sweep path and the fallback, degenerate scenes, and pair events against the difference
//! of two full pair sets.

use std::collections::BTreeSet;
use std::ops::ControlFlow;

use proptest::prelude::*;
use slicemask::{Aabb, CellRange, Grid, IdOrder, Layout, ObjectId, Options};
use slicemask_std::broad_phase::{parallel_pairs, tiled_order, BroadPhase};
use slicemask_std::GrowableMasks;
use slicemask_tests::box_in_unit;

type PairSet = BTreeSet<(ObjectId, ObjectId)>;

fn unit<const D: usize>() -> Aabb<D> {
    Aabb::new([0.0; D], [1.0; D])
}

/// Every option the index has.
fn all_options() -> Vec<Options> {
    let mut out = Vec::new();
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        for summaries in [false, true] {
            let base = Options::PLAIN.with_layout(layout).with_summaries(summaries);
            out.push(base);
            out.push(base.with_id_order(IdOrder::Hilbert));
            out.push(base.with_id_order(IdOrder::Morton));
            out.push(base.with_id_order(IdOrder::Sweep));
            out.push(base.with_id_order(IdOrder::Tiled));
        }
    }
    out
}

/// Brute force: the pairs of ids `a < b` whose items `meet`.
fn pairs_where<T>(items: &[T], meet: impl Fn(&T, &T) -> bool) -> PairSet {
    let mut out = PairSet::new();
    for a in 0..items.len() {
        for b in a + 1..items.len() {
            if meet(&items[a], &items[b]) {
                out.insert((a as ObjectId, b as ObjectId));
            }
        }
    }
    out
}

/// Brute force: pairs of ids whose boxes overlap exactly, `a < b`.
fn exact_pairs<const D: usize>(boxes: &[Aabb<D>]) -> PairSet {
    pairs_where(boxes, Aabb::intersects)
}

/// Brute force at slice granularity: pairs whose covered slice ranges overlap.
fn candidate_pairs<const D: usize>(grid: &Grid<D>, boxes: &[Aabb<D>]) -> PairSet {
    let ranges: Vec<_> = boxes
        .iter()
        .map(|b| grid.cover(b).expect("valid"))
        .collect();
    pairs_where(&ranges, CellRange::overlaps)
}

/// An index over the unit domain (`m` slices per axis, room for `capacity`) with ids in
/// tiled order, built from `boxes`.
fn tiled_index<const D: usize>(boxes: &[Aabb<D>], m: usize, capacity: usize) -> GrowableMasks<D> {
    let grid = Grid::uniform(unit::<D>(), m).expect("grid");
    let options = Options::PLAIN.with_id_order(IdOrder::Tiled);
    let mut ix = GrowableMasks::with_options(grid, capacity, options).expect("ix");
    ix.build(boxes).expect("build");
    ix
}

/// Collects pairs, failing on a duplicate, a self pair or `a >= b`.
fn collect(mut run: impl FnMut(&mut dyn FnMut(ObjectId, ObjectId))) -> PairSet {
    let mut out = PairSet::new();
    run(&mut |a, b| {
        assert!(a < b, "pair ({a}, {b}) not ordered");
        assert!(out.insert((a, b)), "pair ({a}, {b}) reported twice");
    });
    out
}

fn index_pairs<const D: usize>(ix: &GrowableMasks<D>, boxes: Option<&[Aabb<D>]>) -> PairSet {
    collect(|sink| {
        let _ = match boxes {
            Some(boxes) => ix.pairs().exact(boxes).for_each(|a, b| {
                sink(a, b);
                ControlFlow::<()>::Continue(())
            }),
            None => ix.pairs().for_each(|a, b| {
                sink(a, b);
                ControlFlow::<()>::Continue(())
            }),
        };
    })
}

/// Checks one scene under every option, with `extra_capacity` more slots than boxes (more
/// words per mask than needed, so the run crosses empty words).
fn check_scene<const D: usize>(slices: [usize; D], boxes: &[Aabb<D>], extra_capacity: usize) {
    let grid = Grid::new(unit(), slices).expect("grid");
    let exact = exact_pairs(boxes);
    let candidates = candidate_pairs(&grid, boxes);
    assert!(
        exact.is_subset(&candidates),
        "the exact test only removes pairs"
    );
    for options in all_options() {
        let mut ix =
            GrowableMasks::with_options(grid, boxes.len() + extra_capacity, options).expect("ix");
        ix.build(boxes).expect("build");
        if options.curve_ids && options.id_order == IdOrder::Sweep {
            assert!(
                ix.sweep_axis().is_some(),
                "sweep order must give the fast path"
            );
        }
        if options.curve_ids && options.id_order == IdOrder::Tiled && !boxes.is_empty() {
            assert!(ix.is_tiled(), "tiled order must give the tiled sweep");
        }
        assert_eq!(
            index_pairs(&ix, Some(boxes)),
            exact,
            "exact pairs, {options:?}"
        );
        assert_eq!(
            index_pairs(&ix, None),
            candidates,
            "candidate pairs, {options:?}"
        );
        assert_eq!(ix.pairs().count(), candidates.len(), "count, {options:?}");
        let swept = ix.overlapping_pairs(boxes).expect("finite boxes");
        assert!(swept.windows(2).all(|w| w[0] < w[1]), "sorted, once each");
        assert_eq!(
            swept.into_iter().collect::<PairSet>(),
            exact,
            "column sweep of the index, {options:?}"
        );
        // Disjoint slot ranges partition the pairs.
        let cap = ix.capacity();
        let mut parts = PairSet::new();
        for start in (0..cap).step_by(37) {
            let part = collect(|sink| {
                let _ = ix
                    .pairs()
                    .exact(boxes)
                    .for_each_from_slots(start..start + 37, |a, b| {
                        sink(a, b);
                        ControlFlow::<()>::Continue(())
                    });
            });
            assert!(parts.is_disjoint(&part), "slot parts overlap, {options:?}");
            parts.extend(part);
        }
        assert_eq!(parts, exact, "slot parts, {options:?}");
        let parallel = parallel_pairs(ix.as_inner(), boxes);
        assert_eq!(parallel.len(), exact.len(), "parallel count, {options:?}");
        assert_eq!(
            parallel.into_iter().collect::<PairSet>(),
            exact,
            "parallel, {options:?}"
        );
    }
}

/// Plain ids over boxes given in tiled order: the index sees the order itself, and the
/// tiled sweep's pairs, mapped back through the order, are the exact pairs.
fn check_presorted_tiled<const D: usize>(slices: [usize; D], boxes: &[Aabb<D>]) {
    let grid = Grid::new(unit(), slices).expect("grid");
    let order = tiled_order(grid, boxes).expect("order");
    let mut seen = vec![false; boxes.len()];
    order.iter().for_each(|&i| seen[i as usize] = true);
    assert!(seen.iter().all(|&s| s), "the order is a permutation");
    let sorted: Vec<Aabb<D>> = order.iter().map(|&i| boxes[i as usize]).collect();
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        let options = Options::PLAIN.with_layout(layout);
        let mut ix = GrowableMasks::with_options(grid, boxes.len(), options).expect("ix");
        ix.build(&sorted).expect("build");
        assert!(
            ix.is_tiled() || boxes.is_empty(),
            "plain ids in tiled order"
        );
        let mapped: PairSet = index_pairs(&ix, Some(&sorted))
            .into_iter()
            .map(|(a, b)| {
                let (a, b) = (order[a as usize], order[b as usize]);
                (a.min(b), a.max(b))
            })
            .collect();
        assert_eq!(mapped, exact_pairs(boxes), "presorted tiled, {layout:?}");
    }
}

/// Boxes sorted by their lower x face: the plain ids are then in sweep order.
fn sorted_by_x<const D: usize>(boxes: &[Aabb<D>]) -> Vec<Aabb<D>> {
    let mut out = boxes.to_vec();
    out.sort_by(|a, b| a.lo[0].total_cmp(&b.lo[0]));
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn three_d_pairs_equal_brute_force(
        m in 1u32..9,
        boxes in proptest::collection::vec(box_in_unit::<3>(8), 0..150),
        extra in 0usize..200,
        sort in any::<bool>(),
    ) {
        let boxes = if sort { sorted_by_x(&boxes) } else { boxes };
        check_scene([m as usize, 8, 3], &boxes, extra);
        check_presorted_tiled([m as usize, 8, 3], &boxes);
    }

    #[test]
    fn one_d_pairs_equal_brute_force(
        m in 1u32..12,
        boxes in proptest::collection::vec(box_in_unit::<1>(8), 0..100),
    ) {
        check_scene([m as usize], &boxes, 0);
        check_presorted_tiled([m as usize], &boxes);
    }

    #[test]
    fn four_d_pairs_equal_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<4>(8), 0..80),
    ) {
        check_scene([3, 4, 2, 5], &boxes, 0);
    }

    #[test]
    fn two_d_pairs_equal_brute_force(
        m in 1u32..12,
        boxes in proptest::collection::vec(box_in_unit::<2>(8), 0..200),
        sort in any::<bool>(),
    ) {
        let boxes = if sort { sorted_by_x(&boxes) } else { boxes };
        check_scene([m as usize, 5], &boxes, 0);
        check_presorted_tiled([m as usize, 5], &boxes);
    }

    /// Moves and inserts after a sweep-ordered build: the order is kept or dropped, and the
    /// pairs stay right either way; `reorder` brings the fast path back.
    #[test]
    fn updates_keep_pairs_right(
        boxes in proptest::collection::vec(box_in_unit::<3>(8), 1..120),
        moves in proptest::collection::vec((any::<prop::sample::Index>(), box_in_unit::<3>(8)), 0..30),
        inserts in proptest::collection::vec(box_in_unit::<3>(8), 0..10),
        layout in prop_oneof![Just(Layout::Slices), Just(Layout::PrefixSuffix)],
        tiled in any::<bool>(),
    ) {
        let grid = Grid::uniform(unit::<3>(), 6).expect("grid");
        let order = if tiled { IdOrder::Tiled } else { IdOrder::Sweep };
        let options = Options::PLAIN.with_layout(layout).with_id_order(order);
        let mut ix = GrowableMasks::with_options(grid, 64, options).expect("ix");
        let mut boxes = boxes;
        ix.build(&boxes).expect("build");
        for (which, to) in &moves {
            let id = which.index(boxes.len());
            ix.move_to(id as ObjectId, to).expect("move");
            boxes[id] = *to;
            prop_assert!(!ix.is_tiled(), "a move ends the tiled order");
            prop_assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
        }
        for b in &inserts {
            let id = ix.insert(b).expect("insert") as usize;
            prop_assert_eq!(id, boxes.len());
            boxes.push(*b);
        }
        prop_assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
        prop_assert_eq!(index_pairs(&ix, None), candidate_pairs(&grid, &boxes));
        let swept: PairSet = ix.overlapping_pairs(&boxes).expect("finite").into_iter().collect();
        prop_assert_eq!(swept, exact_pairs(&boxes));
        if !inserts.is_empty() {
            prop_assert!(!ix.is_tiled(), "an insert ends the tiled order");
        }
        ix.reorder(&boxes).expect("reorder");
        if tiled {
            prop_assert!(ix.is_tiled(), "reorder restores the tiled order");
        } else {
            prop_assert!(ix.sweep_axis().is_some());
        }
        prop_assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
    }

    /// Pair events after each batch of moves are the difference of the full pair sets
    /// before and after.
    #[test]
    fn events_are_the_difference_of_full_pair_sets(
        boxes in proptest::collection::vec(box_in_unit::<3>(8), 0..120),
        frames in proptest::collection::vec(
            proptest::collection::vec((any::<prop::sample::Index>(), box_in_unit::<3>(8)), 0..25),
            1..5,
        ),
        summaries in any::<bool>(),
    ) {
        let grid = Grid::uniform(unit::<3>(), 7).expect("grid");
        let options = Options::PLAIN.with_summaries(summaries).with_id_order(IdOrder::Sweep);
        let mut world = BroadPhase::new(grid, options, &boxes).expect("broad phase");
        let mut boxes = boxes;
        prop_assert_eq!(world.pairs().iter().copied().collect::<PairSet>(), exact_pairs(&boxes));
        for frame in &frames {
            if boxes.is_empty() {
                break;
            }
            let before = exact_pairs(&boxes);
            let moves: Vec<(ObjectId, Aabb<3>)> = frame
                .iter()
                .map(|(which, to)| (which.index(boxes.len()) as ObjectId, *to))
                .collect();
            for &(id, to) in &moves {
                boxes[id as usize] = to;
            }
            let events = world.step(&moves).expect("step");
            let after = exact_pairs(&boxes);
            let started: PairSet = events.started.iter().copied().collect();
            let stopped: PairSet = events.stopped.iter().copied().collect();
            prop_assert_eq!(started.len(), events.started.len(), "a pair started twice");
            prop_assert_eq!(stopped.len(), events.stopped.len(), "a pair stopped twice");
            prop_assert_eq!(&started, &after.difference(&before).copied().collect::<PairSet>());
            prop_assert_eq!(&stopped, &before.difference(&after).copied().collect::<PairSet>());
            prop_assert_eq!(world.pairs().iter().copied().collect::<PairSet>(), after);
        }
    }
}

#[test]
fn many_words_sorted_and_not() {
    // A few hundred small boxes: 2-8 words per mask, runs crossing word boundaries.
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32
    };
    let boxes: Vec<Aabb<3>> = (0..450)
        .map(|_| {
            let c = [next(), next(), next()];
            let h = 0.01 + 0.05 * next();
            Aabb::new(c.map(|x| (x - h).max(0.0)), c.map(|x| (x + h).min(1.0)))
        })
        .collect();
    assert!(
        exact_pairs(&boxes).len() > 50,
        "the scene has pairs to find"
    );
    check_scene([10, 10, 10], &boxes, 0);
    check_scene([10, 10, 10], &sorted_by_x(&boxes), 300);
    check_scene([1, 1, 1], &boxes, 0);
}

#[test]
fn removal_ends_the_tiled_order_and_pairs_stay_right() {
    let boxes: Vec<Aabb<3>> = (0..90)
        .map(|i| {
            let t = (i % 9) as f32 / 10.0;
            let u = (i / 9) as f32 / 10.0;
            Aabb::new([t, u, 0.1], [t + 0.15, u + 0.12, 0.3])
        })
        .collect();
    let mut ix = tiled_index(&boxes, 8, 90);
    assert!(ix.is_tiled());
    ix.remove(17).expect("remove");
    assert!(!ix.is_tiled(), "a freed slot ends the tiled order");
    let want: PairSet = exact_pairs(&boxes)
        .into_iter()
        .filter(|&(a, b)| a != 17 && b != 17)
        .collect();
    assert_eq!(index_pairs(&ix, Some(&boxes)), want);
}

#[test]
fn boxes_not_in_the_index_order_fall_back() {
    // Built tiled from `boxes`, asked with the boxes in another order: the order check
    // fails and the region query per object answers. Whatever it finds is reported once
    // and overlaps under the boxes given; with the index's own boxes it is exact again.
    let boxes: Vec<Aabb<2>> = (0..60)
        .map(|i| {
            let t = (i as f32 * 0.618).fract() * 0.9;
            let u = (i as f32 * 0.377).fract() * 0.9;
            Aabb::new([t, u], [t + 0.1, u + 0.1])
        })
        .collect();
    let ix = tiled_index(&boxes, 6, 60);
    assert!(ix.is_tiled());
    let reversed: Vec<Aabb<2>> = boxes.iter().rev().copied().collect();
    let got = index_pairs(&ix, Some(&reversed));
    assert!(got.is_subset(&exact_pairs(&reversed)));
    assert!(!got.is_empty(), "the fallback found pairs");
    assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
}

#[test]
fn one_wide_box_among_small_ones() {
    // The widest box sets the tile width: tiles get coarse, pairs stay right.
    let mut boxes: Vec<Aabb<3>> = (0..200)
        .map(|i| {
            let c = [
                (i % 7) as f32 / 7.0,
                (i / 7 % 6) as f32 / 6.0,
                (i % 5) as f32 / 5.0,
            ];
            Aabb::new(c, c.map(|x| x + 0.05))
        })
        .collect();
    boxes.push(Aabb::new([0.0, 0.4, 0.0], [1.0, 0.45, 0.9]));
    check_scene([9, 9, 9], &boxes, 0);
    check_presorted_tiled([9, 9, 9], &boxes);
}

#[test]
fn coarse_tiles_fall_back_to_the_global_sweep() {
    // One box over the whole square makes a single column of 400 boxes: the tiled order
    // is not chosen, the ids follow the global sweep, and the pairs stay right.
    let mut boxes: Vec<Aabb<2>> = (0..400)
        .map(|i| {
            let (x, y) = ((i % 20) as f32 / 20.0, (i / 20) as f32 / 20.0);
            Aabb::new([x, y], [x + 0.06, y + 0.06])
        })
        .collect();
    boxes.push(Aabb::new([0.0, 0.0], [1.0, 1.0]));
    let mut ix = tiled_index(&boxes, 16, boxes.len());
    assert!(!ix.is_tiled(), "a column of 400 boxes is too coarse");
    assert!(ix.sweep_axis().is_some(), "the global sweep order instead");
    assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
    boxes.pop();
    ix.build(&boxes).expect("build");
    assert!(ix.is_tiled(), "without the wide box the tiles are fine");
    assert_eq!(index_pairs(&ix, Some(&boxes)), exact_pairs(&boxes));
}

#[test]
fn all_boxes_identical() {
    let boxes = vec![Aabb::new([0.3; 3], [0.4; 3]); 70];
    let n = boxes.len() as u32;
    assert_eq!(exact_pairs(&boxes).len() as u32, n * (n - 1) / 2);
    check_scene([5, 5, 5], &boxes, 0);
}

#[test]
fn all_in_one_cell() {
    let boxes: Vec<Aabb<2>> = (0..130)
        .map(|i| {
            let t = 0.01 + 0.0005 * i as f32;
            Aabb::new([t, 0.02], [t + 0.001, 0.03])
        })
        .collect();
    let grid = Grid::uniform(unit::<2>(), 4).expect("grid");
    assert!(boxes
        .iter()
        .all(|b| grid.cover(b).expect("ok").cell_count() == 1));
    check_scene([4, 4], &boxes, 0);
}

#[test]
fn none_overlapping() {
    // A 10x10 lattice of boxes with gaps between them.
    let boxes: Vec<Aabb<2>> = (0..100)
        .map(|i| {
            let (x, y) = ((i % 10) as f32 / 10.0, (i / 10) as f32 / 10.0);
            Aabb::new([x + 0.01, y + 0.01], [x + 0.09, y + 0.09])
        })
        .collect();
    assert!(exact_pairs(&boxes).is_empty());
    check_scene([10, 10], &boxes, 0);
    // Nine slices: neighbours share slices, so candidates exist, but no exact pair.
    check_scene([9, 9], &boxes, 0);
}

#[test]
fn touching_faces_overlap() {
    // The boundary rule: boxes are closed, so a shared face is an overlap; a face on a
    // slice boundary covers the slice above, so candidates agree with the exact test.
    let boxes = vec![
        Aabb::new([0.0, 0.0], [0.25, 0.5]),
        Aabb::new([0.25, 0.0], [0.5, 0.5]), // shares the face x = 0.25 with box 0
        Aabb::new([0.5, 0.5], [0.75, 0.75]), // shares only the corner (0.5, 0.5) with box 1
        Aabb::new([0.76, 0.0], [1.0, 0.2]), // a gap of 0.01 to box 2
    ];
    let expected: PairSet = [(0, 1), (1, 2)].into_iter().collect();
    assert_eq!(exact_pairs(&boxes), expected);
    let grid = Grid::uniform(unit::<2>(), 4).expect("grid");
    for options in all_options() {
        let mut ix = GrowableMasks::with_options(grid, 4, options).expect("ix");
        ix.build(&boxes).expect("build");
        assert_eq!(index_pairs(&ix, Some(&boxes)), expected, "{options:?}");
    }
    check_scene([4, 4], &boxes, 0);
}

#[test]
fn visit_break_stops_and_returns_the_value() {
    let boxes = vec![Aabb::new([0.1; 3], [0.2; 3]); 10];
    let grid = Grid::uniform(unit::<3>(), 4).expect("grid");
    for options in all_options() {
        let mut ix = GrowableMasks::with_options(grid, 10, options).expect("ix");
        ix.build(&boxes).expect("build");
        let mut seen = 0;
        let flow = ix.pairs().exact(boxes.as_slice()).for_each(|a, b| {
            seen += 1;
            if seen == 3 {
                ControlFlow::Break((a, b))
            } else {
                ControlFlow::Continue(())
            }
        });
        assert!(
            matches!(flow, ControlFlow::Break((a, b)) if a < b),
            "{options:?}"
        );
        assert_eq!(seen, 3, "{options:?}");
    }
}

#[test]
fn boxes_missing_or_bad_take_part_in_no_pair() {
    let boxes = vec![Aabb::new([0.1; 3], [0.3; 3]); 5];
    let grid = Grid::uniform(unit::<3>(), 4).expect("grid");
    let mut ix = GrowableMasks::with_options(grid, 5, Options::PLAIN).expect("ix");
    ix.build(&boxes).expect("build");
    // Only three boxes given, one of them NaN: only the pair (0, 1) remains.
    let short = [boxes[0], boxes[1], Aabb::new([f32::NAN; 3], [0.2; 3])];
    let expected: PairSet = [(0, 1)].into_iter().collect();
    assert_eq!(index_pairs(&ix, Some(&short)), expected);
    assert_eq!(
        ix.overlapping_pairs(&short)
            .expect("bad boxes are left out"),
        [(0, 1)]
    );
    // A removed object takes part in no pair either, whatever its box says.
    ix.remove(0).expect("live");
    assert_eq!(
        ix.overlapping_pairs(&boxes).expect("finite"),
        index_pairs(&ix, Some(&boxes))
            .into_iter()
            .collect::<Vec<_>>()
    );
    assert!(ix
        .overlapping_pairs(&boxes)
        .expect("finite")
        .iter()
        .all(|&(a, _)| a != 0));
}
