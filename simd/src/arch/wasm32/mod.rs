//! wasm32 backends: simd128.
//!
//! WebAssembly cannot ask the engine at run time which proposals it supports: a module
//! that uses a SIMD instruction fails to validate where SIMD is missing. So simd128 is
//! chosen at compile time (`-C target-feature=+simd128`), and without it this module is
//! not built at all.

pub(crate) mod simd128;

pub use simd128::Simd128;
