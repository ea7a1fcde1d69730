//! Index snapshots read back: [`OwnedSnapshot`] deserializes what the core's
//! [`slicemask::snapshot::Snapshot`] serializes, and [`OwnedSnapshot::into_index`] reopens it
//! as a [`GrowableMasks`] after checking the part lengths against the grid and options and
//! running [`BinaryMasks::validate`], so corrupt words are a typed error, never a wrong index.

use std::fmt;

use serde::{Deserialize, Serialize};
use slicemask::snapshot::Snapshot;
use slicemask::storage::MAX_WORDS;
use slicemask::{BinaryMasks, Error, Grid, Inconsistency, Options};

use crate::{DefaultKernel, GrowableMasks, VecStorage};

/// A snapshot owning its words: the same fields as [`Snapshot`], so it reads what that
/// writes. The grid is checked by [`Grid::new`] while it is read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OwnedSnapshot<const D: usize> {
    /// The grid.
    pub grid: Grid<D>,
    /// The options the index was built with.
    pub options: Options,
    /// Words per mask `W`.
    pub words_per_mask: usize,
    /// The live mask, `W` words.
    pub live: Vec<u64>,
    /// The masks, `W` words each.
    pub masks: Vec<u64>,
    /// The summaries, or empty.
    pub summaries: Vec<u64>,
    /// The id map, or empty.
    pub id_map: Vec<u64>,
    /// The stored boxes, or empty (absent from snapshots written before indexes kept them).
    #[serde(default)]
    pub boxes: Vec<f32>,
}

/// Why a snapshot cannot be reopened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SnapshotError {
    /// The parts do not fit the grid and options (a truncated or padded part, a bad `W`).
    Shape(Error),
    /// The words are the right size but disagree with each other.
    Inconsistent(Inconsistency),
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotError::Shape(e) => write!(f, "snapshot does not fit its grid: {e}"),
            SnapshotError::Inconsistent(e) => write!(f, "snapshot words are inconsistent: {e}"),
        }
    }
}

impl std::error::Error for SnapshotError {}

impl<const D: usize> From<Snapshot<'_, D>> for OwnedSnapshot<D> {
    fn from(s: Snapshot<'_, D>) -> Self {
        Self {
            grid: s.grid,
            options: s.options,
            words_per_mask: s.words_per_mask,
            live: s.live.to_vec(),
            masks: s.masks.to_vec(),
            summaries: s.summaries.to_vec(),
            id_map: s.id_map.to_vec(),
            boxes: s.boxes.to_vec(),
        }
    }
}

impl<const D: usize> OwnedSnapshot<D> {
    /// Reopens the index with the dispatched kernel: every part must have exactly the
    /// length the grid, options and `W` give, and [`BinaryMasks::validate`] must pass.
    pub fn into_index(self) -> Result<GrowableMasks<D>, SnapshotError> {
        let w = self.words_per_mask;
        if w == 0 || w > MAX_WORDS {
            return Err(SnapshotError::Shape(Error::WordsPerMask { words: w }));
        }
        let shape = self.options.shape(&self.grid, w.saturating_mul(64));
        let expected = [
            w,
            w.saturating_mul(shape.masks),
            shape.summary_words_per_mask().saturating_mul(shape.masks),
            shape.id_map_words(),
            self.options.box_floats(D, w),
        ];
        let got = [
            self.live.len(),
            self.masks.len(),
            self.summaries.len(),
            self.id_map.len(),
            self.boxes.len(),
        ];
        // The first part whose length is wrong, named by its own lengths.
        if let Some((&expected, &got)) = expected.iter().zip(&got).find(|(e, g)| e != g) {
            return Err(SnapshotError::Shape(Error::BufferSize { expected, got }));
        }
        let words = [self.live, self.masks, self.summaries, self.id_map];
        let storage =
            VecStorage::from_parts(shape, words, self.boxes).map_err(SnapshotError::Shape)?;
        let inner = BinaryMasks::open(self.grid, storage, self.options)
            .map_err(SnapshotError::Shape)?
            .with_kernel(DefaultKernel::default());
        inner.validate().map_err(SnapshotError::Inconsistent)?;
        Ok(GrowableMasks::from_inner(inner))
    }
}
