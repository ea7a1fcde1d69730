//! aarch64 backends: NEON (Advanced SIMD).
//!
//! NEON is part of the baseline of every aarch64 Linux, macOS and Windows target, but not
//! of every bare-metal one, so the backend still checks: at run time with `std`, from the
//! compile-time target features without.

pub(crate) mod neon;

pub use neon::Neon;
