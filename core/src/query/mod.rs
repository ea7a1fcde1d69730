//! The queries of a [`BinaryMasks`](crate::BinaryMasks) index, all allocation-free: cells
//! (the paper's Q2), boxes, the cells of one object (Q1) and self candidate pairs. All of
//! them go through one evaluator, [`plan`].

mod boxes;
mod cell;
mod cells_of;
mod pairs;
mod plan;
mod ray;

pub use cell::CellCandidates;
pub use ray::{RayMasks, RayScratch};
