//! The `Simd128` backend: 128-bit `v128` registers, two words each.
//!
//! Only built with `target_feature = "simd128"`, so every instruction used here is valid in
//! the module being built. Popcount uses `i8x16.popcnt` and the pairwise widening adds.

use core::arch::wasm32::{
    i64x2_add, i8x16_add, i8x16_popcnt, u16x8_extadd_pairwise_u8x16, u32x4_extadd_pairwise_u16x8,
    u64x2_extend_high_u32x4, u64x2_extend_low_u32x4, u64x2_extract_lane, u64x2_splat, v128,
    v128_and, v128_andnot, v128_any_true, v128_load, v128_or, v128_store,
};

use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The simd128 backend. The build enables simd128, so every value is valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Simd128(());

impl Simd128 {
    /// The simd128 backend; `Some` whenever it is compiled (simd128 is a compile-time
    /// choice on wasm).
    #[inline]
    pub fn new() -> Option<Self> {
        // SAFETY: this module exists only when the build targets simd128.
        Some(unsafe { Self::new_unchecked() })
    }

    /// The simd128 backend.
    ///
    /// # Safety
    ///
    /// The engine must support simd128; it does whenever the module validated, since the
    /// build enables simd128.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Simd128(())
    }
}

/// Adds the byte sums of `bytes` (each at most 255) to the 64-bit lanes of `acc`.
#[inline(always)]
fn add_bytes(acc: v128, bytes: v128) -> v128 {
    let quads = u32x4_extadd_pairwise_u16x8(u16x8_extadd_pairwise_u8x16(bytes));
    let pairs = i64x2_add(
        u64x2_extend_low_u32x4(quads),
        u64x2_extend_high_u32x4(quads),
    );
    i64x2_add(acc, pairs)
}

impl Vector for v128 {
    const LANES: usize = 2;
    type Count = v128;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 16 readable bytes at `ptr`; `v128_load` has no
        // alignment requirement.
        unsafe { v128_load(ptr.cast()) }
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 16 writable bytes at `ptr`; no alignment needed.
        unsafe { v128_store(ptr.cast(), self) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        v128_and(self, rhs)
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        // `v128_andnot(a, b)` is `a & !b`.
        v128_andnot(self, rhs)
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        v128_or(self, rhs)
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        !v128_any_true(self)
    }

    #[inline(always)]
    unsafe fn count_new() -> v128 {
        u64x2_splat(0)
    }

    #[inline(always)]
    unsafe fn count_add(acc: v128, v: Self) -> v128 {
        add_bytes(acc, i8x16_popcnt(v))
    }

    #[inline(always)]
    unsafe fn count_add4(acc: v128, a: Self, b: Self, c: Self, d: Self) -> v128 {
        // Four byte counts of at most 8 add up to at most 32 per byte: widen once.
        let ab = i8x16_add(i8x16_popcnt(a), i8x16_popcnt(b));
        let cd = i8x16_add(i8x16_popcnt(c), i8x16_popcnt(d));
        add_bytes(acc, i8x16_add(ab, cd))
    }

    #[inline(always)]
    unsafe fn count_total(acc: v128) -> u64 {
        u64x2_extract_lane::<0>(acc) + u64x2_extract_lane::<1>(acc)
    }
}

backend_kernel! {
    kernel: Simd128,
    vector: v128,
    backend: Simd128,
    entry_attr: target_feature(enable = "simd128"),
}
