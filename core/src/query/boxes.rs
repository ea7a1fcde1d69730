//! Candidates of a box, at slice granularity: on each axis the objects covering one of the
//! slices the box covers, ANDed over the axes; [`Candidates::exact`] adds the exact box
//! test (the paper's `DET_TEST`).

use super::Candidates;
use crate::kernel::Kernel;
use crate::{Aabb, BinaryMasks, Error, Storage};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The candidates of box `query` at slice granularity: every object whose slices meet
    /// the query's on every axis. [`Candidates::exact`] keeps those whose box overlaps it.
    #[inline(always)]
    pub fn overlapping(&self, query: &Aabb<D>) -> Result<Candidates<'_, D, S, K>, Error> {
        let range = self.grid.cover(query)?;
        Ok(Candidates::of_box(self, range, *query))
    }

    /// `Ok` if `dst` has exactly `W` words.
    pub(crate) fn check_out_len(&self, dst: &[u64]) -> Result<(), Error> {
        if dst.len() == self.words_per_mask() {
            Ok(())
        } else {
            Err(Error::BufferSize {
                expected: self.words_per_mask(),
                got: dst.len(),
            })
        }
    }
}
