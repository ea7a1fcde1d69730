//! Unit tests of the shared scene types and of the readers on whole files.

pub(crate) mod convert;
mod files;
mod regressions;
pub(crate) mod support;
mod types;
