//! The `Portable` backend: 256-bit vectors from the `wide` crate, on every target.
//!
//! `wide` fixes its layout when it is compiled, from the target features of the whole
//! build (two SSE2 halves on a default x86_64 build, NEON on aarch64, `v128` with
//! `+simd128` on wasm, plain arrays elsewhere). So this backend needs no runtime check and
//! carries no `#[target_feature]`; it is the SIMD path for targets without a dedicated
//! backend, and a second, independently written implementation for the tests.

use wide::u64x4;

use crate::arch::backend_kernel;
use crate::vector::Vector;

/// The `wide::u64x4` backend; available on every CPU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Portable;

impl Portable {
    /// The portable backend; always `Some`.
    #[inline]
    pub fn new() -> Option<Self> {
        Some(Portable)
    }

    /// The portable backend.
    ///
    /// # Safety
    ///
    /// None: every CPU can run it. The function exists so every backend has the same
    /// constructors.
    #[inline]
    pub unsafe fn new_unchecked() -> Self {
        Portable
    }
}

const M1: u64 = 0x5555_5555_5555_5555;
const M2: u64 = 0x3333_3333_3333_3333;
const M4: u64 = 0x0f0f_0f0f_0f0f_0f0f;
const M8: u64 = 0x00ff_00ff_00ff_00ff;
const M16: u64 = 0x0000_ffff_0000_ffff;
const M32: u64 = 0x0000_0000_ffff_ffff;

/// The set bits of every byte, in that byte (0..=8), by the SWAR steps.
#[inline(always)]
fn byte_counts(v: u64x4) -> u64x4 {
    let v = v - ((v >> 1u32) & u64x4::splat(M1));
    let v = (v & u64x4::splat(M2)) + ((v >> 2u32) & u64x4::splat(M2));
    (v + (v >> 4u32)) & u64x4::splat(M4)
}

/// Sums the bytes of every lane into the lane (each byte at most 255, no carry out).
#[inline(always)]
fn fold_bytes(v: u64x4) -> u64x4 {
    let v = (v & u64x4::splat(M8)) + ((v >> 8u32) & u64x4::splat(M8));
    let v = (v & u64x4::splat(M16)) + ((v >> 16u32) & u64x4::splat(M16));
    (v & u64x4::splat(M32)) + (v >> 32u32)
}

impl Vector for u64x4 {
    const LANES: usize = 4;
    type Count = u64x4;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises 4 readable words at `ptr`, which is `u64`-aligned,
        // as `[u64; 4]` needs.
        u64x4::new(unsafe { ptr.cast::<[u64; 4]>().read() })
    }

    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises 4 writable words at `ptr`, `u64`-aligned.
        unsafe { ptr.cast::<[u64; 4]>().write(self.to_array()) }
    }

    #[inline(always)]
    unsafe fn and(self, rhs: Self) -> Self {
        self & rhs
    }

    #[inline(always)]
    unsafe fn and_not(self, rhs: Self) -> Self {
        self & !rhs
    }

    #[inline(always)]
    unsafe fn or(self, rhs: Self) -> Self {
        self | rhs
    }

    #[inline(always)]
    unsafe fn is_zero(self) -> bool {
        // Not `any()`/`all()`: those look at lane sign bits. Compare the whole value with
        // zero instead (a byte compare and a mask test on SSE2/NEON/simd128).
        self == u64x4::ZERO
    }

    #[inline(always)]
    unsafe fn count_new() -> u64x4 {
        u64x4::ZERO
    }

    #[inline(always)]
    unsafe fn count_add(acc: u64x4, v: Self) -> u64x4 {
        acc + fold_bytes(byte_counts(v))
    }

    #[inline(always)]
    unsafe fn count_add4(acc: u64x4, a: Self, b: Self, c: Self, d: Self) -> u64x4 {
        // Four byte counts of at most 8 sum to at most 32: one fold for all four.
        let bytes = (byte_counts(a) + byte_counts(b)) + (byte_counts(c) + byte_counts(d));
        acc + fold_bytes(bytes)
    }

    #[inline(always)]
    unsafe fn count_total(acc: u64x4) -> u64 {
        acc.to_array().iter().sum()
    }
}

backend_kernel! {
    kernel: Portable,
    vector: u64x4,
    backend: Portable,
    entry_attr: inline,
}
