//! SIMD backends and run-time dispatch for the [`slicemask`] kernel.
//!
//! A query of Skala's Binary Masks ANDs a few per-axis slice masks (slices of `u64`
//! words) and then counts, tests or walks the set bits of the result. The [`Kernel`] trait
//! of the core crate names those operations; this crate implements it several times:
//!
//! | type | where | needs |
//! |---|---|---|
//! | [`Scalar`] | everywhere (re-exported from the core) | nothing |
//! | [`Portable`] | everywhere | nothing (`wide::u64x4`, laid out at compile time) |
//! | `Sse2` | x86_64 | SSE2 |
//! | `Avx2` | x86_64 | AVX2, POPCNT |
//! | `Avx512` | x86_64 | AVX512F, AVX512BW, AVX512_VPOPCNTDQ, POPCNT |
//! | `Neon` | aarch64 | NEON |
//! | `Simd128` | wasm32 built with `+simd128` | simd128 (compile time only) |
//!
//! Each SIMD type's safe `new()` returns `None` when the CPU lacks its features, so a value
//! is the proof and its methods never check again. Every algorithm is written once
//! (`generic.rs`) over a small register trait and instantiated in each backend's
//! `#[target_feature]` entry points; the fused `and_many_*` forms keep the AND in
//! registers and never write it out.
//!
//! Set-bit iteration is split in two: the entry point skips all-zero stretches and hands
//! back a batch of up to 32 non-zero words with their positions, and the (inlined,
//! feature-free) `Kernel` method walks their bits. So the visitor is called from the caller's own code, where the
//! compiler can inline it, instead of once per bit through a `dyn` call made inside a
//! `#[target_feature]` function (which cannot be inlined into its caller).
//!
//! To pick at run time, use [`Dispatched`] (a zero-sized kernel that detects once and
//! then jumps through a function table; [`Dispatched::force`] overrides the choice) or
//! [`AnyKernel`] (one backend chosen by [`Backend`], a `match` per call). On a target
//! without a SIMD backend (a microcontroller, `x86_64-unknown-none`, wasm32 without
//! simd128) `Dispatched` is [`Scalar`] in effect: no table, and no other backend linked.
//!
//! ```
//! use slicemask_simd::{Backend, Dispatched, Kernel};
//!
//! let (a, b) = ([0b1011u64; 5], [0b0110u64; 5]);
//! assert_eq!(Dispatched.and_many_count(&[&a, &b]), 5);
//! assert!(Backend::available().any(|b| b == Dispatched::backend()));
//! ```
//!
//! # Features
//!
//! - `std` (default): detect CPU features at run time with the standard library. Without
//!   it, x86_64 reads CPUID and XGETBV itself, aarch64 and wasm32 decide at compile time,
//!   and the crate is `no_std` (it never allocates).
//!
//! There is no feature to change the choice (features are additive across a dependency
//! graph): call [`Dispatched::force`] (e.g. `Dispatched::force(Backend::Scalar)` in tests
//! and under Miri), or set `SLICEMASK_BACKEND` for programs that use `slicemask-std`.

#![no_std]

#[cfg(any(test, feature = "std"))]
extern crate std;

cfg_if::cfg_if! {
    // Targets with a SIMD backend, where `Dispatched` has a dispatch table. Elsewhere
    // `Dispatched` is plain `Scalar` and no table exists. (dispatch.rs repeats this
    // condition for its `cfg_if!`.)
    if #[cfg(any(
        all(target_arch = "x86_64", target_feature = "sse2"),
        target_arch = "aarch64",
        all(target_arch = "wasm32", target_feature = "simd128"),
    ))] {
        /// Keeps its items only on targets where [`Dispatched`] has a dispatch table.
        macro_rules! if_dispatch_table {
            ($($item:item)*) => { $($item)* };
        }
    } else {
        /// Keeps its items only on targets where [`Dispatched`] has a dispatch table.
        macro_rules! if_dispatch_table {
            ($($item:item)*) => {};
        }
    }
}

// Layers, bottom to top; each uses only those below it: `operations` (the list of kernel
// operations), `vector` (the register trait), `backend` (names), `table` (dispatch table,
// batch), `generic` (the algorithms), `arch` (the backends), `dispatch` (the choice).
mod arch;
mod backend;
mod dispatch;
mod generic;
mod operations;
mod table;
mod vector;

pub use slicemask::{Kernel, Scalar};

#[cfg(target_arch = "aarch64")]
pub use arch::aarch64::Neon;
pub use arch::portable::Portable;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub use arch::wasm32::Simd128;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub use arch::x86_64::{Avx2, Avx512, Sse2};
pub use backend::{Backend, UnavailableBackend};
pub use dispatch::{AnyKernel, Dispatched};
