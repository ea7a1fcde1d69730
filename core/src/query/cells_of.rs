//! The cells one object touches (the paper's Q1), read back from the masks.

use crate::index::ObjectId;
use crate::kernel::Kernel;
use crate::{BinaryMasks, CellRange, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The range of cells object `id` touches: on each axis, the run of slices whose mask
    /// has its bit. Costs one bit test per slice; the index keeps no per-object record.
    pub fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error> {
        let slot = self.slot_of(id).ok_or(Error::UnknownId { id })?;
        Ok(self.cells_of_live(slot as ObjectId))
    }
}
