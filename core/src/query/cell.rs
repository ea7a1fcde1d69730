//! Candidates of one cell: the AND of its slice masks (the paper's Q2).

use super::Candidates;
use crate::kernel::Kernel;
use crate::{BinaryMasks, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The candidates of cell `cell` (the paper's Q2: the AND of its slice masks), or
    /// [`Error::CellOutOfRange`].
    #[inline(always)]
    pub fn cell(&self, cell: [u32; D]) -> Result<Candidates<'_, D, S, K>, Error> {
        self.grid.check_cell(cell)?;
        Ok(Candidates::of_cell(self, cell))
    }
}
