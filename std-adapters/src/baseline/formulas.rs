//! The paper's memory formulas for SS, RM and BM and the ratios ν1, ν2, ν3 between them,
//! evaluated for the scene a BM [`MemoryReport`] describes.

use slicemask::MemoryReport;

/// Bytes each method needs by the paper's formulas, for one scene of `p` objects on `M^k`
/// cells (`k·M` slices) averaging `p·q` objects per cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperFormulas {
    /// `M_BM = k·M·p / 8`.
    pub bm: f64,
    /// `M_SS = 4·M^k·(p·q + 2)`.
    pub ss: f64,
    /// `M_RM = p·M^k / 8`.
    pub rm: f64,
}

impl PaperFormulas {
    /// The formulas for `objects` objects averaging `objects_per_cell` per cell, on a grid of
    /// `cells` cells and `slices` slices in all.
    pub fn new(slices: usize, cells: u64, objects: usize, objects_per_cell: f64) -> Self {
        let (p, cells) = (objects as f64, cells as f64);
        Self {
            bm: slices as f64 * p / 8.0,
            ss: 4.0 * cells * (objects_per_cell + 2.0),
            rm: p * cells / 8.0,
        }
    }

    /// The formulas for the scene BM measured in `report`.
    pub fn of(report: &MemoryReport) -> Self {
        Self::new(
            report.slices,
            report.cells,
            report.objects,
            report.objects_per_cell(),
        )
    }

    /// `ν1 = M_SS / M_RM`.
    pub fn nu1(&self) -> f64 {
        self.ss / self.rm
    }
    /// `ν2 = M_SS / M_BM`.
    pub fn nu2(&self) -> f64 {
        self.ss / self.bm
    }
    /// `ν3 = M_RM / M_BM = M^(k-1) / k`.
    pub fn nu3(&self) -> f64 {
        self.rm / self.bm
    }
}
