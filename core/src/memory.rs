//! The memory report: the bytes this index holds, measured, with the scene figures (`p`,
//! `k`, slices, cells, objects per cell) the paper's formulas need. The formulas for SS, RM
//! and BM and the ratios ν1, ν2, ν3 belong to the comparison, in `slicemask-std`'s baselines.

use crate::kernel::Kernel;
use crate::{BinaryMasks, Storage};

/// Memory of BM measured (bytes), and the figures of the scene it holds. `cells` is `M^k`
/// (the product of the slices), `slices` is `k·M` (their sum).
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
    /// Object-cell incidences: the cells each live object touches, summed (saturating).
    /// [`MemoryReport::objects_per_cell`] divides it by `cells`.
    pub object_cells: u64,
    /// Mask bytes this index holds: `k·M·W·8` exactly in the plain layout (twice that
    /// with prefix/suffix masks).
    pub bm_mask_bytes: usize,
    /// Summary bytes: `masks · ceil(W/64) · 8`, or 0 without summaries, plus the coarse
    /// summaries' `masks · ceil(W/4096) · 8` where the storage keeps them.
    pub bm_summary_bytes: usize,
    /// The id map of curve-ordered ids: `64·W·8`, or 0.
    pub bm_id_map_bytes: usize,
    /// The live mask kept beside the slice masks: `W·8`.
    pub bm_live_bytes: usize,
    /// Stored boxes ([`Options::stored_boxes`](crate::Options::stored_boxes)):
    /// `2·k·64·W·4`, or 0.
    pub bm_box_bytes: usize,
}

impl MemoryReport {
    /// Average objects per cell, `p·q` (each object counted in every cell it touches):
    /// `object_cells / cells`. A method, so that only callers who ask for the ratio link
    /// `f64` arithmetic (soft-float code on a single-precision microcontroller).
    pub fn objects_per_cell(&self) -> f64 {
        self.object_cells as f64 / self.cells as f64
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The memory report for the objects now in the index. `O(p · total slices)`.
    pub fn memory_report(&self) -> MemoryReport {
        // Saturating: one object can cover 2^64 cells or more (its count saturates).
        let touched = self.slots().fold(0u64, |sum, slot| {
            sum.saturating_add(self.cells_of_live(slot as u32).cell_count())
        });
        let cells = self.grid.cell_count();
        MemoryReport {
            objects: self.len,
            dims: D,
            slices: self.grid.total_slices(),
            cells,
            object_cells: touched,
            bm_mask_bytes: self.mask_count() * self.words_per_mask() * 8,
            bm_summary_bytes: self.mask_count()
                * (self.summary_words_per_mask() + self.coarse_words_per_mask())
                * 8,
            bm_id_map_bytes: if self.options.curve_ids {
                self.capacity() * 8
            } else {
                0
            },
            bm_live_bytes: self.words_per_mask() * 8,
            bm_box_bytes: self.options.box_floats(D, self.words_per_mask()) * 4,
        }
    }
}
