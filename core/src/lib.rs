//! # slicemask: Skala's Binary Masks
//!
//! For each axis and each of its slices, one bit mask over the objects: bit `i` is set iff
//! object `i`'s box overlaps that slice. The candidates of a cell are the AND of its
//! slice masks, 64 objects per word (V. Skala, *A new approach to space partitioning*,
//! SIP 2012). Memory is `k·M·p` bits, against `M^k` cell lists for a uniform grid.
//!
//! This crate is the `no_std`, allocation-free core: boxes and grids ([`Aabb`], [`Grid`]),
//! storage in fixed arrays or a caller's buffer ([`storage`]), the [`Kernel`] trait that
//! SIMD backends implement (see `slicemask-simd`), the index ([`BinaryMasks`]), its
//! queries, `validate()` and the memory report.
//!
//! ```
//! use slicemask::{Aabb, FixedMasks, Grid};
//!
//! let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8)?;
//! // Up to 8 slices per axis and 64 objects, in a fixed array.
//! let mut index = FixedMasks::<3, 8, 1>::new(grid, Default::default())?;
//! let a = index.insert(&Aabb::new([0.1, 0.1, 0.1], [0.2, 0.2, 0.2]))?;
//! let b = index.insert(&Aabb::new([0.6, 0.6, 0.6], [0.9, 0.9, 0.9]))?;
//! assert_eq!(index.cell([0, 0, 0])?.iter().collect::<Vec<_>>(), [a]);
//! assert_eq!(index.overlapping(&Aabb::new([0.0; 3], [1.0; 3]))?.count(), 2);
//! // 0.6..0.9 covers slices 4..=7 on each axis: 4·4·4 cells.
//! assert_eq!(index.cells_of(b)?.cell_count(), 64);
//! # Ok::<(), slicemask::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod column_sweep;
pub mod config;
pub mod curve;
mod error;
mod geom;
pub mod grid;
mod index;
pub mod kernel;
mod layout;
pub mod memory;
#[cfg(feature = "mint")]
mod mint_conversions;
pub mod query;
pub mod ray;
#[cfg(feature = "serde")]
mod serde_arrays;
pub mod snapshot;
mod sort;
pub mod storage;
pub mod tiling;
mod validate;

pub use error::Error;
pub use geom::Aabb;
pub use grid::{CellRange, Grid};
pub use index::{BinaryMasks, ObjectId, MAX_DIMS};
pub use kernel::{Kernel, Scalar};
pub use layout::{IdOrder, Layout, Options};
pub use memory::MemoryReport;
pub use storage::{Storage, StorageMut};
pub use validate::Inconsistency;

pub use query::{
    BoxSource, CandidateIds, Candidates, ExactBoxes, ExactCandidates, ExactPairs, Pairs,
    StoredBoxes,
};

/// An index in fixed arrays, no heap: up to `S` masks per axis on each of `D` axes and
/// `64 · W` objects, plain layout without summaries or curve ids (for those, spell the
/// [`storage::ArrayStorage`] parameters `SW` and `IW`).
pub type FixedMasks<const D: usize, const S: usize, const W: usize, K = Scalar> =
    BinaryMasks<D, storage::ArrayStorage<D, S, W>, K>;

/// An index over a caller's buffer of words ([`storage::BufferStorage`]).
pub type BufferMasks<'a, const D: usize, K = Scalar> =
    BinaryMasks<D, storage::BufferStorage<'a>, K>;
