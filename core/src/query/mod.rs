//! The queries of a [`BinaryMasks`](crate::BinaryMasks) index, all allocation-free: cells
//! (the paper's Q2) and boxes give [`Candidates`], the cells of one object (Q1) a
//! [`CellRange`](crate::CellRange), self candidate pairs [`Pairs`]. All of them go through
//! one evaluator, `plan`.

mod boxes;
pub mod broad_phase;
mod candidates;
mod cell;
mod cells_of;
mod pairs;
mod pairs_small;
mod plan;
pub(crate) mod tiled;

pub use crate::ray::{RayMasks, RayScratch};
pub use boxes::{ExactBoxes, StoredBoxes};
pub(crate) use candidates::SMALL_WORDS;
pub use candidates::{BoxSource, CandidateIds, Candidates, ExactCandidates};
pub use pairs::{ExactPairs, Pairs};
