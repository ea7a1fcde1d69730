//! The `Neon` backend: 128-bit registers, two words each.
//!
//! Popcount counts the bits of each byte with `cnt` (`vcntq_u8`), then widens with the
//! pairwise adds `vpaddlq_u8` / `vpaddlq_u16` and accumulates into 64-bit lanes with
//! `vpadalq_u32`.

use core::arch::aarch64::{
    uint64x2_t, uint8x16_t, vaddq_u8, vaddvq_u64, vandq_u64, vbicq_u64, vcntq_u8, vdupq_n_u64,
    vld1q_u64, vmaxvq_u32, vorrq_u64, vpadalq_u32, vpaddlq_u16, vpaddlq_u8, vreinterpretq_u32_u64,
    vreinterpretq_u8_u64, vst1q_u64,
};

use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The NEON backend. Holding a value proves the CPU has NEON.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Neon(());

impl Neon {
    /// The NEON backend, or `None` if the CPU lacks NEON.
    #[inline]
    pub fn new() -> Option<Self> {
        // SAFETY: the CPU has NEON, just checked.
        has_neon().then(|| unsafe { Self::new_unchecked() })
    }

    /// The NEON backend, without checking the CPU.
    ///
    /// # Safety
    ///
    /// The CPU must support NEON.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Neon(())
    }
}

cfg_if::cfg_if! {
    if #[cfg(feature = "std")] {
        /// Whether the CPU has NEON, asked at run time.
        #[inline]
        fn has_neon() -> bool {
            std::arch::is_aarch64_feature_detected!("neon")
        }
    } else {
        /// Whether the build targets NEON (no run-time detection without `std`).
        #[inline]
        fn has_neon() -> bool {
            cfg!(target_feature = "neon")
        }
    }
}

/// The set bits of every byte of `v`.
///
/// # Safety
///
/// The CPU must support NEON.
#[inline(always)]
unsafe fn byte_counts(v: uint64x2_t) -> uint8x16_t {
    // SAFETY: the caller vouches for NEON.
    unsafe { vcntq_u8(vreinterpretq_u8_u64(v)) }
}

/// Adds the byte sums of `bytes` (each at most 255) to the 64-bit lanes of `acc`.
///
/// # Safety
///
/// The CPU must support NEON.
#[inline(always)]
unsafe fn add_bytes(acc: uint64x2_t, bytes: uint8x16_t) -> uint64x2_t {
    // SAFETY: the caller vouches for NEON.
    unsafe { vpadalq_u32(acc, vpaddlq_u16(vpaddlq_u8(bytes))) }
}

impl Vector for uint64x2_t {
    const LANES: usize = 2;
    type Count = uint64x2_t;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 2 readable words at `ptr` and NEON; `ld1` needs
        // only `u64` alignment.
        unsafe { vld1q_u64(ptr) }
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 2 writable words at `ptr` and NEON.
        unsafe { vst1q_u64(ptr, self) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for NEON.
        unsafe { vandq_u64(self, rhs) }
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for NEON. `bic(a, b)` is `a & !b`.
        unsafe { vbicq_u64(self, rhs) }
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        // SAFETY: the caller vouches for NEON.
        unsafe { vorrq_u64(self, rhs) }
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        // SAFETY: the caller vouches for NEON.
        unsafe { vmaxvq_u32(vreinterpretq_u32_u64(self)) == 0 }
    }

    #[inline(always)]
    unsafe fn count_new() -> uint64x2_t {
        // SAFETY: the caller vouches for NEON.
        unsafe { vdupq_n_u64(0) }
    }

    #[inline(always)]
    unsafe fn count_add(acc: uint64x2_t, v: Self) -> uint64x2_t {
        // SAFETY: the caller vouches for NEON.
        unsafe { add_bytes(acc, byte_counts(v)) }
    }

    #[inline(always)]
    unsafe fn count_add4(acc: uint64x2_t, a: Self, b: Self, c: Self, d: Self) -> uint64x2_t {
        // SAFETY: the caller vouches for NEON. Four byte counts of at most 8 add up to at
        // most 32 per byte, so one widening chain serves all four.
        unsafe {
            let ab = vaddq_u8(byte_counts(a), byte_counts(b));
            let cd = vaddq_u8(byte_counts(c), byte_counts(d));
            add_bytes(acc, vaddq_u8(ab, cd))
        }
    }

    #[inline(always)]
    unsafe fn count_total(acc: uint64x2_t) -> u64 {
        // SAFETY: the caller vouches for NEON.
        unsafe { vaddvq_u64(acc) }
    }
}

backend_kernel! {
    kernel: Neon,
    vector: uint64x2_t,
    backend: Neon,
    entry_attr: target_feature(enable = "neon"),
}
