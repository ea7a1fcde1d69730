//! The memory report: what this index uses, measured, beside the paper's formulas for SS,
//! RM and BM on the same scene, and the ratios ν1, ν2, ν3.

use crate::kernel::Kernel;
use crate::{BinaryMasks, Storage};

/// Memory of BM measured, and of SS, RM and BM by the paper's formulas (bytes), for one
/// scene. `cells` is `M^k` (the product of the slices), `slices` is `k·M` (their sum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryReport {
    /// Live objects, `p`.
    pub objects: usize,
    /// Dimension, `k`.
    pub dims: usize,
    /// Total slices over all axes, `k·M`.
    pub slices: usize,
    /// Cells, `M^k`.
    pub cells: u64,
    /// Average objects per cell, `p·q` (each object counted in every cell it touches).
    pub objects_per_cell: f64,
    /// Mask bytes this index holds: `k·M·W·8` exactly in the plain layout (twice that
    /// with prefix/suffix masks).
    pub bm_mask_bytes: usize,
    /// Summary bytes: `masks · ceil(W/64) · 8`, or 0 without summaries.
    pub bm_summary_bytes: usize,
    /// The id map of curve-ordered ids: `64·W·8`, or 0.
    pub bm_id_map_bytes: usize,
    /// The live mask kept beside the slice masks: `W·8`.
    pub bm_live_bytes: usize,
    /// `M_BM = k·M·p / 8`.
    pub bm_formula: f64,
    /// `M_SS = 4·M^k·(p·q + 2)`.
    pub ss_formula: f64,
    /// `M_RM = p·M^k / 8`.
    pub rm_formula: f64,
}

impl MemoryReport {
    /// The paper's formulas for a scene of `objects` objects averaging `objects_per_cell`
    /// per cell, on a grid of `cells` cells and `slices` slices in `dims` dimensions.
    pub fn formulas(
        dims: usize,
        slices: usize,
        cells: u64,
        objects: usize,
        objects_per_cell: f64,
    ) -> Self {
        let (p, cells_f) = (objects as f64, cells as f64);
        Self {
            objects,
            dims,
            slices,
            cells,
            objects_per_cell,
            bm_mask_bytes: 0,
            bm_summary_bytes: 0,
            bm_id_map_bytes: 0,
            bm_live_bytes: 0,
            bm_formula: slices as f64 * p / 8.0,
            ss_formula: 4.0 * cells_f * (objects_per_cell + 2.0),
            rm_formula: p * cells_f / 8.0,
        }
    }

    /// `ν1 = M_SS / M_RM`.
    pub fn nu1(&self) -> f64 {
        self.ss_formula / self.rm_formula
    }
    /// `ν2 = M_SS / M_BM`.
    pub fn nu2(&self) -> f64 {
        self.ss_formula / self.bm_formula
    }
    /// `ν3 = M_RM / M_BM = M^(k-1) / k`.
    pub fn nu3(&self) -> f64 {
        self.rm_formula / self.bm_formula
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The memory report for the objects now in the index. `O(p · total slices)`.
    pub fn memory_report(&self) -> MemoryReport {
        let touched: u64 = self
            .slots()
            .map(|slot| self.cells_of_live(slot as u32).cell_count())
            .sum();
        let cells = self.grid.cell_count();
        let mut report = MemoryReport::formulas(
            D,
            self.grid.total_slices(),
            cells,
            self.len,
            touched as f64 / cells as f64,
        );
        report.bm_mask_bytes = self.mask_count() * self.words_per_mask() * 8;
        report.bm_summary_bytes = self.mask_count() * self.summary_words_per_mask() * 8;
        report.bm_live_bytes = self.words_per_mask() * 8;
        report.bm_id_map_bytes = if self.options.curve_ids {
            self.capacity() * 8
        } else {
            0
        };
        report
    }
}
