//! The names of the backends, and the error for one that cannot run.
//!
//! Only names live here; which backends this build and CPU can run, and which one is
//! chosen, is decided in `dispatch.rs`.

use core::fmt;

/// Every backend of this crate, whether or not this build or CPU has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Backend {
    /// [`Scalar`](crate::Scalar): plain Rust, the reference.
    Scalar,
    /// [`Portable`](crate::Portable): `wide::u64x4`, on every target.
    Portable,
    /// x86_64 SSE2.
    Sse2,
    /// x86_64 AVX2 (+ POPCNT).
    Avx2,
    /// x86_64 AVX-512 F + BW + VPOPCNTDQ (+ POPCNT).
    Avx512,
    /// aarch64 NEON.
    Neon,
    /// wasm32 simd128 (compile-time only).
    Simd128,
}

impl Backend {
    /// Every backend, in declaration order.
    pub const ALL: [Backend; 7] = [
        Backend::Scalar,
        Backend::Portable,
        Backend::Sse2,
        Backend::Avx2,
        Backend::Avx512,
        Backend::Neon,
        Backend::Simd128,
    ];

    /// The short lower-case name, as [`Kernel::name`](crate::Kernel::name) reports it.
    pub const fn name(self) -> &'static str {
        match self {
            Backend::Scalar => "scalar",
            Backend::Portable => "portable",
            Backend::Sse2 => "sse2",
            Backend::Avx2 => "avx2",
            Backend::Avx512 => "avx512",
            Backend::Neon => "neon",
            Backend::Simd128 => "simd128",
        }
    }

    /// The backend called `name` (as [`Backend::name`] spells it).
    pub fn from_name(name: &str) -> Option<Backend> {
        Backend::ALL.into_iter().find(|b| b.name() == name)
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of [`Dispatched::force`](crate::Dispatched::force): this build or CPU cannot
/// run the backend through `Dispatched`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnavailableBackend(pub Backend);

impl fmt::Display for UnavailableBackend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the `{}` backend is not available to dispatch on this build or CPU",
            self.0
        )
    }
}

impl core::error::Error for UnavailableBackend {}
