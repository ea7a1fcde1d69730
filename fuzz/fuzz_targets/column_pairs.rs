//! The column sweep (`slicemask::column_sweep`, `ColumnPairs`) on arbitrary boxes: NaN,
//! infinities, huge and subnormal coordinates, inverted and degenerate boxes, in 1 to 4
//! dimensions.
//!
//! Never a panic. A scene with a bad box is refused with the first bad box's own error
//! (and `ColumnPairs::rebuild` keeps the previous answer); any other scene gives exactly
//! the brute-force pairs, each once, `a < b`, also when split into column ranges.
//!
//! `GridBroadPhase` over the same scenes: built from the first, then every box of the
//! second moved in (one frame): a bad move is refused and changes nothing, a good frame
//! gives the second scene's pairs and events that are the difference of the two sets.

#![no_main]

use std::collections::BTreeSet;
use std::ops::ControlFlow;

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use slicemask::column_sweep::ColumnPlan;
use slicemask::Aabb;
use slicemask_fuzz::F;
use slicemask_std::broad_phase::{ColumnPairs, GridBroadPhase};

#[derive(Arbitrary, Debug, Clone, Copy)]
struct FBox {
    lo: [F; 4],
    /// Width from `lo` (the usual case) or a free upper corner.
    hi: [Result<u8, F>; 4],
}

impl FBox {
    fn resolve<const D: usize>(&self) -> Aabb<D> {
        let lo: [f32; D] = core::array::from_fn(|a| self.lo[a].value());
        let hi = core::array::from_fn(|a| match self.hi[a] {
            Ok(w) => lo[a] + f32::from(w) * 0.125,
            Err(f) => f.value(),
        });
        Aabb::new(lo, hi)
    }
}

#[derive(Arbitrary, Debug)]
struct Input {
    dims: u8,
    boxes: Vec<FBox>,
    /// Boxes of a second scene for `rebuild`.
    next: Vec<FBox>,
}

fn brute<const D: usize>(boxes: &[Aabb<D>]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for (a, ba) in boxes.iter().enumerate() {
        for (b, bb) in boxes.iter().enumerate().skip(a + 1) {
            if ba.intersects(bb) {
                out.push((a as u32, b as u32));
            }
        }
    }
    out
}

/// Checks one scene; returns its pairs if it is a good one.
fn check<const D: usize>(boxes: &[Aabb<D>]) -> Option<Vec<(u32, u32)>> {
    let first_bad = boxes.iter().find_map(|b| b.check().err());
    let plan = match (ColumnPlan::new(boxes), first_bad) {
        (Err(e), Some(bad)) => {
            assert_eq!(e, bad, "not the first bad box's error");
            return None;
        }
        (Err(e), None) => panic!("good boxes refused: {e:?}"),
        (Ok(_), Some(bad)) => panic!("bad box accepted: {bad:?}"),
        (Ok(plan), None) => plan,
    };
    let mut floats = vec![0.0f32; plan.floats_len()];
    let mut words = vec![0u32; plan.words_len()];
    let sweep = plan
        .fill(boxes, &mut floats, &mut words)
        .expect("planned boxes fill");
    let mut got = Vec::new();
    let _ = sweep.for_each_pair(|a, b| {
        got.push((a, b));
        ControlFlow::<()>::Continue(())
    });
    let mut split = Vec::new();
    let c = plan.columns();
    for range in [0..c / 2, c / 2..c] {
        let _ = sweep.for_each_pair_in(range, |a, b| {
            split.push((a, b));
            ControlFlow::<()>::Continue(())
        });
    }
    got.sort_unstable();
    split.sort_unstable();
    let truth = brute(boxes);
    assert_eq!(got, truth, "column sweep vs brute force");
    assert_eq!(split, truth, "split columns vs brute force");
    Some(truth)
}

fn run<const D: usize>(input: &Input) {
    let boxes: Vec<Aabb<D>> = input.boxes.iter().take(96).map(FBox::resolve).collect();
    let next: Vec<Aabb<D>> = input.next.iter().take(96).map(FBox::resolve).collect();
    let first = check(&boxes);
    let second = check(&next);
    // The owned form: a refused rebuild keeps the previous answer.
    if let Some(first) = first {
        let mut owned = ColumnPairs::new(&boxes).expect("good boxes");
        assert_eq!(owned.pairs(), first);
        match (owned.rebuild(&next), second.clone()) {
            (Ok(()), Some(second)) => assert_eq!(owned.pairs(), second),
            (Err(_), None) => assert_eq!(owned.pairs(), first),
            (r, s) => panic!("rebuild {r:?} for a scene whose check gave {s:?}"),
        }
        frame(&boxes, &first, &next, second.as_deref());
    }
}

/// One frame of `GridBroadPhase` from the good scene `boxes` (pairs `first`): object `i`
/// moves to `next[i]` (extra boxes of `next` name unknown ids when `next` is longer).
fn frame<const D: usize>(
    boxes: &[Aabb<D>],
    first: &[(u32, u32)],
    next: &[Aabb<D>],
    second: Option<&[(u32, u32)]>,
) {
    let mut world = GridBroadPhase::new(boxes).expect("good boxes");
    assert_eq!(world.pairs(), first, "grid broad phase: first pairs");
    let moves: Vec<(u32, Aabb<D>)> = next
        .iter()
        .enumerate()
        .map(|(i, b)| (i as u32, *b))
        .collect();
    let bad = moves.iter().find_map(|&(id, b)| {
        if id as usize >= boxes.len() {
            Some(slicemask::Error::UnknownId { id })
        } else {
            b.check().err()
        }
    });
    match (world.step(&moves), bad) {
        (Err(e), Some(bad)) => {
            assert_eq!(e, bad, "not the first bad move's error");
            assert_eq!(world.pairs(), first, "a refused frame changed the pairs");
            assert_eq!(world.boxes(), boxes, "a refused frame changed the boxes");
        }
        (Ok(events), None) => {
            let mut now = boxes.to_vec();
            now[..next.len()].copy_from_slice(next);
            let truth = match (second, next.len() == boxes.len()) {
                (Some(second), true) => second.to_vec(),
                _ => brute(&now),
            };
            assert_eq!(world.pairs(), truth, "grid broad phase after a frame");
            let (before, after): (BTreeSet<_>, BTreeSet<_>) = (
                first.iter().copied().collect(),
                truth.iter().copied().collect(),
            );
            let mut started = events.started.clone();
            let mut stopped = events.stopped.clone();
            started.sort_unstable();
            stopped.sort_unstable();
            assert_eq!(
                started,
                after.difference(&before).copied().collect::<Vec<_>>()
            );
            assert_eq!(
                stopped,
                before.difference(&after).copied().collect::<Vec<_>>()
            );
        }
        (r, b) => panic!("frame {r:?} for moves whose first bad one is {b:?}"),
    }
}

fuzz_target!(|input: Input| {
    match input.dims % 4 {
        0 => run::<1>(&input),
        1 => run::<2>(&input),
        2 => run::<3>(&input),
        _ => run::<4>(&input),
    }
});
