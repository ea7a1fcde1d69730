//! Every public operation of the core, each answer checked against brute force over a
//! model of the scene: what the `full` and `full_owned` binaries run over their storages.

use core::cell::RefCell;
use core::ops::ControlFlow;

use critical_section::Mutex;

use slicemask::column_sweep::ColumnPlan;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{Hit, Ray};
use slicemask::storage::ArrayStorage;
use slicemask::{Aabb, BinaryMasks, Grid, Layout, Options, Storage, StorageMut};

use crate::{
    Console, LatticeBox, Rng, SLICES, brute_box, brute_cells, brute_pairs, cell_number, cells,
    coord, mix,
};

/// Object slots (4 words per mask).
pub const CAPACITY: usize = 256;
pub const WORDS: usize = CAPACITY / 64;
/// Objects built at first; the rest of the capacity is for inserts.
const BUILT: usize = 200;
const QUERIES: u32 = 24;
const RAYS: u32 = 24;

/// What the index should hold: object `i`'s box, if it is live.
pub type Model = [Option<LatticeBox>; CAPACITY];

/// Room for both layouts, summaries and the id map.
pub type Owned = ArrayStorage<3, { 2 * SLICES }, WORDS, 1, WORDS>;

/// [`exercise`] over `storage` in both layouts, with and without summaries and curve
/// ids: eight rounds.
// `#[inline]`: compiled only where a binary calls it, not also in this library's own
// code, whose copies of the core's functions (the index over `Owned`) are optimised
// apart from the binaries' and were linked into `minimal` too (+816 B there).
#[inline]
pub fn every_option(out: &mut Console, grid: Grid<3>, storage: &mut Owned) {
    let mut round = 0u32;
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        for summaries in [false, true] {
            for curve_ids in [false, true] {
                let options = Options::PLAIN
                    .with_layout(layout)
                    .with_summaries(summaries)
                    .with_curve_ids(curve_ids);
                out.info("round", u64::from(round));
                let Ok(index) = BinaryMasks::with_options(grid, &mut *storage, options) else {
                    out.fail("with_options")
                };
                exercise(out, index, 7 + round);
                round += 1;
            }
        }
    }
}

/// The column sweep's buffers, for up to 4 entries per box (the plan's budget) of
/// `BUILT` boxes.
const SWEEP_FLOATS: usize = 6 * (4 * BUILT + 8);
const SWEEP_WORDS: usize = 4 * BUILT + 8 + BUILT + 1;
static SWEEP: Mutex<RefCell<([f32; SWEEP_FLOATS], [u32; SWEEP_WORDS])>> =
    Mutex::new(RefCell::new(([0.0; SWEEP_FLOATS], [0; SWEEP_WORDS])));

/// The column sweep's pairs of `boxes` (every one live in `model`) against brute force.
fn check_column_sweep(out: &mut Console, model: &Model, boxes: &[Aabb<3>]) {
    let Ok(plan) = ColumnPlan::new(boxes) else {
        out.fail("column plan")
    };
    let brute = brute_pairs(model);
    critical_section::with(|cs| {
        let Ok(mut buffers) = SWEEP.borrow(cs).try_borrow_mut() else {
            out.fail("column buffers")
        };
        let (floats, words) = &mut *buffers;
        let (Some(floats), Some(words)) = (
            floats.get_mut(..plan.floats_len()),
            words.get_mut(..plan.words_len()),
        ) else {
            out.fail("column buffers too small")
        };
        let Ok(sweep) = plan.fill(boxes, floats, words) else {
            out.fail("column fill")
        };
        let mut pairs = (0u64, 0u64);
        let _ = sweep.for_each_pair(|a, b| {
            pairs.0 += 1;
            pairs.1 = pairs.1.wrapping_add(mix(a, b));
            ControlFlow::<()>::Continue(())
        });
        out.check("column_pairs", pairs.0, brute.2);
        out.check("column_pairs_ids", pairs.1, brute.3);
    });
}

/// Builds, checks, updates, checks, reorders, checks, reopens, clears.
pub fn exercise<S: StorageMut>(out: &mut Console, mut index: BinaryMasks<3, S>, seed: u32) {
    let mut rng = Rng::new(seed);
    let mut model: Model = [None; CAPACITY];
    let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); CAPACITY];
    for (m, b) in model.iter_mut().zip(boxes.iter_mut()).take(BUILT) {
        let l = rng.lattice_box(14);
        *m = Some(l);
        *b = l.aabb();
    }
    if index.build(&boxes[..BUILT]).is_err() {
        out.fail("build");
    }
    check_all(out, &index, &model, &boxes, WORDS, &mut rng);
    check_column_sweep(out, &model, &boxes[..BUILT]);

    // Updates, mirrored in the model.
    let mut refused = 0;
    for id in (0..BUILT as u32).step_by(7) {
        if index.remove(id).is_err() {
            out.fail("remove");
        }
        if let Some(m) = model.get_mut(id as usize) {
            *m = None;
        }
        // Removing it again is refused.
        refused += u64::from(index.remove(id).is_err());
    }
    for id in (3..BUILT as u32).step_by(11) {
        let l = rng.lattice_box(20);
        if model.get(id as usize).is_some_and(|m| m.is_some()) {
            if index.move_to(id, &l.aabb()).is_err() {
                out.fail("move");
            }
            if let (Some(m), Some(b)) = (model.get_mut(id as usize), boxes.get_mut(id as usize)) {
                *m = Some(l);
                *b = l.aabb();
            }
        }
    }
    for _ in 0..40 {
        let l = rng.lattice_box(10);
        let lowest_free = model.iter().position(|m| m.is_none());
        match index.insert(&l.aabb()) {
            Ok(id) => {
                // The lowest free id, with or without curve ids.
                if lowest_free != Some(id as usize) {
                    out.fail("insert id");
                }
                if let (Some(m), Some(b)) = (model.get_mut(id as usize), boxes.get_mut(id as usize))
                {
                    *m = Some(l);
                    *b = l.aabb();
                }
            }
            Err(_) => out.fail("insert"),
        }
    }
    // Bad input is refused and changes nothing.
    let len = index.len();
    refused += u64::from(index.insert(&Aabb::new([f32::NAN; 3], [1.0; 3])).is_err());
    refused += u64::from(index.insert(&Aabb::new([0.6; 3], [0.4; 3])).is_err());
    refused += u64::from(
        index
            .insert(&Aabb::new([0.2; 3], [0.4, f32::INFINITY, 0.4]))
            .is_err(),
    );
    refused += u64::from(index.move_to(CAPACITY as u32 + 5, &boxes[0]).is_err());
    refused += u64::from(index.cells_of(CAPACITY as u32 + 5).is_err());
    refused += u64::from(index.cell([SLICES as u32, 0, 0]).is_err());
    refused += u64::from(
        index
            .cell([0, 0, 0])
            .is_ok_and(|c| c.write_mask(&mut [0u64; 1]).is_err()),
    );
    let refused_expected = BUILT.div_ceil(7) as u64 + 7;
    out.check("refused", refused, refused_expected);
    out.check("len_unchanged", index.len() as u64, len as u64);
    check_all(out, &index, &model, &boxes, WORDS, &mut rng);

    if index.reorder(&boxes).is_err() {
        out.fail("reorder");
    }
    check_all(out, &index, &model, &boxes, WORDS, &mut rng);

    // Give the words back and reopen them.
    let (grid, options) = (*index.grid(), index.options());
    let Ok(index) = BinaryMasks::open(grid, index.into_storage(), options) else {
        out.fail("open")
    };
    check_all(out, &index, &model, &boxes, WORDS, &mut rng);
    check_rays(out, &index, &model, &boxes, &mut rng);

    let mut index = index;
    index.clear();
    let none: Model = [None; CAPACITY];
    check_all(out, &index, &none, &boxes, WORDS, &mut rng);
}

fn live(model: &Model) -> u64 {
    model.iter().filter(|m| m.is_some()).count() as u64
}

/// Every query form against brute force.
pub fn check_all<S: Storage>(
    out: &mut Console,
    index: &BinaryMasks<3, S>,
    model: &Model,
    boxes: &[Aabb<3>; CAPACITY],
    words: usize,
    rng: &mut Rng,
) {
    out.check("len", index.len() as u64, live(model));
    out.check(
        "words_per_mask",
        index.words_per_mask() as u64,
        words as u64,
    );
    out.check("validate", u64::from(index.validate().is_ok()), 1);
    let ids_listed = index
        .ids()
        .filter(|&id| model.get(id as usize).is_some_and(|m| m.is_some()));
    out.check("ids", ids_listed.count() as u64, live(model));

    // Cells: every form of the query.
    let (mut visited, mut iterated, mut counted, mut masked, mut nonempty) =
        ((0u64, 0u64), (0u64, 0u64), 0u64, 0u64, 0u64);
    let mut mask = [0u64; WORDS];
    let Some(mask) = mask.get_mut(..words) else {
        out.fail("mask room")
    };
    for cell in cells() {
        let n = cell_number(cell);
        let Ok(found) = index.cell(cell) else {
            out.fail("cell")
        };
        let _ = found.for_each(|id| {
            visited.0 += 1;
            visited.1 = visited.1.wrapping_add(mix(n, id));
            ControlFlow::<()>::Continue(())
        });
        found.iter().for_each(|id| {
            iterated.0 += 1;
            iterated.1 = iterated.1.wrapping_add(mix(n, id));
        });
        counted += found.count() as u64;
        nonempty += u64::from(found.any());
        if found.write_mask(mask).is_err() {
            out.fail("cell mask");
        }
        masked += mask.iter().map(|w| u64::from(w.count_ones())).sum::<u64>();
    }
    let brute = brute_cells(model);
    let brute_nonempty = cells()
        .filter(|&c| model.iter().any(|m| m.is_some_and(|b| b.covers_cell(c))))
        .count() as u64;
    out.check("cell_visit", visited.0, brute.0);
    out.check("cell_visit_ids", visited.1, brute.1);
    out.check("cell_iter_ids", iterated.1, brute.1);
    out.check("cell_count", counted, brute.0);
    out.check("cell_mask", masked, brute.0);
    out.check("cell_any", nonempty, brute_nonempty);

    // Boxes: slice granularity and exact.
    let (mut got, mut want) = ([0u64; 5], [0u64; 4]);
    for n in 0..QUERIES {
        let q = rng.lattice_box(48);
        let qb = q.aabb();
        let [slices, exact] = brute_box(model, &q, n);
        want[0] += slices.0;
        want[1] = want[1].wrapping_add(slices.1);
        want[2] += exact.0;
        want[3] = want[3].wrapping_add(exact.1);
        let Ok(found) = index.overlapping(&qb) else {
            out.fail("box")
        };
        let _ = found.for_each(|id| {
            got[0] += 1;
            got[1] = got[1].wrapping_add(mix(n, id));
            ControlFlow::<()>::Continue(())
        });
        let Ok(exactly) = index.overlapping(&qb).map(|c| c.exact(&boxes[..])) else {
            out.fail("exact")
        };
        let _ = exactly.for_each(|id| {
            got[2] += 1;
            got[3] = got[3].wrapping_add(mix(n, id));
            ControlFlow::<()>::Continue(())
        });
        let mut box_mask = [0u64; WORDS];
        let box_mask = box_mask.get_mut(..words).unwrap_or_default();
        let mut exact_mask = [0u64; WORDS];
        let exact_mask = exact_mask.get_mut(..words).unwrap_or_default();
        if found.write_mask(box_mask).is_err() || exactly.write_mask(exact_mask).is_err() {
            out.fail("box mask");
        }
        let bits = |m: &[u64]| m.iter().map(|w| u64::from(w.count_ones())).sum::<u64>();
        let c = found.count() as u64;
        if c != slices.0 || found.any() != (slices.0 > 0) || bits(box_mask) != slices.0 {
            got[4] += 1;
        }
        let e = exactly.count() as u64;
        if e != exact.0 || exactly.any() != (exact.0 > 0) || bits(exact_mask) != exact.0 {
            got[4] += 1;
        }
    }
    out.check("box_visit", got[0], want[0]);
    out.check("box_visit_ids", got[1], want[1]);
    out.check("box_exact", got[2], want[2]);
    out.check("box_exact_ids", got[3], want[3]);
    out.check("box_count_any_mask_wrong", got[4], 0);

    // Pairs.
    let brute = brute_pairs(model);
    let mut pairs = (0u64, 0u64);
    let _ = index.pairs().for_each(|a, b| {
        pairs.0 += 1;
        pairs.1 = pairs.1.wrapping_add(mix(a, b));
        ControlFlow::<()>::Continue(())
    });
    out.check("pairs", pairs.0, brute.0);
    out.check("pairs_ids", pairs.1, brute.1);
    out.check("pair_count", index.pairs().count() as u64, brute.0);
    let mut exact_pairs = (0u64, 0u64);
    let _ = index.pairs().exact(&boxes[..]).for_each(|a, b| {
        exact_pairs.0 += 1;
        exact_pairs.1 = exact_pairs.1.wrapping_add(mix(a, b));
        ControlFlow::<()>::Continue(())
    });
    out.check("pairs_exact", exact_pairs.0, brute.2);
    out.check("pairs_exact_ids", exact_pairs.1, brute.3);

    // Cells of every object.
    let mut right = 0u64;
    for (id, m) in model.iter().enumerate() {
        let Some(b) = m else { continue };
        if let Ok(range) = index.cells_of(id as u32) {
            let same = (0..3).all(|a| {
                let (lo, hi) = b.slices(a);
                range.lo.get(a) == Some(&u32::from(lo)) && range.hi.get(a) == Some(&u32::from(hi))
            });
            right += u64::from(same);
        }
    }
    out.check("cells_of", right, live(model));

    // The memory report, against the layout's formula.
    let report = index.memory_report();
    let per_axis = if index.options().layout == Layout::PrefixSuffix {
        2
    } else {
        1
    };
    let masks = 3 * SLICES * per_axis;
    out.check(
        "report_masks",
        report.bm_mask_bytes as u64,
        (masks * words * 8) as u64,
    );
    out.check("report_objects", report.objects as u64, live(model));
}

/// Closest, any and every hit of seeded rays, against a loop over all boxes.
pub fn check_rays<S: Storage>(
    out: &mut Console,
    index: &BinaryMasks<3, S>,
    model: &Model,
    boxes: &[Aabb<3>; CAPACITY],
    rng: &mut Rng,
) {
    let mut summary = [0u64; 1024];
    let needed = RayMasks::words_needed(index);
    let Some(summary) = summary.get_mut(..needed) else {
        out.fail("ray summary room")
    };
    let Ok(rays) = RayMasks::new(index, summary) else {
        out.fail("ray masks")
    };
    let mut scratch = [0u64; 64];
    let Some(scratch) = scratch.get_mut(..rays.scratch_words()) else {
        out.fail("ray scratch room")
    };
    let Ok(mut scratch) = RayScratch::new(scratch, &rays) else {
        out.fail("ray scratch")
    };
    let test = |id: u32, ray: &Ray<3>| {
        let b = boxes.get(id as usize)?;
        ray.clip(b).map(|(t0, _)| t0)
    };
    let (mut same_closest, mut same_any, mut hits, mut brute_hits) = (0u64, 0u64, 0u64, 0u64);
    let mut cast = 0u64;
    for _ in 0..RAYS {
        // From a point often outside the domain towards the centre of some object.
        let from = [0; 3].map(|_: u8| coord(rng.below(128) as u8) * 1.6 - 0.3);
        let target = rng.below(CAPACITY as u32) as usize;
        let Some(to) = model
            .iter()
            .cycle()
            .skip(target)
            .take(CAPACITY)
            .flatten()
            .next()
        else {
            break;
        };
        let to = to.aabb().center();
        let dir = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let Ok(ray) = Ray::new(from, dir) else {
            continue;
        };
        cast += 1;
        let mut brute: Option<Hit> = None;
        let mut brute_count = 0;
        for (id, m) in model.iter().enumerate() {
            if m.is_none() {
                continue;
            }
            if let Some(t) = test(id as u32, &ray) {
                Hit { id: id as u32, t }.keep_closer(&mut brute);
                brute_count += 1;
            }
        }
        let closest = rays.closest_hit(&ray, &mut scratch, test);
        let any = rays.any_hit(&ray, &mut scratch, test);
        let every = rays.for_each_hit(&ray, &mut scratch, test, |_| {
            hits += 1;
            ControlFlow::Continue(())
        });
        match (closest, any, every) {
            (Ok(c), Ok(a), Ok(_)) => {
                same_closest += u64::from(c == brute);
                same_any += u64::from(a.is_some() == brute.is_some());
            }
            _ => out.fail("ray"),
        }
        brute_hits += brute_count;
    }
    out.info("rays", cast);
    out.check("ray_closest", same_closest, cast);
    out.check("ray_any", same_any, cast);
    out.check("ray_hits", hits, brute_hits);
}
