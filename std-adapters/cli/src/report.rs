//! The main job: build a scene in BM, SS, RM and the brute-force oracle, ask every question
//! of all four, check the answers agree, and report memory beside the paper's formulas.

use std::fmt;
use std::ops::ControlFlow;

use slicemask::{Aabb, Error, Grid, MemoryReport, ObjectId, SpatialIndex};

use slicemask_std::baseline::{BruteForce, ResidencyMasks, SortedAnswers, UniformGrid};
use slicemask_std::synthetic::{uniform_boxes, unit_domain, SplitMix64};
use slicemask_std::GrowableMasks;

/// What the main job builds: `objects` boxes of edge about `size` in the unit cube of
/// `dims` dimensions, on `slices` slices per axis, from `seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobConfig {
    /// `p`.
    pub objects: usize,
    /// `k`: 2 or 3.
    pub dims: usize,
    /// `M`, slices per axis.
    pub slices: usize,
    /// Mean box edge, as a fraction of the domain.
    pub size: f32,
    /// Scene seed.
    pub seed: u64,
    /// Random box queries to run.
    pub box_queries: usize,
}

impl Default for JobConfig {
    fn default() -> Self {
        Self {
            objects: 4000,
            dims: 3,
            slices: 16,
            size: 0.04,
            seed: 2012,
            box_queries: 1000,
        }
    }
}

/// One line of the check table.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// The question.
    pub question: String,
    /// How many times it was asked.
    pub count: usize,
    /// Answers found in all (candidates, pairs...).
    pub answers: u64,
    /// Whether BM = SS = RM = brute force on every one.
    pub passed: bool,
}

/// Everything the main job measured.
#[derive(Clone, Debug)]
pub struct JobReport {
    /// The configuration run.
    pub config: JobConfig,
    /// The kernel BM used.
    pub kernel: &'static str,
    /// Memory, by measurement and by formula.
    pub memory: MemoryReport,
    /// SS bytes measured: (id entries, per-cell headers, total with per-object ranges).
    pub ss_measured: (usize, usize, usize),
    /// RM row bytes measured, and the total with the live flags.
    pub rm_measured: (usize, usize),
    /// The configuration the chooser picks for the job's boxes (`GrowableMasks::auto`).
    pub chosen: String,
    /// The checks, in order.
    pub checks: Vec<Check>,
}

impl JobReport {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
}

/// Runs the main job. Fails, saying why, on a configuration the grid refuses.
pub fn run(config: JobConfig) -> Result<JobReport, String> {
    let result = match config.dims {
        2 => run_dims::<2>(config),
        3 => run_dims::<3>(config),
        k => return Err(format!("k = {k}: the main job runs k = 2 or k = 3")),
    };
    result.map_err(|e| e.to_string())
}

fn run_dims<const D: usize>(config: JobConfig) -> Result<JobReport, Error> {
    let grid = Grid::<D>::uniform(unit_domain(), config.slices)?;
    let boxes = uniform_boxes::<D>(config.objects, config.size, config.seed);
    let mut bm = GrowableMasks::with_capacity(grid, config.objects)?;
    let mut ss = UniformGrid::new(grid)?;
    let mut rm = ResidencyMasks::new(grid)?;
    let mut oracle = BruteForce::new(grid);
    bm.build(&boxes)?;
    ss.build(&boxes)?;
    rm.build(&boxes)?;
    oracle.build(&boxes)?;

    let mut checks = Vec::new();
    checks.push(Check {
        question: "validate() after build".into(),
        count: 1,
        answers: bm.len() as u64,
        passed: bm.validate().is_ok(),
    });
    let indexes: [&dyn SpatialIndex<D>; 3] = [&*bm, &ss, &rm];
    checks.push(check_cells(&indexes, &oracle, &bm));
    checks.push(check_boxes(&indexes, &oracle, &bm, &boxes, config));
    // The same box queries on the index the chooser configures for these boxes.
    let workload = slicemask::config::Workload {
        cells: 1.0,
        pairs: 1.0 / config.objects.max(1) as f32,
        moves: 0.1,
        ..slicemask::config::Workload::BOXES
    };
    let (auto, chosen) = GrowableMasks::auto_with(&boxes, &workload)?;
    checks.push(check_exact(&auto, &boxes, config));
    checks.push(check_cells_of(&indexes, &oracle));
    checks.push(check_pairs(&indexes, &oracle));

    // Move a tenth of the objects, then ask again.
    let memory = bm.memory_report();
    let ss_parts = ss.memory_parts();
    let ss_measured = (ss_parts.0, ss_parts.1, ss.memory_bytes());
    let rm_measured = (rm.row_bytes(), rm.memory_bytes());
    let mut rng = SplitMix64::new(config.seed ^ 0x6d6f7665);
    let moved = uniform_boxes::<D>(config.objects / 10, config.size, config.seed ^ 0x6e6577);
    let mut ok = true;
    for b in &moved {
        let id = rng.below(config.objects.max(1) as u64) as ObjectId;
        let results = [
            bm.move_to(id, b),
            ss.move_to(id, b),
            rm.move_to(id, b),
            oracle.move_to(id, b),
        ];
        ok &= results.iter().all(|r| *r == results[0]);
    }
    ok &= bm.validate().is_ok();
    let indexes: [&dyn SpatialIndex<D>; 3] = [&*bm, &ss, &rm];
    let mut after = check_cells(&indexes, &oracle, &bm);
    after.question = format!("cell, after moving {} objects", moved.len());
    after.passed &= ok;
    checks.push(after);

    Ok(JobReport {
        config,
        kernel: slicemask::Kernel::name(bm.kernel()),
        memory,
        ss_measured,
        rm_measured,
        chosen: chosen.to_string(),
        checks,
    })
}

fn check_cells<const D: usize>(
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
        passed &= indexes.iter().all(|ix| ix.cell_sorted(cell) == want);
        let n = want.as_ref().map_or(0, Vec::len);
        passed &= bm.count_in_cell(cell) == Ok(n) && bm.any_in_cell(cell) == Ok(n > 0);
        passed &= bm.cell_candidates(cell).map(|c| c.collect::<Vec<_>>()).ok() == want.clone().ok();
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

fn check_boxes<const D: usize>(
    indexes: &[&dyn SpatialIndex<D>],
    oracle: &BruteForce<D>,
    bm: &GrowableMasks<D>,
    boxes: &[Aabb<D>],
    config: JobConfig,
) -> Check {
    let queries = uniform_boxes::<D>(
        config.box_queries,
        2.0 * config.size,
        config.seed ^ 0x626f78,
    );
    let (mut answers, mut passed) = (0, true);
    for q in &queries {
        let want = oracle.box_sorted(q);
        passed &= indexes.iter().all(|ix| ix.box_sorted(q) == want);
        let n = want.as_ref().map_or(0, Vec::len);
        passed &= bm.count_in_box(q) == Ok(n) && bm.any_in_box(q) == Ok(n > 0);
        // The exact filter keeps exactly the boxes that really overlap.
        let mut exact = Vec::new();
        let _ = bm.for_each_overlapping(q, boxes, |id| {
            exact.push(id);
            ControlFlow::Continue(())
        });
        let truth: Vec<ObjectId> = (0..boxes.len() as ObjectId)
            .filter(|&i| boxes[i as usize].intersects(q))
            .collect();
        passed &= exact == truth;
        answers += n as u64;
    }
    Check {
        question: "box, random, 2x object size (+ exact filter)".into(),
        count: queries.len(),
        answers,
        passed,
    }
}

/// Box queries on `bm` (another grid than the job's): the exact answers must be the
/// boxes that really overlap.
fn check_exact<const D: usize>(
    bm: &GrowableMasks<D>,
    boxes: &[Aabb<D>],
    config: JobConfig,
) -> Check {
    let queries = uniform_boxes::<D>(
        config.box_queries,
        2.0 * config.size,
        config.seed ^ 0x626f78,
    );
    let (mut answers, mut passed) = (0, bm.validate().is_ok());
    for q in &queries {
        let mut exact = Vec::new();
        let _ = bm.for_each_overlapping(q, boxes, |id| {
            exact.push(id);
            ControlFlow::Continue(())
        });
        exact.sort_unstable();
        let truth: Vec<ObjectId> = (0..boxes.len() as ObjectId)
            .filter(|&i| boxes[i as usize].intersects(q))
            .collect();
        passed &= exact == truth;
        answers += truth.len() as u64;
    }
    Check {
        question: "box, random, on the chosen configuration (exact)".into(),
        count: queries.len(),
        answers,
        passed,
    }
}

fn check_cells_of<const D: usize>(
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

fn check_pairs<const D: usize>(indexes: &[&dyn SpatialIndex<D>], oracle: &BruteForce<D>) -> Check {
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

impl fmt::Display for JobReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.config;
        let m = &self.memory;
        writeln!(
            f,
            "slicemask main job: p = {} boxes, k = {}, M = {} per axis ({} cells), size {}, seed {}",
            c.objects, c.dims, c.slices, m.cells, c.size, c.seed
        )?;
        writeln!(f, "kernel: {}", self.kernel)?;
        writeln!(
            f,
            "chosen configuration for these boxes (`GrowableMasks::auto`): {}",
            self.chosen
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "| memory | measured bytes | paper formula | formula bytes |"
        )?;
        writeln!(f, "|---|---:|---|---:|")?;
        let w = m.bm_live_bytes / 8;
        writeln!(
            f,
            "| BM slice masks (k·M·W·8 = {}·{}·{}·8) | {} | k·M·p/8 | {:.0} |",
            m.dims,
            m.slices / m.dims.max(1),
            w,
            m.bm_mask_bytes,
            m.bm_formula
        )?;
        writeln!(
            f,
            "| BM live mask (bookkeeping) | {} | | |",
            m.bm_live_bytes
        )?;
        writeln!(
            f,
            "| SS id lists + cell headers | {} + {} = {} | 4·M^k·(pq+2) | {:.0} |",
            self.ss_measured.0,
            self.ss_measured.1,
            self.ss_measured.0 + self.ss_measured.1,
            m.ss_formula
        )?;
        writeln!(
            f,
            "| SS total (with per-object ranges) | {} | | |",
            self.ss_measured.2
        )?;
        writeln!(
            f,
            "| RM rows | {} | p·M^k/8 | {:.0} |",
            self.rm_measured.0, m.rm_formula
        )?;
        writeln!(
            f,
            "| RM total (with live flags) | {} | | |",
            self.rm_measured.1
        )?;
        writeln!(f)?;
        let (bm, ss, rm) = (
            m.bm_mask_bytes as f64,
            (self.ss_measured.0 + self.ss_measured.1) as f64,
            self.rm_measured.0 as f64,
        );
        writeln!(f, "| ratio | measured | formula |")?;
        writeln!(f, "|---|---:|---:|")?;
        writeln!(f, "| ν1 = SS/RM | {:.3} | {:.3} |", ss / rm, m.nu1())?;
        writeln!(f, "| ν2 = SS/BM | {:.2} | {:.2} |", ss / bm, m.nu2())?;
        writeln!(f, "| ν3 = RM/BM | {:.2} | {:.2} |", rm / bm, m.nu3())?;
        writeln!(f)?;
        writeln!(
            f,
            "average candidates per cell (p·q): {:.3}",
            m.objects_per_cell
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "| question | asked | answers | BM = SS = RM = brute force |"
        )?;
        writeln!(f, "|---|---:|---:|---|")?;
        for check in &self.checks {
            let verdict = if check.passed { "pass" } else { "FAIL" };
            writeln!(
                f,
                "| {} | {} | {} | {verdict} |",
                check.question, check.count, check.answers
            )?;
        }
        writeln!(f)?;
        let verdict = if self.passed() {
            "all checks passed"
        } else {
            "SOME CHECKS FAILED"
        };
        write!(f, "{verdict}")
    }
}
