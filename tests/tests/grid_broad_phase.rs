//! `GridBroadPhase` against brute force: the first pair set, and after every frame the pair
//! set and the events (the difference of the two full pair sets), in 1 to 4 axes, with
//! moves inside, across and far outside the first scene's cells, repeated ids in a frame,
//! and degenerate scenes; bad moves are typed errors that change nothing.

use std::collections::BTreeSet;

use proptest::prelude::*;
use slicemask::{Aabb, Error, ObjectId};
use slicemask_std::broad_phase::GridBroadPhase;
use slicemask_tests::box_in_unit;

type PairSet = BTreeSet<(ObjectId, ObjectId)>;

fn exact_pairs<const D: usize>(boxes: &[Aabb<D>]) -> PairSet {
    let mut out = PairSet::new();
    for a in 0..boxes.len() {
        for b in a + 1..boxes.len() {
            if boxes[a].intersects(&boxes[b]) {
                out.insert((a as ObjectId, b as ObjectId));
            }
        }
    }
    out
}

/// A box near the unit cube, or (one in four) shifted up to 3 units away from it.
fn moved_box<const D: usize>() -> impl Strategy<Value = Aabb<D>> {
    (
        box_in_unit::<D>(8),
        any::<bool>(),
        any::<bool>(),
        -3.0f32..3.0,
    )
        .prop_map(|(b, far, far2, shift)| {
            if far && far2 {
                Aabb::new(b.lo.map(|x| x + shift), b.hi.map(|x| x + shift))
            } else {
                b
            }
        })
}

type Frames<const D: usize> = Vec<Vec<(prop::sample::Index, Aabb<D>)>>;

/// The frames with their indices taken over `n` objects.
fn resolved<const D: usize>(frames: &Frames<D>, n: usize) -> Vec<Vec<(ObjectId, Aabb<D>)>> {
    frames
        .iter()
        .map(|f| {
            f.iter()
                .map(|(which, to)| (which.index(n.max(1)) as ObjectId, *to))
                .collect()
        })
        .collect()
}

/// Runs `frames` of moves and checks every frame.
fn check_frames<const D: usize>(
    boxes: Vec<Aabb<D>>,
    frames: &[Vec<(ObjectId, Aabb<D>)>],
) -> Result<(), TestCaseError> {
    let mut world = GridBroadPhase::new(&boxes).expect("valid boxes");
    let mut boxes = boxes;
    prop_assert_eq!(
        world.pairs().into_iter().collect::<PairSet>(),
        exact_pairs(&boxes)
    );
    for frame in frames {
        if boxes.is_empty() {
            break;
        }
        let before = exact_pairs(&boxes);
        let moves = frame.clone();
        // A later move of the same id wins.
        for &(id, to) in &moves {
            boxes[id as usize] = to;
        }
        let events = world.step(&moves).expect("valid moves");
        let after = exact_pairs(&boxes);
        let started: PairSet = events.started.iter().copied().collect();
        let stopped: PairSet = events.stopped.iter().copied().collect();
        prop_assert_eq!(started.len(), events.started.len(), "a pair started twice");
        prop_assert_eq!(stopped.len(), events.stopped.len(), "a pair stopped twice");
        prop_assert_eq!(
            &started,
            &after.difference(&before).copied().collect::<PairSet>()
        );
        prop_assert_eq!(
            &stopped,
            &before.difference(&after).copied().collect::<PairSet>()
        );
        prop_assert_eq!(world.pairs().into_iter().collect::<PairSet>(), after);
        prop_assert_eq!(world.boxes(), boxes.as_slice());
        for (id, _) in boxes.iter().enumerate() {
            let id = id as ObjectId;
            let expected: Vec<ObjectId> = (0..boxes.len() as ObjectId)
                .filter(|&b| b != id && boxes[id as usize].intersects(&boxes[b as usize]))
                .collect();
            prop_assert_eq!(world.partners(id), expected.as_slice());
        }
    }
    Ok(())
}

fn frames_of<const D: usize>(moves: usize) -> impl Strategy<Value = Frames<D>> {
    proptest::collection::vec(
        proptest::collection::vec((any::<prop::sample::Index>(), moved_box::<D>()), 0..moves),
        1..6,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn three_d_frames_equal_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<3>(8), 0..150),
        frames in frames_of::<3>(40),
    ) {
        let frames = resolved(&frames, boxes.len());
        check_frames(boxes, &frames)?;
    }

    #[test]
    fn two_d_frames_equal_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<2>(8), 0..150),
        frames in frames_of::<2>(40),
    ) {
        let frames = resolved(&frames, boxes.len());
        check_frames(boxes, &frames)?;
    }

    #[test]
    fn one_d_frames_equal_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<1>(8), 0..80),
        frames in frames_of::<1>(20),
    ) {
        let frames = resolved(&frames, boxes.len());
        check_frames(boxes, &frames)?;
    }

    #[test]
    fn four_d_frames_equal_brute_force(
        boxes in proptest::collection::vec(box_in_unit::<4>(8), 0..80),
        frames in frames_of::<4>(20),
    ) {
        let frames = resolved(&frames, boxes.len());
        check_frames(boxes, &frames)?;
    }

    /// Many small boxes (many cells, several blocks per cell), each frame moving a good
    /// part of them by less than a box width.
    #[test]
    fn small_moves_in_a_dense_scene(
        seed in any::<u64>(),
        frames in 1usize..4,
    ) {
        let n = 600;
        let mut rng = seed | 1;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 40) as f32 / (1u64 << 24) as f32
        };
        let boxes: Vec<Aabb<3>> = (0..n)
            .map(|_| {
                let c = [next(), next(), next()];
                let s = 0.02 + 0.04 * next();
                Aabb::new(c, c.map(|x| x + s))
            })
            .collect();
        let frames: Vec<Vec<(ObjectId, Aabb<3>)>> = (0..frames)
            .map(|_| {
                (0..n / 3)
                    .map(|_| {
                        let id = (next() * n as f32) as usize % n;
                        let d = [next() - 0.5, next() - 0.5, next() - 0.5].map(|x| x * 0.03);
                        let b = boxes[id];
                        let to = Aabb::new(
                            [b.lo[0] + d[0], b.lo[1] + d[1], b.lo[2] + d[2]],
                            [b.hi[0] + d[0], b.hi[1] + d[1], b.hi[2] + d[2]],
                        );
                        (id as ObjectId, to)
                    })
                    .collect()
            })
            .collect();
        check_frames(boxes, &frames)?;
    }
}

#[test]
fn all_boxes_identical_then_all_apart() {
    let n = 70u32;
    let boxes = vec![Aabb::new([0.25; 3], [0.5; 3]); n as usize];
    let mut world = GridBroadPhase::new(&boxes).expect("boxes");
    assert_eq!(world.pairs().len(), (n * (n - 1) / 2) as usize);
    let apart: Vec<(ObjectId, Aabb<3>)> = (0..n)
        .map(|i| {
            let x = i as f32 * 2.0;
            (i, Aabb::new([x, 0.0, 0.0], [x + 1.0, 1.0, 1.0]))
        })
        .collect();
    let events = world.step(&apart).expect("moves");
    assert!(events.started.is_empty());
    assert_eq!(events.stopped.len(), (n * (n - 1) / 2) as usize);
    assert!(world.pairs().is_empty());
    // And back into one point: every pair starts again.
    let together: Vec<(ObjectId, Aabb<3>)> =
        (0..n).map(|i| (i, Aabb::new([7.0; 3], [7.0; 3]))).collect();
    let events = world.step(&together).expect("moves");
    assert_eq!(events.started.len(), (n * (n - 1) / 2) as usize);
    assert!(events.stopped.is_empty());
}

#[test]
fn touching_faces_overlap() {
    // A row of unit squares sharing edges: neighbours overlap, the next but one does not.
    let boxes: Vec<Aabb<2>> = (0..10)
        .map(|i| Aabb::new([i as f32, 0.0], [i as f32 + 1.0, 1.0]))
        .collect();
    let world = GridBroadPhase::new(&boxes).expect("boxes");
    let expected: Vec<(ObjectId, ObjectId)> = (0..9).map(|i| (i, i + 1)).collect();
    assert_eq!(world.pairs(), expected);
}

#[test]
fn empty_scene_and_empty_frames() {
    let mut world = GridBroadPhase::<3>::new(&[]).expect("empty");
    assert!(world.pairs().is_empty());
    assert_eq!(world.step(&[]).expect("no moves"), Default::default());
    let unit = Aabb::new([0.0; 3], [1.0; 3]);
    assert_eq!(world.step(&[(0, unit)]), Err(Error::UnknownId { id: 0 }));
}

#[test]
fn bad_moves_are_typed_errors_and_change_nothing() {
    let boxes: Vec<Aabb<3>> = (0..30)
        .map(|i| {
            let x = (i % 6) as f32 * 0.15;
            let y = (i / 6) as f32 * 0.15;
            Aabb::new([x, y, 0.0], [x + 0.2, y + 0.2, 0.2])
        })
        .collect();
    let mut world = GridBroadPhase::new(&boxes).expect("boxes");
    let good = (3, Aabb::new([0.5, 0.5, 0.0], [0.7, 0.7, 0.2]));
    let pairs = world.pairs();
    let bad: [(Aabb<3>, Error); 4] = [
        (
            Aabb::new([f32::NAN, 0.0, 0.0], [1.0; 3]),
            Error::NonFinite { axis: 0 },
        ),
        (
            Aabb::new([0.0; 3], [1.0, f32::INFINITY, 1.0]),
            Error::NonFinite { axis: 1 },
        ),
        (
            Aabb::new([0.0, 0.0, f32::NEG_INFINITY], [1.0; 3]),
            Error::NonFinite { axis: 2 },
        ),
        (
            Aabb::new([0.0, 0.5, 0.0], [1.0, 0.4, 1.0]),
            Error::InvertedBox { axis: 1 },
        ),
    ];
    for (b, error) in bad {
        // The bad move comes after a good one: neither is applied.
        assert_eq!(world.step(&[good, (5, b)]), Err(error));
        assert_eq!(world.pairs(), pairs);
        assert_eq!(world.boxes(), boxes.as_slice());
    }
    assert_eq!(
        world.step(&[good, (30, boxes[0])]),
        Err(Error::UnknownId { id: 30 })
    );
    assert_eq!(world.pairs(), pairs);
    // The structure is whole: the good move alone gives what recomputation gives.
    let mut moved = boxes.clone();
    moved[3] = good.1;
    world.step(&[good]).expect("good move");
    assert_eq!(
        world.pairs().into_iter().collect::<PairSet>(),
        exact_pairs(&moved)
    );
    // Bad scenes are refused too.
    let nan = [Aabb::new([0.0, f32::NAN], [1.0, 1.0])];
    assert_eq!(
        GridBroadPhase::new(&nan).err(),
        Some(Error::NonFinite { axis: 1 })
    );
}
