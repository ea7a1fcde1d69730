//! The column sweep (`slicemask::column_sweep`, `slicemask_std::broad_phase::ColumnPairs`)
//! against brute force: every overlapping pair once, `a < b`, no self pair, in 1 to 4
//! dimensions, on random scenes of every shape and on degenerate ones; bad input is a
//! typed error that leaves everything as it was.

use std::ops::ControlFlow;

use proptest::prelude::*;
use slicemask::column_sweep::ColumnPlan;
use slicemask::{Aabb, Error};
use slicemask_std::broad_phase::ColumnPairs;

/// Every pair `a < b` whose closed boxes overlap.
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

/// The column sweep's pairs as reported (not deduplicated), sorted.
fn swept<const D: usize>(boxes: &[Aabb<D>]) -> Vec<(u32, u32)> {
    let plan = ColumnPlan::new(boxes).expect("good boxes");
    let mut floats = vec![0.0f32; plan.floats_len()];
    let mut words = vec![0u32; plan.words_len()];
    let sweep = plan
        .fill(boxes, &mut floats, &mut words)
        .expect("sized buffers");
    let mut out = Vec::new();
    let _ = sweep.for_each_pair(|a, b| {
        out.push((a, b));
        ControlFlow::<()>::Continue(())
    });
    // Columns split the pairs: any split reports the same ones.
    let mut split = Vec::new();
    let c = plan.columns();
    for range in [0..c / 3, c / 3..c / 2, c / 2..c + 5] {
        let _ = sweep.for_each_pair_in(range, |a, b| {
            split.push((a, b));
            ControlFlow::<()>::Continue(())
        });
    }
    out.sort_unstable();
    split.sort_unstable();
    assert_eq!(out, split, "split columns report other pairs");
    out
}

fn check<const D: usize>(boxes: &[Aabb<D>]) {
    let truth = brute(boxes);
    let got = swept(boxes);
    assert!(got.iter().all(|&(a, b)| a < b), "a pair not a < b");
    assert_eq!(got, truth, "column sweep vs brute force");
    let owned = ColumnPairs::new(boxes).expect("good boxes");
    assert_eq!(owned.pairs(), truth, "ColumnPairs vs brute force");
    let mut par = owned.par_pairs();
    par.sort_unstable();
    assert_eq!(par, truth, "ColumnPairs::par_pairs vs brute force");
}

/// Boxes from a seed: a mix of scales (most small, some wide, a few spanning the scene,
/// some points), coordinates on a coarse lattice now and then so faces touch exactly.
fn scene<const D: usize>(raw: &[(u32, [u16; 8], [u16; 8])]) -> Vec<Aabb<D>> {
    raw.iter()
        .map(|&(kind, pos, size)| {
            let mut lo = [0.0f32; D];
            let mut hi = [0.0f32; D];
            for a in 0..D {
                let p = f32::from(pos[a]) / 65535.0 * 100.0;
                let s = f32::from(size[a]) / 65535.0;
                let (l, w) = match kind % 8 {
                    0..=3 => (p, s * 3.0),
                    4 => (p, s * 30.0),
                    5 => (p * 0.1, s * 120.0),
                    6 => (p, 0.0),
                    // Lattice: faces at whole units, touching neighbours exactly.
                    _ => ((p / 10.0).floor() * 10.0, 10.0),
                };
                lo[a] = l;
                hi[a] = l + w;
            }
            Aabb::new(lo, hi)
        })
        .collect()
}

fn raw_boxes(max: usize) -> impl Strategy<Value = Vec<(u32, [u16; 8], [u16; 8])>> {
    proptest::collection::vec((any::<u32>(), any::<[u16; 8]>(), any::<[u16; 8]>()), 0..max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn pairs_equal_brute_force_2d(raw in raw_boxes(300)) {
        check::<2>(&scene::<2>(&raw));
    }

    #[test]
    fn pairs_equal_brute_force_3d(raw in raw_boxes(300)) {
        check::<3>(&scene::<3>(&raw));
    }

    #[test]
    fn pairs_equal_brute_force_1d_and_4d(raw in raw_boxes(150)) {
        check::<1>(&scene::<1>(&raw));
        check::<4>(&scene::<4>(&raw));
    }
}

/// Uniform small boxes in large numbers: many columns, runs across blocks of 8.
#[test]
fn many_uniform_boxes() {
    for (p, size) in [(3000usize, 0.02f32), (2000, 0.1), (1500, 0.3)] {
        let boxes = slicemask_std::synthetic::uniform_boxes::<3>(p, size, p as u64);
        check::<3>(&boxes);
        let flat = slicemask_std::synthetic::uniform_boxes::<2>(p, size, 7);
        check::<2>(&flat);
    }
}

#[test]
fn degenerate_scenes() {
    let unit = |lo: [f32; 3], hi: [f32; 3]| Aabb::new(lo, hi);
    // All identical: every pair, each once.
    let same = vec![unit([1.0; 3], [2.0; 3]); 70];
    assert_eq!(swept(&same).len(), 70 * 69 / 2);
    check(&same);
    // All one point.
    check(&vec![unit([3.0; 3], [3.0; 3]); 40]);
    // None overlapping: a lattice with gaps.
    let apart: Vec<_> = (0..512)
        .map(|i| {
            let c = [(i % 8) as f32, ((i / 8) % 8) as f32, (i / 64) as f32];
            unit(c, c.map(|x| x + 0.5))
        })
        .collect();
    assert!(swept(&apart).is_empty());
    check(&apart);
    // Touching faces: closed boxes, so neighbours on the lattice overlap.
    let touching: Vec<_> = (0..343)
        .map(|i| {
            let c = [(i % 7) as f32, ((i / 7) % 7) as f32, (i / 49) as f32];
            unit(c, c.map(|x| x + 1.0))
        })
        .collect();
    // Every box meets the up to 26 neighbours it touches by a face, an edge or a corner:
    // per axis 19 ordered pairs of positions at most 1 apart among 7, so 19^3 ordered
    // pairs of boxes, less the 7^3 self pairs, halved: 3,258.
    assert_eq!(brute(&touching).len(), (19usize.pow(3) - 7usize.pow(3)) / 2);
    assert_eq!(swept(&touching), brute(&touching));
    // One box over everything among small ones (the tiles are coarsened for it).
    let mut big = slicemask_std::synthetic::uniform_boxes::<3>(800, 0.01, 3);
    big.push(unit([-1.0; 3], [2.0; 3]));
    check(&big);
    // Empty and single scenes.
    check::<3>(&[]);
    check(&[unit([0.0; 3], [1.0; 3])]);
}

#[test]
fn bad_boxes_are_typed_errors() {
    let good = Aabb::new([0.0, 0.0], [1.0, 1.0]);
    let nan = Aabb::new([0.0, f32::NAN], [1.0, 1.0]);
    let inf = Aabb::new([0.0, 0.0], [f32::INFINITY, 1.0]);
    let inverted = Aabb::new([0.0, 2.0], [1.0, 1.0]);
    assert_eq!(
        ColumnPlan::new(&[good, nan]),
        Err(Error::NonFinite { axis: 1 })
    );
    assert_eq!(ColumnPlan::new(&[inf]), Err(Error::NonFinite { axis: 0 }));
    assert_eq!(
        ColumnPlan::new(&[good, inverted]),
        Err(Error::InvertedBox { axis: 1 })
    );
    // ColumnPairs keeps its pairs when a rebuild is refused.
    let boxes = [good, Aabb::new([0.5, 0.5], [2.0, 2.0])];
    let mut owned = ColumnPairs::new(&boxes).unwrap();
    assert_eq!(
        owned.rebuild(&[good, inverted, good]),
        Err(Error::InvertedBox { axis: 1 })
    );
    assert_eq!(owned.pairs(), [(0, 1)]);
    // A smaller scene after a larger one: the buffers are reused, the answer is new.
    owned.rebuild(&[good, good, good]).unwrap();
    assert_eq!(owned.pairs(), [(0, 1), (0, 2), (1, 2)]);
    owned.rebuild(&[good]).unwrap();
    assert!(owned.pairs().is_empty());
}

#[test]
fn buffers_of_the_wrong_size_or_other_boxes_are_refused_untouched() {
    let boxes = slicemask_std::synthetic::uniform_boxes::<3>(200, 0.05, 11);
    let plan = ColumnPlan::new(&boxes).unwrap();
    let (nf, nw) = (plan.floats_len(), plan.words_len());
    let mut floats = vec![7.0f32; nf + 1];
    let mut words = vec![7u32; nw];
    assert_eq!(
        plan.fill(&boxes, &mut floats, &mut words).err(),
        Some(Error::BufferSize {
            expected: nf,
            got: nf + 1
        })
    );
    let mut floats = vec![7.0f32; nf];
    assert_eq!(
        plan.fill(&boxes, &mut floats, &mut words[..nw - 1]).err(),
        Some(Error::BufferSize {
            expected: nw,
            got: nw - 1
        })
    );
    // Fewer boxes than the plan was made for.
    assert!(matches!(
        plan.fill(&boxes[1..], &mut floats, &mut words),
        Err(Error::BufferSize { .. })
    ));
    // As many boxes, but larger: more entries than planned.
    let wider: Vec<_> = boxes
        .iter()
        .map(|b| Aabb::new(b.lo, b.hi.map(|x| x + 0.5)))
        .collect();
    assert!(matches!(
        plan.fill(&wider, &mut floats, &mut words),
        Err(Error::BufferSize { .. })
    ));
    // A bad box.
    let mut bad = boxes.clone();
    bad[5].lo[2] = f32::NAN;
    assert_eq!(
        plan.fill(&bad, &mut floats, &mut words).err(),
        Some(Error::NonFinite { axis: 2 })
    );
    assert!(floats.iter().all(|&x| x == 7.0) && words.iter().all(|&w| w == 7));
    assert!(plan.sweep(&floats[1..], &words).is_err());
    // The right ones fill.
    let sweep = plan.fill(&boxes, &mut floats, &mut words).unwrap();
    let mut n = 0;
    let _ = sweep.for_each_pair(|_, _| {
        n += 1;
        ControlFlow::<()>::Continue(())
    });
    assert_eq!(n, brute(&boxes).len());
}

#[test]
fn a_break_stops_the_sweep() {
    let boxes = vec![Aabb::new([0.0; 3], [1.0; 3]); 20];
    let plan = ColumnPlan::new(&boxes).unwrap();
    let mut floats = vec![0.0f32; plan.floats_len()];
    let mut words = vec![0u32; plan.words_len()];
    let sweep = plan.fill(&boxes, &mut floats, &mut words).unwrap();
    let mut seen = 0;
    let flow = sweep.for_each_pair(|a, b| {
        seen += 1;
        if seen == 7 {
            ControlFlow::Break((a, b))
        } else {
            ControlFlow::Continue(())
        }
    });
    assert!(flow.is_break());
    assert_eq!(seen, 7);
}
