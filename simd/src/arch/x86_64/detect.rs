//! Which x86_64 backends this CPU (and OS) can run.
//!
//! With `std`, the standard library's `is_x86_feature_detected!` answers (it caches its
//! own result). Without `std`, [`cpuid`] reads CPUID and XGETBV itself and caches the
//! answer in an atomic. A backend needs both the instructions (CPUID) and an OS that saves
//! the wide registers on a context switch (the XCR0 bits, readable only when OSXSAVE says
//! XGETBV is usable).

/// SSE2 (part of the x86_64 baseline, checked anyway for symmetry).
#[inline]
pub(crate) fn sse2() -> bool {
    has(cpuid::SSE2)
}

/// AVX2 and POPCNT, with the OS saving YMM state.
#[inline]
pub(crate) fn avx2() -> bool {
    has(cpuid::AVX2)
}

/// AVX-512 F, BW and VPOPCNTDQ plus POPCNT, with the OS saving opmask and ZMM state.
#[inline]
pub(crate) fn avx512() -> bool {
    has(cpuid::AVX512)
}

cfg_if::cfg_if! {
    if #[cfg(feature = "std")] {
        #[inline]
        fn has(feature: u8) -> bool {
            use std::arch::is_x86_feature_detected as on;
            match feature {
                cpuid::SSE2 => on!("sse2"),
                cpuid::AVX2 => on!("avx2") && on!("popcnt"),
                cpuid::AVX512 => {
                    on!("avx512f") && on!("avx512bw") && on!("avx512vpopcntdq") && on!("popcnt")
                }
                _ => false,
            }
        }
    } else {
        #[inline]
        fn has(feature: u8) -> bool {
            cpuid::features() & feature != 0
        }
    }
}

/// Detection without `std`: CPUID + XGETBV, cached.
///
/// Always compiled (it needs nothing but `core`), so the tests can compare it with the
/// standard library's answer even in a `std` build.
#[cfg_attr(feature = "std", allow(dead_code))]
pub(crate) mod cpuid {
    use core::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv, CpuidResult};
    use core::sync::atomic::{AtomicU8, Ordering};

    /// Bit of [`features`]: the `Sse2` backend can run.
    pub(crate) const SSE2: u8 = 1 << 0;
    /// Bit of [`features`]: the `Avx2` backend can run.
    pub(crate) const AVX2: u8 = 1 << 1;
    /// Bit of [`features`]: the `Avx512` backend can run.
    pub(crate) const AVX512: u8 = 1 << 2;
    /// Set once the cache holds an answer.
    const READY: u8 = 1 << 7;

    static CACHE: AtomicU8 = AtomicU8::new(0);

    /// The backend bits for this CPU, probed on the first call.
    ///
    /// Racing first calls both probe and store the same answer, so `Relaxed` suffices.
    pub(crate) fn features() -> u8 {
        let cached = CACHE.load(Ordering::Relaxed);
        if cached & READY != 0 {
            return cached;
        }
        let found = probe() | READY;
        CACHE.store(found, Ordering::Relaxed);
        found
    }

    /// Reads CPUID leaves 1 and 7 and, when the OS allows, XCR0.
    fn probe() -> u8 {
        // CPUID.1:EDX / ECX and CPUID.7.0:EBX / ECX bits (Intel SDM vol. 2, CPUID).
        const EDX1_SSE2: u32 = 1 << 26;
        const ECX1_POPCNT: u32 = 1 << 23;
        const ECX1_OSXSAVE: u32 = 1 << 27;
        const ECX1_AVX: u32 = 1 << 28;
        const EBX7_AVX2: u32 = 1 << 5;
        const EBX7_AVX512F: u32 = 1 << 16;
        const EBX7_AVX512BW: u32 = 1 << 30;
        const ECX7_AVX512_VPOPCNTDQ: u32 = 1 << 14;
        // XCR0: SSE (XMM) and AVX (upper YMM) state; opmask, ZMM_Hi256, Hi16_ZMM state.
        const XCR0_YMM: u64 = 0b110;
        const XCR0_ZMM: u64 = 0b1110_0000;

        // Older compilers (the MSRV among them) declare `__cpuid` unsafe; newer ones make it safe,
        // hence the allow: the MSRV build needs the blocks.
        #[allow(unused_unsafe)]
        // SAFETY: CPUID is an x86_64 baseline instruction and has no other precondition;
        // leaf 7 is read only when leaf 0 reports it exists.
        let (max_leaf, leaf1) = unsafe { (__cpuid(0).eax, __cpuid(1)) };
        let leaf7 = if max_leaf >= 7 {
            #[allow(unused_unsafe)]
            // SAFETY: as above; `max_leaf >= 7` was checked.
            unsafe {
                __cpuid_count(7, 0)
            }
        } else {
            CpuidResult {
                eax: 0,
                ebx: 0,
                ecx: 0,
                edx: 0,
            }
        };

        let mut found = 0;
        if leaf1.edx & EDX1_SSE2 != 0 {
            found |= SSE2;
        }
        if leaf1.ecx & ECX1_OSXSAVE == 0 {
            // The OS has not enabled XSAVE: XGETBV would fault, and no wide state is saved.
            return found;
        }
        // SAFETY: OSXSAVE is set (checked just above), so the CPU has XSAVE/XGETBV and
        // the OS has enabled it; `xcr0` needs nothing else.
        let xcr0 = unsafe { xcr0() };
        let popcnt = leaf1.ecx & ECX1_POPCNT != 0;
        let ymm = xcr0 & XCR0_YMM == XCR0_YMM;
        let zmm = ymm && xcr0 & XCR0_ZMM == XCR0_ZMM;
        if popcnt && ymm && leaf1.ecx & ECX1_AVX != 0 && leaf7.ebx & EBX7_AVX2 != 0 {
            found |= AVX2;
        }
        let avx512 = leaf7.ebx & EBX7_AVX512F != 0
            && leaf7.ebx & EBX7_AVX512BW != 0
            && leaf7.ecx & ECX7_AVX512_VPOPCNTDQ != 0;
        if popcnt && zmm && avx512 {
            found |= AVX512;
        }
        found
    }

    /// XCR0, the OS-enabled state components.
    ///
    /// # Safety
    ///
    /// The CPU must support XSAVE and the OS must have enabled it (CPUID.1:ECX.OSXSAVE).
    #[target_feature(enable = "xsave")]
    unsafe fn xcr0() -> u64 {
        // SAFETY: the caller checked OSXSAVE, which is what XGETBV with ECX = 0 needs.
        unsafe { _xgetbv(0) }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// The `no_std` probe agrees with the standard library.
        #[test]
        fn cpuid_agrees_with_std() {
            use std::arch::is_x86_feature_detected as on;
            let f = features();
            assert_eq!(f & SSE2 != 0, on!("sse2"), "sse2");
            assert_eq!(f & AVX2 != 0, on!("avx2") && on!("popcnt"), "avx2");
            let avx512 =
                on!("avx512f") && on!("avx512bw") && on!("avx512vpopcntdq") && on!("popcnt");
            assert_eq!(f & AVX512 != 0, avx512, "avx512");
            // A second call is served from the cache and says the same.
            assert_eq!(features(), f);
        }
    }
}
