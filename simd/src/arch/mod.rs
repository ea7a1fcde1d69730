//! One folder per architecture, each exporting backend types of the same shape, plus the
//! portable backend every target has.
//!
//! Why a backend can be absent:
//! - `x86_64`: built on every x86_64 target; each type checks the CPU in `new`. 32-bit x86
//!   has no backend of its own (it gets `Portable` and `Scalar`).
//! - `aarch64`: built on every aarch64 target; `Neon::new` checks.
//! - `wasm32`: built only with `target_feature = "simd128"`; a wasm engine cannot be asked
//!   at run time, and a module with SIMD instructions does not even load without it.

pub(crate) mod portable;

cfg_if::cfg_if! {
    if #[cfg(target_arch = "x86_64")] {
        pub(crate) mod x86_64;
    } else if #[cfg(target_arch = "aarch64")] {
        pub(crate) mod aarch64;
    } else if #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))] {
        pub(crate) mod wasm32;
    }
}
