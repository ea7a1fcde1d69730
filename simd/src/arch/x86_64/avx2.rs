//! The `Avx2` backend: 256-bit registers, four words each.
//!
//! Popcount looks up each nibble in a 16-entry table with `vpshufb`, adds the two nibble
//! counts per byte, and sums the bytes of each word with `vpsadbw` (Muła's method). The
//! backend also requires POPCNT, which every AVX2 CPU has, for the scalar tails.

use core::arch::x86_64::{
    __m256i, _mm256_add_epi64, _mm256_add_epi8, _mm256_and_si256, _mm256_andnot_si256,
    _mm256_loadu_si256, _mm256_or_si256, _mm256_sad_epu8, _mm256_set1_epi8, _mm256_setr_epi8,
    _mm256_setzero_si256, _mm256_shuffle_epi8, _mm256_srli_epi16, _mm256_storeu_si256,
    _mm256_testz_si256,
};

use super::detect;
use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The AVX2 backend. Holding a value proves the CPU has AVX2 and POPCNT and the OS saves
/// the YMM registers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx2(());

impl Avx2 {
    /// The AVX2 backend, or `None` if the CPU (or OS) lacks AVX2 or POPCNT.
    #[inline]
    pub fn new() -> Option<Self> {
        // SAFETY: the CPU has AVX2 and POPCNT, just checked.
        detect::avx2().then(|| unsafe { Self::new_unchecked() })
    }

    /// The AVX2 backend, without checking the CPU.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and POPCNT, and the OS must save YMM state.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Avx2(())
    }
}

/// The set bits of every byte, in that byte (0..=8).
///
/// # Safety
///
/// The CPU must support AVX2.
#[inline(always)]
unsafe fn byte_counts(v: __m256i) -> __m256i {
    // SAFETY: the caller vouches for AVX2; these intrinsics need nothing else.
    unsafe {
        #[rustfmt::skip]
        let table = _mm256_setr_epi8(
            0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4,
            0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4,
        );
        let low = _mm256_set1_epi8(0x0f);
        let lo = _mm256_and_si256(v, low);
        let hi = _mm256_and_si256(_mm256_srli_epi16::<4>(v), low);
        _mm256_add_epi8(
            _mm256_shuffle_epi8(table, lo),
            _mm256_shuffle_epi8(table, hi),
        )
    }
}

impl Vector for __m256i {
    const LANES: usize = 4;
    type Count = __m256i;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 32 readable bytes at `ptr` and AVX2; the load is
        // unaligned.
        unsafe { _mm256_loadu_si256(ptr.cast()) }
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 32 writable bytes at `ptr` and AVX2; the store is
        // unaligned.
        unsafe { _mm256_storeu_si256(ptr.cast(), self) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX2.
        unsafe { _mm256_and_si256(self, rhs) }
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX2. `andnot(a, b)` is `!a & b`.
        unsafe { _mm256_andnot_si256(rhs, self) }
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for AVX2.
        unsafe { _mm256_or_si256(self, rhs) }
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        // SAFETY: the caller vouches for AVX2 (which includes AVX's `vptest`).
        unsafe { _mm256_testz_si256(self, self) == 1 }
    }

    #[inline(always)]
    unsafe fn count_new() -> __m256i {
        // SAFETY: the caller vouches for AVX2.
        unsafe { _mm256_setzero_si256() }
    }

    #[inline(always)]
    unsafe fn count_add(acc: __m256i, v: Self) -> __m256i {
        // SAFETY: the caller vouches for AVX2.
        unsafe { _mm256_add_epi64(acc, _mm256_sad_epu8(byte_counts(v), _mm256_setzero_si256())) }
    }

    #[inline(always)]
    unsafe fn count_add4(acc: __m256i, a: Self, b: Self, c: Self, d: Self) -> __m256i {
        // SAFETY: the caller vouches for AVX2. Four byte counts of at most 8 add up to at
        // most 32 per byte, so one `vpsadbw` serves all four.
        unsafe {
            let ab = _mm256_add_epi8(byte_counts(a), byte_counts(b));
            let cd = _mm256_add_epi8(byte_counts(c), byte_counts(d));
            let bytes = _mm256_add_epi8(ab, cd);
            _mm256_add_epi64(acc, _mm256_sad_epu8(bytes, _mm256_setzero_si256()))
        }
    }

    #[inline(always)]
    unsafe fn count_total(acc: __m256i) -> u64 {
        // SAFETY: both types are 32 bytes of plain integers; every bit pattern is valid.
        let [a, b, c, d] = unsafe { core::mem::transmute::<__m256i, [u64; 4]>(acc) };
        (a + b) + (c + d)
    }
}

backend_kernel! {
    kernel: Avx2,
    vector: __m256i,
    backend: Avx2,
    entry_attr: target_feature(enable = "avx2,popcnt"),
}
