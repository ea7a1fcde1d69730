//! The backends: the backend macro, the scalar table, the portable backend every target
//! has, and one folder per architecture, each exporting backend types of the same shape.
//!
//! Why a backend can be absent:
//! - `x86_64`: built when the target has SSE2 (every x86_64 OS target; not a soft-float
//!   kernel target such as `x86_64-unknown-none`, where the OS does not save vector
//!   registers and SSE/AVX functions must not exist); each type checks the CPU in `new`.
//!   32-bit x86 has no backend of its own (it gets `Portable` and `Scalar`).
//! - `aarch64`: built on every aarch64 target; `Neon::new` checks.
//! - `wasm32`: built only with `target_feature = "simd128"`; a wasm engine cannot be asked
//!   at run time, and a module with SIMD instructions does not even load without it.

mod kernel_macro;
pub(crate) mod portable;

pub(crate) use kernel_macro::backend_kernel;

if_dispatch_table! {
    pub(crate) mod scalar;
}

cfg_if::cfg_if! {
    if #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))] {
        pub(crate) mod x86_64;
    } else if #[cfg(target_arch = "aarch64")] {
        pub(crate) mod aarch64;
    } else if #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))] {
        pub(crate) mod wasm32;
    }
}
