//! The bottom of the crate: one SIMD register seen as a few `u64` words.
//!
//! Every algorithm in `generic.rs` is written over [`Vector`]; each backend under `arch/`
//! implements it for its register type. The plain `u64` is the one-word register (the
//! scalar dispatch table's set-bit walk uses it).

/// One SIMD register seen as `LANES` consecutive `u64` words.
///
/// # Safety
///
/// Every method may only be called on a CPU that supports the implementing type's target
/// features; `load` and `store` also need `LANES` valid words at the pointer.
pub(crate) trait Vector: Copy {
    /// Words per register.
    const LANES: usize;
    /// A running popcount.
    type Count: Copy;

    /// Reads `LANES` words from `ptr` (aligned for `u64`, not necessarily for `Self`).
    ///
    /// # Safety
    ///
    /// `ptr..ptr + LANES` must be readable; the CPU must support the features.
    unsafe fn load(ptr: *const u64) -> Self;
    /// Writes `LANES` words to `ptr` (aligned for `u64`).
    ///
    /// # Safety
    ///
    /// `ptr..ptr + LANES` must be writable; the CPU must support the features.
    unsafe fn store(self, ptr: *mut u64);
    /// `self & rhs`.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn and(self, rhs: Self) -> Self;
    /// `self & !rhs`.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn and_not(self, rhs: Self) -> Self;
    /// `self | rhs`.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn or(self, rhs: Self) -> Self;
    /// Whether every bit is clear.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn is_zero(self) -> bool;
    /// An empty popcount.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn count_new() -> Self::Count;
    /// Adds the set bits of `v` to `acc`.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn count_add(acc: Self::Count, v: Self) -> Self::Count;
    /// Adds the set bits of four registers; backends override it to widen only once.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    #[inline(always)]
    unsafe fn count_add4(acc: Self::Count, a: Self, b: Self, c: Self, d: Self) -> Self::Count {
        // SAFETY: same obligation as this function's (CPU features), passed on.
        unsafe {
            let acc = Self::count_add(acc, a);
            let acc = Self::count_add(acc, b);
            let acc = Self::count_add(acc, c);
            Self::count_add(acc, d)
        }
    }
    /// The total of a popcount.
    ///
    /// # Safety
    ///
    /// The CPU must support the features.
    unsafe fn count_total(acc: Self::Count) -> u64;
}

/// The plain `u64` as a one-word register, needing no CPU feature.
impl Vector for u64 {
    const LANES: usize = 1;
    type Count = u64;

    #[inline(always)]
    unsafe fn load(ptr: *const u64) -> Self {
        // SAFETY: the caller promises a readable, aligned word at `ptr`.
        unsafe { ptr.read() }
    }
    #[inline(always)]
    unsafe fn store(self, ptr: *mut u64) {
        // SAFETY: the caller promises a writable, aligned word at `ptr`.
        unsafe { ptr.write(self) }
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
        self == 0
    }
    #[inline(always)]
    unsafe fn count_new() -> u64 {
        0
    }
    #[inline(always)]
    unsafe fn count_add(acc: u64, v: Self) -> u64 {
        acc + u64::from(v.count_ones())
    }
    #[inline(always)]
    unsafe fn count_total(acc: u64) -> u64 {
        acc
    }
}
