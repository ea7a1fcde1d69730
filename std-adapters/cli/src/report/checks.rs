//! The questions of the main job, each asked of BM, SS, RM and the brute-force oracle.

use slicemask::{Aabb, Error, ObjectId};
use slicemask_std::baseline::{BruteForce, SortedAnswers};
use slicemask_std::{GrowableMasks, SpatialIndex};

use slicemask_std::synthetic::try_uniform_boxes;

use super::{Check, JobConfig};

/// Folds into `passed` whether every index's answer in `others` and BM's `(count, any)`
/// agree with the oracle's `want`; returns the number of answers.
fn agree(
    want: &Result<Vec<ObjectId>, Error>,
    mut others: impl Iterator<Item = Result<Vec<ObjectId>, Error>>,
    count_any: Result<(usize, bool), Error>,
    passed: &mut bool,
) -> usize {
    let n = want.as_ref().map_or(0, Vec::len);
    *passed &= others.all(|got| got == *want);
    *passed &= match want {
        Ok(_) => count_any == Ok((n, n > 0)),
        Err(e) => count_any == Err(*e),
    };
    n
}

pub(super) fn check_cells<const D: usize>(
    indexes: &[&dyn SpatialIndex<D>],
    oracle: &BruteForce<D>,
    bm: &GrowableMasks<D>,
) -> Check {
    let grid = *oracle.grid();
    let whole = slicemask::CellRange {
        lo: [0; D],
        hi: grid.slices().map(|m| m - 1),
    };
    let (mut count, mut answers, mut passed) = (0, 0, true);
    for cell in whole.cells() {
        let want = oracle.cell_sorted(cell);
        let others = indexes.iter().map(|ix| ix.cell_sorted(cell));
        let candidates = bm.cell(cell);
        let ids = candidates.as_ref().map(|c| c.iter().collect::<Vec<_>>());
        let count_any = candidates.as_ref().map(|c| (c.count(), c.any()));
        let n = agree(&want, others, count_any.map_err(|e| *e), &mut passed);
        passed &= ids.ok() == want.ok();
        answers += n as u64;
        count += 1;
    }
    Check {
        question: format!("cell (Q2), every one of {} cells", grid.cell_count()),
        count,
        answers,
        passed,
    }
}

pub(super) fn check_boxes<const D: usize>(
    indexes: &[&dyn SpatialIndex<D>],
    oracle: &BruteForce<D>,
    bm: &GrowableMasks<D>,
    boxes: &[Aabb<D>],
    config: JobConfig,
) -> Result<Check, Error> {
    let queries = try_uniform_boxes::<D>(
        config.box_queries,
        2.0 * config.size,
        config.seed ^ 0x626f78,
    )?;
    let (mut answers, mut passed) = (0, true);
    for q in &queries {
        let want = oracle.box_sorted(q);
        let others = indexes.iter().map(|ix| ix.box_sorted(q));
        let candidates = bm.overlapping(q);
        let count_any = candidates
            .as_ref()
            .map(|c| (c.count(), c.any()))
            .map_err(|e| *e);
        let n = agree(&want, others, count_any, &mut passed);
        // The exact filter keeps exactly the boxes that really overlap.
        let exact: Vec<ObjectId> =
            candidates.map_or_else(|_| Vec::new(), |c| c.exact(boxes).iter().collect());
        let truth: Vec<ObjectId> = (0..boxes.len() as ObjectId)
            .filter(|&i| boxes[i as usize].intersects(q))
            .collect();
        passed &= exact == truth;
        answers += n as u64;
    }
    Ok(Check {
        question: "box, random, 2x object size (+ exact filter)".into(),
        count: queries.len(),
        answers,
        passed,
    })
}

/// Box queries on `bm` (another grid than the job's): the exact answers must be the
/// boxes that really overlap.
pub(super) fn check_exact<const D: usize>(
    bm: &GrowableMasks<D>,
    boxes: &[Aabb<D>],
    config: JobConfig,
) -> Result<Check, Error> {
    let queries = try_uniform_boxes::<D>(
        config.box_queries,
        2.0 * config.size,
        config.seed ^ 0x626f78,
    )?;
    let (mut answers, mut passed) = (0, bm.validate().is_ok());
    for q in &queries {
        let mut exact: Vec<ObjectId> = bm
            .overlapping(q)
            .map_or_else(|_| Vec::new(), |c| c.exact(boxes).iter().collect());
        exact.sort_unstable();
        let truth: Vec<ObjectId> = (0..boxes.len() as ObjectId)
            .filter(|&i| boxes[i as usize].intersects(q))
            .collect();
        passed &= exact == truth;
        answers += truth.len() as u64;
    }
    Ok(Check {
        question: "box, random, on the chosen configuration (exact)".into(),
        count: queries.len(),
        answers,
        passed,
    })
}

pub(super) fn check_cells_of<const D: usize>(
    indexes: &[&dyn SpatialIndex<D>],
    oracle: &BruteForce<D>,
) -> Check {
    let (mut answers, mut passed) = (0, true);
    for id in 0..oracle.len() as ObjectId {
        let want = oracle.cells_of(id);
        passed &= indexes.iter().all(|ix| ix.cells_of(id) == want);
        answers += want.map_or(0, |r| r.cell_count());
    }
    Check {
        question: "cells of one object (Q1), every object".into(),
        count: oracle.len(),
        answers,
        passed,
    }
}

pub(super) fn check_pairs<const D: usize>(
    indexes: &[&dyn SpatialIndex<D>],
    oracle: &BruteForce<D>,
) -> Check {
    let want = oracle.pairs_sorted();
    let passed =
        want.windows(2).all(|w| w[0] != w[1]) && indexes.iter().all(|ix| ix.pairs_sorted() == want);
    Check {
        question: "self candidate pairs (broad phase)".into(),
        count: 1,
        answers: want.len() as u64,
        passed,
    }
}
