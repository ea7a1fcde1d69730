//! A snapshot of an index: its grid, options and words, borrowed (no allocation), to write
//! out with `serde` (feature `serde`) or any other way. `slicemask-std` reads one back into
//! a growable index and checks it with [`BinaryMasks::validate`].

use crate::kernel::Kernel;
use crate::{BinaryMasks, Grid, Options, Storage};

/// Everything needed to reopen an index: the grid, the options, `W` and the four parts of
/// its storage (see [`crate::storage`]), borrowed from the index.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Snapshot<'a, const D: usize> {
    /// The grid.
    pub grid: Grid<D>,
    /// The options the index was built with.
    pub options: Options,
    /// Words per mask `W`: room for `64 · W` objects.
    pub words_per_mask: usize,
    /// The live mask, `W` words.
    pub live: &'a [u64],
    /// The masks, `W` words each.
    pub masks: &'a [u64],
    /// The summaries, or empty.
    pub summaries: &'a [u64],
    /// The id map, or empty.
    pub id_map: &'a [u64],
    /// The stored boxes (see [`crate::storage`]), or empty.
    pub boxes: &'a [f32],
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// A snapshot of this index, borrowing its words.
    pub fn snapshot(&self) -> Snapshot<'_, D> {
        let parts = self.as_storage().parts();
        Snapshot {
            grid: *self.grid(),
            options: self.options(),
            words_per_mask: self.words_per_mask(),
            live: parts.live,
            masks: parts.masks,
            summaries: parts.summaries,
            id_map: parts.id_map,
            boxes: {
                let n = self.options.box_floats(D, self.words_per_mask());
                let all = self.as_storage().boxes();
                all.get(..n).unwrap_or(all)
            },
        }
    }
}
