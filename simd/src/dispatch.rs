//! Choosing a backend at run time: the top of the crate.
//!
//! - [`Backend`] says whether this build and CPU can run a backend, and picks the best.
//! - [`AnyKernel`] holds one concrete backend chosen at run time (a `match` per call), so
//!   code and tests can treat every backend through one type.
//! - [`Dispatched`] is a zero-sized kernel. On a target with a SIMD backend (x86_64 with
//!   SSE2, aarch64, wasm32 with simd128) it jumps through a self-replacing table: a
//!   `static AtomicPtr` starts at a *detect* table whose functions pick the best backend,
//!   install its table, and forward the call; later calls load the pointer and jump.
//!   Elsewhere (microcontrollers, soft-float targets, wasm32 without simd128) it is
//!   [`Scalar`] in effect: no table, no pointer, no other backend linked.

use core::ops::ControlFlow;

use slicemask::kernel::{BitVisitor, WordVisitor};
use slicemask::{Kernel, Scalar};

#[cfg(target_arch = "aarch64")]
use crate::arch::aarch64::Neon;
use crate::arch::portable::Portable;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
use crate::arch::wasm32::Simd128;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use crate::arch::x86_64::{Avx2, Avx512, Sse2};
use crate::backend::{Backend, UnavailableBackend};
use crate::operations::kernel_operations;

impl Backend {
    /// Automatic choice, best first. `Portable` is absent: on every target that has a
    /// dedicated backend it is slower than that, and elsewhere `wide` emulates lanes with
    /// arrays, which is no faster than `Scalar`.
    const PREFERENCE: [Backend; 5] = [
        Backend::Avx512,
        Backend::Avx2,
        Backend::Sse2,
        Backend::Neon,
        Backend::Simd128,
    ];

    /// Whether this build and this CPU can run the backend (as an [`AnyKernel`] or its
    /// own type).
    #[inline]
    pub fn is_available(self) -> bool {
        AnyKernel::new(self).is_some()
    }

    /// Every backend this build and CPU can run, in [`Backend::ALL`] order.
    pub fn available() -> impl Iterator<Item = Backend> {
        Backend::ALL.into_iter().filter(|b| b.is_available())
    }

    /// The backend [`Dispatched`] picks on its own: the fastest available one (`Scalar`
    /// when no SIMD backend is).
    pub fn best() -> Backend {
        Backend::PREFERENCE
            .into_iter()
            .find(|b| b.is_available())
            .unwrap_or(Backend::Scalar)
    }
}

// ---------------------------------------------------------------------------------------
// AnyKernel

/// One concrete backend chosen at run time; every call is a `match` on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AnyKernel {
    /// [`Scalar`].
    Scalar(Scalar),
    /// [`Portable`].
    Portable(Portable),
    /// [`Sse2`].
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    Sse2(Sse2),
    /// [`Avx2`].
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    Avx2(Avx2),
    /// [`Avx512`].
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    Avx512(Avx512),
    /// [`Neon`].
    #[cfg(target_arch = "aarch64")]
    Neon(Neon),
    /// [`Simd128`].
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    Simd128(Simd128),
}

impl AnyKernel {
    /// The backend `b`, or `None` if this build or CPU cannot run it.
    pub fn new(b: Backend) -> Option<AnyKernel> {
        #[allow(unreachable_patterns)] // no target has every backend
        match b {
            Backend::Scalar => Some(AnyKernel::Scalar(Scalar)),
            Backend::Portable => Portable::new().map(AnyKernel::Portable),
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            Backend::Sse2 => Sse2::new().map(AnyKernel::Sse2),
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            Backend::Avx2 => Avx2::new().map(AnyKernel::Avx2),
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            Backend::Avx512 => Avx512::new().map(AnyKernel::Avx512),
            #[cfg(target_arch = "aarch64")]
            Backend::Neon => Neon::new().map(AnyKernel::Neon),
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            Backend::Simd128 => Simd128::new().map(AnyKernel::Simd128),
            _ => None,
        }
    }

    /// The best available backend ([`Backend::best`]).
    pub fn best() -> AnyKernel {
        AnyKernel::new(Backend::best()).unwrap_or(AnyKernel::Scalar(Scalar))
    }

    /// Which backend this is.
    pub fn backend(self) -> Backend {
        match self {
            AnyKernel::Scalar(_) => Backend::Scalar,
            AnyKernel::Portable(_) => Backend::Portable,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Sse2(_) => Backend::Sse2,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Avx2(_) => Backend::Avx2,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Avx512(_) => Backend::Avx512,
            #[cfg(target_arch = "aarch64")]
            AnyKernel::Neon(_) => Backend::Neon,
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            AnyKernel::Simd128(_) => Backend::Simd128,
        }
    }
}

/// `match`es on an [`AnyKernel`] and runs `$body` with `$k` bound to the concrete kernel.
macro_rules! with_kernel {
    ($any:expr, |$k:ident| $body:expr) => {
        match $any {
            AnyKernel::Scalar($k) => $body,
            AnyKernel::Portable($k) => $body,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Sse2($k) => $body,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Avx2($k) => $body,
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            AnyKernel::Avx512($k) => $body,
            #[cfg(target_arch = "aarch64")]
            AnyKernel::Neon($k) => $body,
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            AnyKernel::Simd128($k) => $body,
        }
    };
}

/// Generates the `Kernel` impl of [`AnyKernel`]: every method `match`es and forwards.
macro_rules! any_kernel_impl {
    (
        plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
        walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
    ) => {
        impl Kernel for AnyKernel {
            #[inline]
            fn name(self) -> &'static str {
                self.backend().name()
            }

            $(
                #[inline]
                fn $op(self, $($arg: $ty),*) -> $ret {
                    with_kernel!(self, |k| k.$op($($arg),*))
                }
            )*

            $(
                #[inline]
                fn $walk(
                    self,
                    $($warg: $wty,)*
                    base: usize,
                    visit: &mut BitVisitor<'_>,
                ) -> ControlFlow<()> {
                    with_kernel!(self, |k| k.$walk($($warg,)* base, visit))
                }

                #[inline]
                fn $wordwalk(
                    self,
                    $($warg: $wty,)*
                    visit: &mut WordVisitor<'_>,
                ) -> ControlFlow<()> {
                    with_kernel!(self, |k| k.$wordwalk($($warg,)* visit))
                }
            )*
        }
    };
}

kernel_operations!(any_kernel_impl! {});

// ---------------------------------------------------------------------------------------
// Dispatched

/// The kernel that dispatches at run time to the best backend (or the forced one).
///
/// Zero-sized and `Copy`; all values share one process-wide choice. On a target with a
/// SIMD backend, the first call of any method detects the CPU, and later calls cost one
/// atomic load and an indirect call; inputs of one word or less run inline in [`Scalar`]
/// (same result, no jump). On a target without one, every call is a direct [`Scalar`]
/// call and only `Scalar` can be forced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dispatched;

impl Dispatched {
    /// Whether [`Dispatched::force`] accepts `b` on this build and CPU: any available
    /// backend on a target with a SIMD backend, only [`Backend::Scalar`] elsewhere.
    pub fn supports(b: Backend) -> bool {
        imp::supports(b)
    }

    /// The backend the calls go to (detecting it now if no call did yet).
    pub fn backend() -> Backend {
        imp::backend()
    }

    /// Sends every later call to `b`, for the whole process (tests and Miri use
    /// `force(Backend::Scalar)`; `slicemask-std` reads `SLICEMASK_BACKEND` into it).
    ///
    /// Call it before the kernel is used from several threads: a first call detecting
    /// on another thread at the same moment may install the automatic choice over it.
    ///
    /// # Errors
    ///
    /// [`UnavailableBackend`] unless [`Dispatched::supports`] `b`; the choice is then
    /// unchanged.
    pub fn force(b: Backend) -> Result<(), UnavailableBackend> {
        imp::force(b)
    }

    /// Returns to the automatic choice ([`Backend::best`]), detected again on the next
    /// call.
    pub fn reset() {
        imp::reset();
    }
}

// The same condition as `if_dispatch_table!` (written out for `cfg_if!`, which rustfmt
// formats; see lib.rs).
cfg_if::cfg_if! {
    if #[cfg(any(
        all(target_arch = "x86_64", target_feature = "sse2"),
        target_arch = "aarch64",
        all(target_arch = "wasm32", target_feature = "simd128"),
    ))] {
        /// The table-based `Dispatched`.
        mod imp {
            use core::ops::ControlFlow;
            use core::ptr;
            use core::sync::atomic::{AtomicPtr, Ordering};

            use slicemask::kernel::{BitVisitor, WordVisitor};
            use slicemask::{Kernel, Scalar};

            #[cfg(target_arch = "aarch64")]
            use crate::arch::aarch64::{neon, Neon};
            use crate::arch::portable::{self, Portable};
            use crate::arch::scalar;
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            use crate::arch::wasm32::{simd128, Simd128};
            #[cfg(target_arch = "x86_64")]
            use crate::arch::x86_64::{avx2, avx512, sse2, Avx2, Avx512, Sse2};
            use crate::backend::{Backend, UnavailableBackend};
            use crate::generic::{visit_batches, visit_word_batches};
            use crate::operations::kernel_operations;
            use crate::table::{Batch, Table};

            use super::Dispatched;

            /// The backend's table, if this build and CPU can run it: the one place a
            /// table is reached from, so reaching one proves its backend is available.
            fn table(b: Backend) -> Option<&'static Table> {
                #[allow(unreachable_patterns)] // no target has every backend
                match b {
                    Backend::Scalar => Some(&scalar::TABLE),
                    Backend::Portable => Portable::new().map(|_| &portable::TABLE),
                    #[cfg(target_arch = "x86_64")]
                    Backend::Sse2 => Sse2::new().map(|_| &sse2::TABLE),
                    #[cfg(target_arch = "x86_64")]
                    Backend::Avx2 => Avx2::new().map(|_| &avx2::TABLE),
                    #[cfg(target_arch = "x86_64")]
                    Backend::Avx512 => Avx512::new().map(|_| &avx512::TABLE),
                    #[cfg(target_arch = "aarch64")]
                    Backend::Neon => Neon::new().map(|_| &neon::TABLE),
                    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
                    Backend::Simd128 => Simd128::new().map(|_| &simd128::TABLE),
                    _ => None,
                }
            }

            /// The table calls go through: `&DETECT` or a table from [`table`].
            ///
            /// Only `load` and `store` touch it (no compare-and-swap): racing first calls
            /// each detect and store the same table, which is harmless.
            static CURRENT: AtomicPtr<Table> = AtomicPtr::new(detect_ptr());

            /// Inputs of at most this many words skip the indirect call (inline `Scalar`).
            const SMALL: usize = 1;

            const fn detect_ptr() -> *mut Table {
                ptr::addr_of!(DETECT).cast_mut()
            }

            /// The installed table (possibly `DETECT`).
            #[inline(always)]
            fn current() -> &'static Table {
                // SAFETY: `CURRENT` only ever holds the address of a `static` table
                // (`DETECT`, or one from `table`), valid for the whole program and never
                // written through.
                unsafe { &*CURRENT.load(Ordering::Relaxed) }
            }

            /// The installed table, detecting and installing the best one first if needed.
            #[inline]
            fn resolve() -> &'static Table {
                let t = current();
                if ptr::eq(t, &DETECT) {
                    detect()
                } else {
                    t
                }
            }

            /// Installs the best backend's table.
            #[cold]
            fn detect() -> &'static Table {
                let best = table(Backend::best()).unwrap_or(&scalar::TABLE);
                CURRENT.store(ptr::from_ref(best).cast_mut(), Ordering::Relaxed);
                best
            }

            pub(super) fn supports(b: Backend) -> bool {
                table(b).is_some()
            }

            pub(super) fn backend() -> Backend {
                resolve().backend
            }

            pub(super) fn force(b: Backend) -> Result<(), UnavailableBackend> {
                let table = table(b).ok_or(UnavailableBackend(b))?;
                CURRENT.store(ptr::from_ref(table).cast_mut(), Ordering::Relaxed);
                Ok(())
            }

            pub(super) fn reset() {
                CURRENT.store(detect_ptr(), Ordering::Relaxed);
            }

            /// Generates the detect table and the `Kernel` impl of `Dispatched`.
            macro_rules! dispatched_impl {
                (
                    plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
                    walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
                ) => {
                    /// The detect table's functions: resolve the choice, then forward.
                    mod detect_entry {
                        use super::*;

                        $(
                            pub(super) fn $op($($arg: $ty),*) -> $ret {
                                // SAFETY: `resolve` returns a table from `table`: its
                                // backend is available.
                                unsafe { (resolve().$op)($($arg),*) }
                            }
                        )*

                        $(
                            /// # Safety
                            ///
                            /// `from` is at most the walked length.
                            pub(super) unsafe fn $next(
                                $($warg: $wty,)*
                                from: usize,
                                out: &mut Batch,
                            ) {
                                // SAFETY: `resolve` returns a table from `table` (its
                                // backend is available); the caller guarantees `from`.
                                unsafe { (resolve().$next)($($warg,)* from, out) }
                            }
                        )*
                    }

                    /// The starting table. Its `backend` is never reported: `backend()`
                    /// resolves first.
                    static DETECT: Table = Table {
                        backend: Backend::Scalar,
                        $($op: detect_entry::$op,)*
                        $($next: detect_entry::$next,)*
                    };

                    impl Kernel for Dispatched {
                        /// The name of the backend the calls go to.
                        fn name(self) -> &'static str {
                            backend().name()
                        }

                        $(
                            #[inline]
                            fn $op(self, $($arg: $ty),*) -> $ret {
                                if $len <= SMALL {
                                    return Scalar.$op($($arg),*);
                                }
                                // SAFETY: the current table is `DETECT` or an available
                                // backend's (see `table`).
                                unsafe { (current().$op)($($arg),*) }
                            }
                        )*

                        $(
                            #[inline]
                            fn $walk(
                                self,
                                $($warg: $wty,)*
                                base: usize,
                                visit: &mut BitVisitor<'_>,
                            ) -> ControlFlow<()> {
                                if $wlen <= SMALL {
                                    return Scalar.$walk($($warg,)* base, visit);
                                }
                                let next = current().$next;
                                visit_batches(
                                    // SAFETY: the table is `DETECT` or an available
                                    // backend's, and `visit_batches` passes `from <=` the
                                    // walked length.
                                    |from, out| unsafe { next($($warg,)* from, out) },
                                    base,
                                    visit,
                                )
                            }

                            #[inline]
                            fn $wordwalk(
                                self,
                                $($warg: $wty,)*
                                visit: &mut WordVisitor<'_>,
                            ) -> ControlFlow<()> {
                                if $wlen <= SMALL {
                                    return Scalar.$wordwalk($($warg,)* visit);
                                }
                                let next = current().$next;
                                visit_word_batches(
                                    // SAFETY: the table is `DETECT` or an available
                                    // backend's, and `visit_word_batches` passes `from <=`
                                    // the walked length.
                                    |from, out| unsafe { next($($warg,)* from, out) },
                                    visit,
                                )
                            }
                        )*
                    }
                };
            }

            kernel_operations!(dispatched_impl! {});
        }
    } else {
        /// `Dispatched` on a target without a SIMD backend: `Scalar`, called directly.
        mod imp {
            use core::ops::ControlFlow;

            use slicemask::kernel::{BitVisitor, WordVisitor};
            use slicemask::{Kernel, Scalar};

            use crate::backend::{Backend, UnavailableBackend};
            use crate::operations::kernel_operations;

            use super::Dispatched;

            pub(super) fn supports(b: Backend) -> bool {
                b == Backend::Scalar
            }

            pub(super) fn backend() -> Backend {
                Backend::Scalar
            }

            pub(super) fn force(b: Backend) -> Result<(), UnavailableBackend> {
                if supports(b) {
                    Ok(())
                } else {
                    Err(UnavailableBackend(b))
                }
            }

            pub(super) fn reset() {}

            /// Generates the `Kernel` impl of `Dispatched` as direct `Scalar` calls.
            macro_rules! dispatched_impl {
                (
                    plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
                    walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
                ) => {
                    impl Kernel for Dispatched {
                        #[inline]
                        fn name(self) -> &'static str {
                            Scalar.name()
                        }

                        $(
                            #[inline]
                            fn $op(self, $($arg: $ty),*) -> $ret {
                                Scalar.$op($($arg),*)
                            }
                        )*

                        $(
                            #[inline]
                            fn $walk(
                                self,
                                $($warg: $wty,)*
                                base: usize,
                                visit: &mut BitVisitor<'_>,
                            ) -> ControlFlow<()> {
                                Scalar.$walk($($warg,)* base, visit)
                            }

                            #[inline]
                            fn $wordwalk(
                                self,
                                $($warg: $wty,)*
                                visit: &mut WordVisitor<'_>,
                            ) -> ControlFlow<()> {
                                Scalar.$wordwalk($($warg,)* visit)
                            }
                        )*
                    }
                };
            }

            kernel_operations!(dispatched_impl! {});
        }
    }
}
