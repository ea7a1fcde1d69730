//! x86_64 backends: SSE2 (the baseline), AVX2 and AVX-512 (with VPOPCNTDQ).
//!
//! Each file defines one backend type with the same shape: `new()` checks the CPU through
//! [`detect`], `new_unchecked()` trusts the caller, and the `Kernel` methods jump to
//! `#[target_feature]` entry points made by `backend_kernel!`.

pub(crate) mod avx2;
pub(crate) mod avx512;
pub(crate) mod detect;
pub(crate) mod sse2;

pub use avx2::Avx2;
pub use avx512::Avx512;
pub use sse2::Sse2;
