//! The main job: build a scene in BM, SS, RM and the brute-force oracle, ask every question
//! of all four, check the answers agree, and report memory beside the paper's formulas.

use std::fmt;

mod checks;
mod table;

use slicemask::config::{choose_among, SceneSummary, Workload};
use slicemask::{Aabb, Error, Grid, MemoryReport, ObjectId, Options};
use slicemask_std::baseline::{BruteForce, ResidencyMasks, UniformGrid};
use slicemask_std::synthetic::{try_uniform_boxes, uniform_boxes, unit_domain, SplitMix64};
use slicemask_std::{GrowableMasks, SpatialIndex};

/// What the main job builds: `objects` boxes of edge about `size` in the unit cube of
/// `dims` dimensions, on `slices` slices per axis (by default the configuration chooser's
/// for the plain layout), from `seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobConfig {
    /// `p`.
    pub objects: usize,
    /// `k`: 2 or 3.
    pub dims: usize,
    /// `M`, slices on every axis; `None`: the slices the configuration chooser picks for
    /// the job's boxes and questions with the paper's plain layout ([`job_slices`]).
    pub slices: Option<usize>,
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
            slices: None,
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
    /// Slices per axis of the grid BM, SS, RM and the oracle share.
    pub slices: Vec<usize>,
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

/// Why the main job could not run.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum JobError {
    /// The main job runs in 2 or 3 dimensions only.
    Dimension {
        /// The `k` asked for.
        dims: usize,
    },
    /// An index refused the configuration (the grid, a capacity, a box).
    Index(Error),
}

impl fmt::Display for JobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JobError::Dimension { dims } => {
                write!(f, "k = {dims}: the main job runs k = 2 or k = 3")
            }
            JobError::Index(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for JobError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            JobError::Index(e) => Some(e),
            JobError::Dimension { .. } => None,
        }
    }
}

/// Runs the main job. Fails, saying why, on a configuration the grid refuses.
pub fn run(config: JobConfig) -> Result<JobReport, JobError> {
    let result = match config.dims {
        2 => run_dims::<2>(config),
        3 => run_dims::<3>(config),
        dims => return Err(JobError::Dimension { dims }),
    };
    result.map_err(JobError::Index)
}

/// The questions the main job asks, as the chooser's workload: cells and box queries, a
/// pair pass, a tenth of the objects moved.
fn job_workload(objects: usize) -> Workload {
    Workload {
        cells: 1.0,
        pairs: 1.0 / objects.max(1) as f32,
        moves: 0.1,
        ..Workload::BOXES
    }
}

/// Most bytes of RM rows (`p·M^k/8`) the main job's default grid may ask for: RM is the
/// memory-hungry baseline, and it is built beside the others.
pub const RM_BUDGET_BYTES: u64 = 64 << 20;

/// The slices per axis the main job uses when `-m` is not given: the chooser's for the
/// boxes and the job's questions, restricted to the paper's plain layout (the index BM is
/// compared as, and whose memory the formulas describe), scaled down while RM's rows
/// would exceed [`RM_BUDGET_BYTES`].
pub fn job_slices<const D: usize>(boxes: &[Aabb<D>]) -> [usize; D] {
    let summary = Box::new(SceneSummary::from_boxes(boxes));
    let chosen = choose_among(&summary, &job_workload(boxes.len()), &[Options::PLAIN]);
    let mut slices = chosen.slices.map(|m| (m as usize).max(1));
    let rm_bytes = |s: &[usize; D]| {
        s.iter().fold(boxes.len().max(1) as u64 / 8 + 1, |b, &m| {
            b.saturating_mul(m as u64)
        })
    };
    while rm_bytes(&slices) > RM_BUDGET_BYTES && slices.iter().any(|&m| m > 1) {
        slices = slices.map(|m| (m * 9 / 10).max(1));
    }
    slices
}

fn run_dims<const D: usize>(config: JobConfig) -> Result<JobReport, Error> {
    let boxes = try_uniform_boxes::<D>(config.objects, config.size, config.seed)?;
    let slices = match config.slices {
        Some(m) => [m; D],
        None => job_slices(&boxes),
    };
    let grid = Grid::<D>::new(unit_domain(), slices)?;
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
    checks.push(checks::check_cells(&indexes, &oracle, &bm));
    checks.push(checks::check_boxes(&indexes, &oracle, &bm, &boxes, config)?);
    // The same box queries on the index the chooser configures for these boxes.
    let (auto, chosen) = GrowableMasks::auto_with(&boxes, &job_workload(config.objects))?;
    checks.push(checks::check_exact(&auto, &boxes, config)?);
    checks.push(checks::check_cells_of(&indexes, &oracle));
    checks.push(checks::check_pairs(&indexes, &oracle));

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
    let mut after = checks::check_cells(&indexes, &oracle, &bm);
    after.question = format!("cell, after moving {} objects", moved.len());
    after.passed &= ok;
    checks.push(after);

    Ok(JobReport {
        config,
        kernel: slicemask::Kernel::name(bm.kernel()),
        memory,
        ss_measured,
        rm_measured,
        slices: slices.to_vec(),
        chosen: chosen.to_string(),
        checks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn other_dimensions_are_refused_by_name() {
        for dims in [0, 1, 4] {
            let config = JobConfig {
                dims,
                ..JobConfig::default()
            };
            let err = run(config).unwrap_err();
            assert_eq!(err, JobError::Dimension { dims });
            assert!(err.to_string().starts_with(&format!("k = {dims}:")));
        }
    }

    #[test]
    fn a_refused_grid_is_an_index_error() {
        let config = JobConfig {
            slices: Some(0),
            objects: 10,
            ..JobConfig::default()
        };
        assert!(matches!(run(config), Err(JobError::Index(_))));
    }
}
