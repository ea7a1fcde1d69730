//! The `Avx512` backend: 512-bit registers, eight words each.
//!
//! Popcount is one instruction per register (`vpopcntq`, from AVX512_VPOPCNTDQ), so the
//! backend requires that extension besides AVX512F and AVX512BW; CPUs with F/BW but not
//! VPOPCNTDQ (Skylake-X, Cascade Lake) get the AVX2 backend instead.

use core::arch::x86_64::{
    __m512i, _mm512_add_epi64, _mm512_and_si512, _mm512_andnot_si512, _mm512_loadu_si512,
    _mm512_or_si512, _mm512_popcnt_epi64, _mm512_reduce_add_epi64, _mm512_setzero_si512,
    _mm512_storeu_si512, _mm512_test_epi64_mask,
};

use super::detect;
use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The AVX-512 backend. Holding a value proves the CPU has AVX512F, AVX512BW,
/// AVX512_VPOPCNTDQ and POPCNT, and the OS saves the opmask and ZMM registers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx512(());

impl Avx512 {
    /// The AVX-512 backend, or `None` if the CPU (or OS) lacks any of its features.
    #[inline]
    pub fn new() -> Option<Self> {
        // SAFETY: the CPU has every feature the backend needs, just checked.
        detect::avx512().then(|| unsafe { Self::new_unchecked() })
    }

    /// The AVX-512 backend, without checking the CPU.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX512F, AVX512BW, AVX512_VPOPCNTDQ and POPCNT, and the OS
    /// must save opmask and ZMM state.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Avx512(())
    }
}

impl Vector for __m512i {
    const LANES: usize = 8;
    type Count = __m512i;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 64 readable bytes at `ptr` and AVX512F; the load is
        // unaligned.
        unsafe { _mm512_loadu_si512(ptr.cast()) }
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 64 writable bytes at `ptr` and AVX512F; the store is
        // unaligned.
        unsafe { _mm512_storeu_si512(ptr.cast(), self) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX512F.
        unsafe { _mm512_and_si512(self, rhs) }
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX512F. `andnot(a, b)` is `!a & b`.
        unsafe { _mm512_andnot_si512(rhs, self) }
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX512F.
        unsafe { _mm512_or_si512(self, rhs) }
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        // SAFETY: the caller vouches for AVX512F (`vptestmq` into a mask register).
        unsafe { _mm512_test_epi64_mask(self, self) == 0 }
    }

    #[inline(always)]
    unsafe fn count_new() -> __m512i {
        // SAFETY: the caller vouches for AVX512F.
        unsafe { _mm512_setzero_si512() }
    }

    #[inline(always)]
    unsafe fn count_add(acc: __m512i, v: Self) -> __m512i {
        // SAFETY: the caller vouches for AVX512F and AVX512_VPOPCNTDQ.
        unsafe { _mm512_add_epi64(acc, _mm512_popcnt_epi64(v)) }
    }

    #[inline(always)]
    unsafe fn count_add4(acc: __m512i, a: Self, b: Self, c: Self, d: Self) -> __m512i {
        // SAFETY: the caller vouches for AVX512F and AVX512_VPOPCNTDQ. Summed as a tree,
        // so the four popcounts do not wait on one another.
        unsafe {
            let ab = _mm512_add_epi64(_mm512_popcnt_epi64(a), _mm512_popcnt_epi64(b));
            let cd = _mm512_add_epi64(_mm512_popcnt_epi64(c), _mm512_popcnt_epi64(d));
            _mm512_add_epi64(acc, _mm512_add_epi64(ab, cd))
        }
    }

    #[inline(always)]
    unsafe fn count_total(acc: __m512i) -> u64 {
        // SAFETY: the caller vouches for AVX512F. The lanes hold bit counts, far below
        // `i64::MAX`, so the signed sum converts losslessly.
        unsafe { _mm512_reduce_add_epi64(acc) as u64 }
    }
}

backend_kernel! {
    kernel: Avx512,
    vector: __m512i,
    backend: Avx512,
    entry_attr: target_feature(enable = "avx512f,avx512bw,avx512vpopcntdq,popcnt"),
}
