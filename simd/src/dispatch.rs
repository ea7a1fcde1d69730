//! Choosing a backend at run time.
//!
//! - [`Backend`] names every backend, says whether this CPU can run it, and picks the best.
//! - [`AnyKernel`] holds one concrete backend chosen at run time (a `match` per call), so
//!   code and tests can treat every backend through one type.
//! - [`Dispatched`] is a zero-sized kernel that jumps through a self-replacing table: a
//!   `static AtomicPtr` starts at a *detect* table whose functions pick the best backend,
//!   install its table, and forward the call; later calls load the pointer and jump.
//!   [`Dispatched::force`] and [`Dispatched::reset`] change the choice for the process.

use core::fmt;
use core::ops::ControlFlow;
use core::ptr;
use core::sync::atomic::{AtomicPtr, Ordering};

use slicemask::kernel::{common_len, BitVisitor};
use slicemask::{Kernel, Scalar};

#[cfg(target_arch = "aarch64")]
use crate::arch::aarch64::{neon, Neon};
use crate::arch::portable::{self, Portable};
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
use crate::arch::wasm32::{simd128, Simd128};
#[cfg(target_arch = "x86_64")]
use crate::arch::x86_64::{avx2, avx512, sse2, Avx2, Avx512, Sse2};
use crate::generic::{self, visit_batches, Batch};

/// Every backend of this crate, whether or not this build or CPU has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Backend {
    /// [`Scalar`]: plain Rust, the reference.
    Scalar,
    /// [`Portable`]: `wide::u64x4`, on every target.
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

    /// The short lower-case name, as [`Kernel::name`] reports it.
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

    /// Whether this build and this CPU can run the backend.
    #[inline]
    pub fn is_available(self) -> bool {
        self.table().is_some()
    }

    /// Every backend this build and CPU can run, in [`Backend::ALL`] order.
    pub fn available() -> impl Iterator<Item = Backend> {
        Backend::ALL.into_iter().filter(|b| b.is_available())
    }

    /// The backend [`Dispatched`] picks on its own: the fastest available one, or
    /// `Scalar` with the `force-scalar` feature.
    pub fn best() -> Backend {
        if cfg!(feature = "force-scalar") {
            return Backend::Scalar;
        }
        Backend::PREFERENCE
            .into_iter()
            .find(|b| b.is_available())
            .unwrap_or(Backend::Scalar)
    }

    /// The backend's dispatch table, if this build and CPU can run it. The one place that
    /// decides availability: the tables of absent backends are unreachable from here.
    fn table(self) -> Option<&'static Table> {
        #[allow(unreachable_patterns)] // no target has every backend
        match self {
            Backend::Scalar => Some(&SCALAR),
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
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of [`Dispatched::force`]: this build or CPU cannot run the backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnavailableBackend(pub Backend);

impl fmt::Display for UnavailableBackend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the `{}` backend is not available on this build or CPU",
            self.0
        )
    }
}

impl core::error::Error for UnavailableBackend {}

// ---------------------------------------------------------------------------------------
// AnyKernel

/// One concrete backend chosen at run time; every call is a `match` on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnyKernel {
    /// [`Scalar`].
    Scalar(Scalar),
    /// [`Portable`].
    Portable(Portable),
    /// [`Sse2`].
    #[cfg(target_arch = "x86_64")]
    Sse2(Sse2),
    /// [`Avx2`].
    #[cfg(target_arch = "x86_64")]
    Avx2(Avx2),
    /// [`Avx512`].
    #[cfg(target_arch = "x86_64")]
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
            #[cfg(target_arch = "x86_64")]
            Backend::Sse2 => Sse2::new().map(AnyKernel::Sse2),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => Avx2::new().map(AnyKernel::Avx2),
            #[cfg(target_arch = "x86_64")]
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
            #[cfg(target_arch = "x86_64")]
            AnyKernel::Sse2(_) => Backend::Sse2,
            #[cfg(target_arch = "x86_64")]
            AnyKernel::Avx2(_) => Backend::Avx2,
            #[cfg(target_arch = "x86_64")]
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
            #[cfg(target_arch = "x86_64")]
            AnyKernel::Sse2($k) => $body,
            #[cfg(target_arch = "x86_64")]
            AnyKernel::Avx2($k) => $body,
            #[cfg(target_arch = "x86_64")]
            AnyKernel::Avx512($k) => $body,
            #[cfg(target_arch = "aarch64")]
            AnyKernel::Neon($k) => $body,
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            AnyKernel::Simd128($k) => $body,
        }
    };
}

impl Kernel for AnyKernel {
    #[inline]
    fn name(self) -> &'static str {
        self.backend().name()
    }

    #[inline]
    fn and_into(self, dst: &mut [u64], src: &[u64]) {
        with_kernel!(self, |k| k.and_into(dst, src))
    }

    #[inline]
    fn and_not_into(self, dst: &mut [u64], src: &[u64]) {
        with_kernel!(self, |k| k.and_not_into(dst, src))
    }

    #[inline]
    fn or_into(self, dst: &mut [u64], src: &[u64]) {
        with_kernel!(self, |k| k.or_into(dst, src))
    }

    #[inline]
    fn popcount(self, words: &[u64]) -> u64 {
        with_kernel!(self, |k| k.popcount(words))
    }

    #[inline]
    fn any(self, words: &[u64]) -> bool {
        with_kernel!(self, |k| k.any(words))
    }

    #[inline]
    fn for_each_set_bit(
        self,
        words: &[u64],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        with_kernel!(self, |k| k.for_each_set_bit(words, base, visit))
    }

    #[inline]
    fn and_many_into(self, dst: &mut [u64], srcs: &[&[u64]]) {
        with_kernel!(self, |k| k.and_many_into(dst, srcs))
    }

    #[inline]
    fn and_many_count(self, srcs: &[&[u64]]) -> u64 {
        with_kernel!(self, |k| k.and_many_count(srcs))
    }

    #[inline]
    fn and_many_any(self, srcs: &[&[u64]]) -> bool {
        with_kernel!(self, |k| k.and_many_any(srcs))
    }

    #[inline]
    fn and_many_for_each(
        self,
        srcs: &[&[u64]],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        with_kernel!(self, |k| k.and_many_for_each(srcs, base, visit))
    }
}

// ---------------------------------------------------------------------------------------
// Dispatched

/// One backend's functions, one per [`Kernel`] method.
///
/// The pointers are `unsafe fn` because a SIMD backend's entry points need its CPU
/// features. A table is only reached through [`Backend::table`], which checks
/// availability first, so calling through a reachable table is sound.
pub(crate) struct Table {
    /// Whose table this is.
    pub(crate) backend: Backend,
    pub(crate) and_into: unsafe fn(&mut [u64], &[u64]),
    pub(crate) and_not_into: unsafe fn(&mut [u64], &[u64]),
    pub(crate) or_into: unsafe fn(&mut [u64], &[u64]),
    pub(crate) popcount: unsafe fn(&[u64]) -> u64,
    pub(crate) any: unsafe fn(&[u64]) -> bool,
    /// The next non-zero words of one slice (the walk is inlined at the caller).
    pub(crate) next_nonzero: unsafe fn(&[u64], usize, &mut Batch),
    pub(crate) and_many_into: unsafe fn(&mut [u64], &[&[u64]]),
    pub(crate) and_many_count: unsafe fn(&[&[u64]]) -> u64,
    pub(crate) and_many_any: unsafe fn(&[&[u64]]) -> bool,
    /// The next non-zero words of an AND (the walk is inlined at the caller).
    pub(crate) and_many_next: unsafe fn(&[&[u64]], usize, &mut Batch),
}

/// The scalar table (safe functions, needing nothing).
static SCALAR: Table = Table {
    backend: Backend::Scalar,
    and_into: |d, s| Scalar.and_into(d, s),
    and_not_into: |d, s| Scalar.and_not_into(d, s),
    or_into: |d, s| Scalar.or_into(d, s),
    popcount: |w| Scalar.popcount(w),
    any: |w| Scalar.any(w),
    // SAFETY: `u64` needs no CPU feature; the caller passes `from <= w.len()`.
    next_nonzero: |w, from, out| unsafe { generic::next_nonzero::<u64>(w, from, out) },
    and_many_into: |d, s| Scalar.and_many_into(d, s),
    and_many_count: |s| Scalar.and_many_count(s),
    and_many_any: |s| Scalar.and_many_any(s),
    // SAFETY: `u64` needs no CPU feature; the caller passes `from <= common_len(s)`.
    and_many_next: |s, from, out| unsafe { generic::and_many_next::<u64>(s, from, out) },
};

/// The starting table: each function resolves the choice, then forwards the call.
/// Its functions are safe; `backend` is never reported (see [`resolve`]).
static DETECT: Table = Table {
    backend: Backend::Scalar,
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_into: |d, s| unsafe { (resolve().and_into)(d, s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_not_into: |d, s| unsafe { (resolve().and_not_into)(d, s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    or_into: |d, s| unsafe { (resolve().or_into)(d, s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    popcount: |w| unsafe { (resolve().popcount)(w) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    any: |w| unsafe { (resolve().any)(w) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    next_nonzero: |w, from, out| unsafe { (resolve().next_nonzero)(w, from, out) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_many_into: |d, s| unsafe { (resolve().and_many_into)(d, s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_many_count: |s| unsafe { (resolve().and_many_count)(s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_many_any: |s| unsafe { (resolve().and_many_any)(s) },
    // SAFETY: `resolve` returns a table from `Backend::table`: its backend is available.
    and_many_next: |s, from, out| unsafe { (resolve().and_many_next)(s, from, out) },
};

/// The table calls go through: `&DETECT` or a table from [`Backend::table`].
static CURRENT: AtomicPtr<Table> = AtomicPtr::new(ptr::addr_of!(DETECT).cast_mut());

/// Inputs of at most this many words skip the indirect call (inline [`Scalar`]).
const SMALL: usize = 1;

#[inline(always)]
fn detect_ptr() -> *mut Table {
    ptr::addr_of!(DETECT).cast_mut()
}

/// The installed table (possibly `DETECT`).
#[inline(always)]
fn current() -> &'static Table {
    // SAFETY: `CURRENT` only ever holds the address of a `static` table (`DETECT`, or one
    // from `Backend::table`), valid for the whole program and never written through.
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

/// Installs the best backend's table, unless another thread installed one meanwhile.
#[cold]
fn detect() -> &'static Table {
    let best = Backend::best().table().unwrap_or(&SCALAR);
    let new = ptr::from_ref(best).cast_mut();
    match CURRENT.compare_exchange(detect_ptr(), new, Ordering::Relaxed, Ordering::Relaxed) {
        Ok(_) => best,
        // SAFETY: as in `current`: the value is the address of a static table, and not
        // `DETECT` (the exchange failed because it differed from it).
        Err(other) => unsafe { &*other },
    }
}

/// The kernel that dispatches at run time to the best backend (or the forced one).
///
/// Zero-sized and `Copy`; all values share one process-wide choice. The first call of
/// any method detects the CPU; later calls cost one atomic load and an indirect call.
/// Inputs of one word or less run inline in [`Scalar`] (same result, no jump).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dispatched;

impl Dispatched {
    /// The backend the calls go to (detecting it now if no call did yet).
    pub fn backend() -> Backend {
        resolve().backend
    }

    /// Sends every later call to `b`, for the whole process.
    ///
    /// # Errors
    ///
    /// [`UnavailableBackend`] if this build or CPU cannot run `b`; the choice is then
    /// unchanged.
    pub fn force(b: Backend) -> Result<(), UnavailableBackend> {
        let table = b.table().ok_or(UnavailableBackend(b))?;
        CURRENT.store(ptr::from_ref(table).cast_mut(), Ordering::Relaxed);
        Ok(())
    }

    /// Returns to the automatic choice ([`Backend::best`]), detected again on the next
    /// call.
    pub fn reset() {
        CURRENT.store(detect_ptr(), Ordering::Relaxed);
    }
}

impl Kernel for Dispatched {
    /// The name of the backend the calls go to.
    fn name(self) -> &'static str {
        Dispatched::backend().name()
    }

    #[inline]
    fn and_into(self, dst: &mut [u64], src: &[u64]) {
        if dst.len().min(src.len()) <= SMALL {
            return Scalar.and_into(dst, src);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().and_into)(dst, src) }
    }

    #[inline]
    fn and_not_into(self, dst: &mut [u64], src: &[u64]) {
        if dst.len().min(src.len()) <= SMALL {
            return Scalar.and_not_into(dst, src);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().and_not_into)(dst, src) }
    }

    #[inline]
    fn or_into(self, dst: &mut [u64], src: &[u64]) {
        if dst.len().min(src.len()) <= SMALL {
            return Scalar.or_into(dst, src);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().or_into)(dst, src) }
    }

    #[inline]
    fn popcount(self, words: &[u64]) -> u64 {
        if words.len() <= SMALL {
            return Scalar.popcount(words);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().popcount)(words) }
    }

    #[inline]
    fn any(self, words: &[u64]) -> bool {
        if words.len() <= SMALL {
            return Scalar.any(words);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().any)(words) }
    }

    #[inline]
    fn for_each_set_bit(
        self,
        words: &[u64],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        if words.len() <= SMALL {
            return Scalar.for_each_set_bit(words, base, visit);
        }
        let next = current().next_nonzero;
        visit_batches(
            // SAFETY: the table is `DETECT` or an available backend's (see `Table`), and
            // `visit_batches` passes `from <= words.len()`.
            |from, out| unsafe { next(words, from, out) },
            base,
            visit,
        )
    }

    #[inline]
    fn and_many_into(self, dst: &mut [u64], srcs: &[&[u64]]) {
        if dst.len().min(common_len(srcs)) <= SMALL {
            return Scalar.and_many_into(dst, srcs);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().and_many_into)(dst, srcs) }
    }

    #[inline]
    fn and_many_count(self, srcs: &[&[u64]]) -> u64 {
        if common_len(srcs) <= SMALL {
            return Scalar.and_many_count(srcs);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().and_many_count)(srcs) }
    }

    #[inline]
    fn and_many_any(self, srcs: &[&[u64]]) -> bool {
        if common_len(srcs) <= SMALL {
            return Scalar.and_many_any(srcs);
        }
        // SAFETY: the current table is `DETECT` or an available backend's (see `Table`).
        unsafe { (current().and_many_any)(srcs) }
    }

    #[inline]
    fn and_many_for_each(
        self,
        srcs: &[&[u64]],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        if common_len(srcs) <= SMALL {
            return Scalar.and_many_for_each(srcs, base, visit);
        }
        let next = current().and_many_next;
        visit_batches(
            // SAFETY: the table is `DETECT` or an available backend's (see `Table`), and
            // `visit_batches` passes `from <= common_len(srcs)`.
            |from, out| unsafe { next(srcs, from, out) },
            base,
            visit,
        )
    }
}
