//! Shared code of the side-by-side benchmarks (`benches/compare.rs`) and of the report
//! generator (`src/bin/report.rs`).
//!
//! - [`scene`]: the scenes (seeded synthetic ones and the third-party meshes and SPD
//!   scenes of `../shared/data`), with their grids, query batches and move sets;
//! - [`contender`]: one trait over every index that is measured, and the BM, SS and RM
//!   contenders; [`peers`]: the Rust indexes users pick today, behind the same trait;
//! - [`harness`]: the criterion groups (one per question, one function per index) and the
//!   set-up that checks every answer against BM's before anything is timed;
//! - [`alloc`]: a counting global allocator, so memory is measured on every index alike;
//! - [`record`]: where the extra data (bytes, scene facts) is written beside criterion's.
//!
//! A new BM variant is one line in [`contender::bm_variants`].

pub mod alloc;
pub mod contender;
pub mod harness;
pub mod peers;
pub mod record;
pub mod scene;
