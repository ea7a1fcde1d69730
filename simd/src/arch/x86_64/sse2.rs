//! The `Sse2` backend: 128-bit registers, two words each.
//!
//! SSE2 has no byte shuffle (that is SSSE3), so popcount uses the SWAR bit tricks on the
//! whole register and then `psadbw` to add the bytes of each word.

use core::arch::x86_64::{
    __m128i, _mm_add_epi64, _mm_add_epi8, _mm_and_si128, _mm_andnot_si128, _mm_cmpeq_epi8,
    _mm_loadu_si128, _mm_movemask_epi8, _mm_or_si128, _mm_sad_epu8, _mm_set1_epi8,
    _mm_setzero_si128, _mm_srli_epi64, _mm_storeu_si128, _mm_sub_epi8,
};

use super::detect;
use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The SSE2 backend. Holding a value proves the CPU has SSE2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sse2(());

impl Sse2 {
    /// The SSE2 backend, or `None` if the CPU lacks SSE2 (no x86_64 CPU does).
    #[inline]
    pub fn new() -> Option<Self> {
        // SAFETY: the CPU has SSE2, just checked.
        detect::sse2().then(|| unsafe { Self::new_unchecked() })
    }

    /// The SSE2 backend, without checking the CPU.
    ///
    /// # Safety
    ///
    /// The CPU must support SSE2.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Sse2(())
    }
}

/// The set bits of every byte, in that byte (0..=8).
///
/// # Safety
///
/// The CPU must support SSE2.
#[inline(always)]
unsafe fn byte_counts(v: __m128i) -> __m128i {
    // SAFETY: the caller vouches for SSE2; these intrinsics need nothing else.
    unsafe {
        let m1 = _mm_set1_epi8(0x55);
        let m2 = _mm_set1_epi8(0x33);
        let m4 = _mm_set1_epi8(0x0f);
        let v = _mm_sub_epi8(v, _mm_and_si128(_mm_srli_epi64::<1>(v), m1));
        let v = _mm_add_epi8(
            _mm_and_si128(v, m2),
            _mm_and_si128(_mm_srli_epi64::<2>(v), m2),
        );
        _mm_and_si128(_mm_add_epi8(v, _mm_srli_epi64::<4>(v)), m4)
    }
}

impl Vector for __m128i {
    const LANES: usize = 2;
    type Count = __m128i;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 16 readable bytes at `ptr` and SSE2; the load is
        // unaligned.
        unsafe { _mm_loadu_si128(ptr.cast()) }
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 16 writable bytes at `ptr` and SSE2; the store is
        // unaligned.
        unsafe { _mm_storeu_si128(ptr.cast(), self) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for SSE2.
        unsafe { _mm_and_si128(self, rhs) }
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for SSE2. `andnot(a, b)` is `!a & b`.
        unsafe { _mm_andnot_si128(rhs, self) }
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for SSE2.
        unsafe { _mm_or_si128(self, rhs) }
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        // SAFETY: the caller vouches for SSE2 (no `ptest` before SSE4.1).
        unsafe { _mm_movemask_epi8(_mm_cmpeq_epi8(self, _mm_setzero_si128())) == 0xffff }
    }

    #[inline(always)]
    unsafe fn count_new() -> __m128i {
        // SAFETY: the caller vouches for SSE2.
        unsafe { _mm_setzero_si128() }
    }

    #[inline(always)]
    unsafe fn count_add(acc: __m128i, v: Self) -> __m128i {
        // SAFETY: the caller vouches for SSE2.
        unsafe { _mm_add_epi64(acc, _mm_sad_epu8(byte_counts(v), _mm_setzero_si128())) }
    }

    #[inline(always)]
    unsafe fn count_add4(acc: __m128i, a: Self, b: Self, c: Self, d: Self) -> __m128i {
        // SAFETY: the caller vouches for SSE2. Four byte counts of at most 8 add up to at
        // most 32 per byte, so one `psadbw` serves all four.
        unsafe {
            let ab = _mm_add_epi8(byte_counts(a), byte_counts(b));
            let cd = _mm_add_epi8(byte_counts(c), byte_counts(d));
            let bytes = _mm_add_epi8(ab, cd);
            _mm_add_epi64(acc, _mm_sad_epu8(bytes, _mm_setzero_si128()))
        }
    }

    #[inline(always)]
    unsafe fn count_total(acc: __m128i) -> u64 {
        // SAFETY: both types are 16 bytes of plain integers; every bit pattern is valid.
        let [a, b] = unsafe { core::mem::transmute::<__m128i, [u64; 2]>(acc) };
        a + b
    }
}

backend_kernel! {
    kernel: Sse2,
    vector: __m128i,
    backend: Sse2,
    entry_attr: target_feature(enable = "sse2"),
}
