//! Unit tests of the shared scene types and of the readers on whole files.

mod files;
mod types;
