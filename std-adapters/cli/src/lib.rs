//! # slicemask-cli: the `slicemask` command line
//!
//! - [`report`]: the main job: one seeded scene in BM, SS, RM and the brute-force oracle,
//!   every question asked of all four, answers checked equal, memory beside the paper's
//!   formulas (`cargo run --release -p slicemask-cli`);
//! - [`render`]: the `slicemask render` ray tracer on BM, and the scene preparation
//!   ([`render::RayScene`], [`render::View`]) the ray tests and benches share.
#![deny(missing_docs)]

pub mod render;
pub mod report;
