//! `Dispatched`, `Backend` and `AnyKernel`: naming, choosing, forcing, resetting.
//!
//! The dispatch choice is process-wide, so every test that changes or reads it holds
//! `LOCK` (tests run on several threads).

use std::ops::ControlFlow;
use std::sync::{Mutex, MutexGuard};

use slicemask::kernel::BitVisitor;
use slicemask_simd::{AnyKernel, Backend, Dispatched, Kernel, Scalar, UnavailableBackend};

static LOCK: Mutex<()> = Mutex::new(());

/// Whether this target has a SIMD backend for `Dispatched` to choose (stated here
/// independently of the crate: x86_64 with SSE2, aarch64, wasm32 with simd128).
const SIMD_DISPATCH: bool = cfg!(any(
    all(target_arch = "x86_64", target_feature = "sse2"),
    target_arch = "aarch64",
    all(target_arch = "wasm32", target_feature = "simd128"),
));

fn lock() -> MutexGuard<'static, ()> {
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A few fixed-seed random words (xorshift64).
fn words(n: usize, seed: u64) -> Vec<u64> {
    let mut x = seed | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        })
        .collect()
}

/// The bits a visitor sees.
fn bits(run: impl FnOnce(&mut BitVisitor<'_>) -> ControlFlow<()>) -> Vec<usize> {
    let mut seen = Vec::new();
    let flow = run(&mut |b| {
        seen.push(b);
        ControlFlow::Continue(())
    });
    assert!(flow.is_continue());
    seen
}

/// Every operation of `k` agrees with `Scalar` on a few sizes.
fn agrees_with_scalar<K: Kernel>(k: K) {
    for n in [0, 1, 2, 3, 17, 100, 1000] {
        let (a, b, c) = (words(n, 1), words(n + 3, 2), words(n + 1, 3));
        let srcs: [&[u64]; 3] = [&a, &b, &c];
        for op in 0..3 {
            let (mut got, mut want) = (a.clone(), a.clone());
            match op {
                0 => (k.and_into(&mut got, &b), Scalar.and_into(&mut want, &b)),
                1 => (
                    k.and_not_into(&mut got, &b),
                    Scalar.and_not_into(&mut want, &b),
                ),
                _ => (k.or_into(&mut got, &b), Scalar.or_into(&mut want, &b)),
            };
            assert_eq!(got, want, "{} op {op} n {n}", k.name());
        }
        assert_eq!(k.popcount(&a), Scalar.popcount(&a), "{} n {n}", k.name());
        assert_eq!(k.any(&a), Scalar.any(&a), "{} n {n}", k.name());
        assert_eq!(k.and_many_count(&srcs), Scalar.and_many_count(&srcs));
        assert_eq!(k.and_many_any(&srcs), Scalar.and_many_any(&srcs));
        let (mut got, mut want) = (vec![0; n], vec![0; n]);
        k.and_many_into(&mut got, &srcs);
        Scalar.and_many_into(&mut want, &srcs);
        assert_eq!(got, want, "{} and_many_into n {n}", k.name());
        assert_eq!(
            bits(|v| k.and_many_for_each(&srcs, 64, v)),
            bits(|v| Scalar.and_many_for_each(&srcs, 64, v)),
            "{} and_many_for_each n {n}",
            k.name()
        );
        assert_eq!(
            bits(|v| k.for_each_set_bit(&a, 0, v)),
            bits(|v| Scalar.for_each_set_bit(&a, 0, v)),
            "{} for_each_set_bit n {n}",
            k.name()
        );
    }
}

#[test]
fn names_round_trip() {
    for b in Backend::ALL {
        assert_eq!(Backend::from_name(b.name()), Some(b));
        assert_eq!(b.to_string(), b.name());
    }
    assert_eq!(Backend::from_name("AVX2"), None);
    assert_eq!(Backend::from_name(""), None);
    let mut all = Backend::ALL.to_vec();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), 7);
    assert!(Backend::Scalar.is_available() && Backend::Portable.is_available());
    assert_eq!(Scalar.name(), "scalar");
}

#[test]
fn auto_choice_is_best() {
    let _guard = lock();
    Dispatched::reset();
    let best = Backend::best();
    assert!(best.is_available());
    assert_eq!(Dispatched::backend(), best);
    assert_eq!(Dispatched.name(), best.name());
    assert_eq!(AnyKernel::best().backend(), best);
    if !SIMD_DISPATCH {
        assert_eq!(best, Backend::Scalar);
    } else if Backend::Avx512.is_available() {
        assert_eq!(best, Backend::Avx512);
    } else if Backend::Avx2.is_available() {
        assert_eq!(best, Backend::Avx2);
    }
    println!("Dispatched picks {best}");
    agrees_with_scalar(Dispatched);
}

#[test]
fn first_call_detects() {
    let _guard = lock();
    // After a reset the first call goes through the detect table, installs the best
    // backend and still answers correctly.
    for op in 0..4 {
        Dispatched::reset();
        let (a, b) = (words(50, 7), words(50, 8));
        match op {
            0 => assert_eq!(Dispatched.popcount(&a), Scalar.popcount(&a)),
            1 => assert_eq!(
                Dispatched.and_many_count(&[&a, &b]),
                Scalar.and_many_count(&[&a, &b])
            ),
            2 => {
                let mut d = a.clone();
                Dispatched.or_into(&mut d, &b);
                let mut e = a.clone();
                Scalar.or_into(&mut e, &b);
                assert_eq!(d, e);
            }
            _ => assert!(Dispatched.and_many_any(&[&a, &a])),
        }
        assert_eq!(Dispatched::backend(), Backend::best());
    }
}

#[test]
fn force_each_available_backend() {
    let _guard = lock();
    let mut forced = Vec::new();
    for b in Backend::available() {
        // With a SIMD backend every available backend can be forced; without one,
        // `Dispatched` is plain `Scalar` and refuses the rest.
        assert_eq!(
            Dispatched::supports(b),
            SIMD_DISPATCH || b == Backend::Scalar,
            "Dispatched::supports({b})"
        );
        if !Dispatched::supports(b) {
            assert_eq!(Dispatched::force(b), Err(UnavailableBackend(b)));
            assert_eq!(Dispatched::backend(), Backend::Scalar);
            continue;
        }
        Dispatched::force(b).unwrap_or_else(|e| panic!("forcing available {b}: {e}"));
        assert_eq!(Dispatched::backend(), b);
        assert_eq!(Dispatched.name(), b.name());
        agrees_with_scalar(Dispatched);
        let any = AnyKernel::new(b).expect("available");
        assert_eq!(any.backend(), b);
        assert_eq!(any.name(), b.name());
        agrees_with_scalar(any);
        forced.push(b.name());
    }
    println!("forced: {}", forced.join(", "));
    Dispatched::reset();
    assert_eq!(Dispatched::backend(), Backend::best());
}

#[test]
fn forcing_an_unavailable_backend_is_an_error() {
    let _guard = lock();
    Dispatched::force(Backend::Scalar).expect("scalar is always available");
    let mut refused = 0;
    for b in Backend::ALL.into_iter().filter(|b| !b.is_available()) {
        assert!(!Dispatched::supports(b), "{b}");
        let err = Dispatched::force(b).expect_err("unavailable backend was accepted");
        assert_eq!(err, UnavailableBackend(b));
        assert!(err.to_string().contains(b.name()), "{err}");
        assert_eq!(Dispatched::backend(), Backend::Scalar, "choice unchanged");
        assert!(AnyKernel::new(b).is_none());
        refused += 1;
    }
    // No target has every backend (they belong to different architectures).
    assert!(refused >= 1);
    let _: &dyn std::error::Error = &UnavailableBackend(Backend::Neon);
    Dispatched::reset();
}

/// The runtime replacement of the old `force-scalar` feature (and what Miri checks):
/// forcing `Scalar` sends calls longer than one word through the scalar dispatch table,
/// whose batch walk is the generic code over `u64`, and `reset` undoes it.
#[test]
fn forced_scalar_runs_through_the_dispatch_path() {
    let _guard = lock();
    Dispatched::force(Backend::Scalar).expect("scalar is always available");
    assert_eq!(Dispatched::backend(), Backend::Scalar);
    assert_eq!(Dispatched.name(), "scalar");
    // Every size from the inline path (0, 1 word) to several batches of 32 words.
    let (a, b) = (words(300, 21), words(300, 22));
    for n in [0, 1, 2, 5, 31, 32, 33, 64, 65, 300] {
        let srcs: [&[u64]; 2] = [&a[..n], &b[..n]];
        assert_eq!(
            Dispatched.and_many_count(&srcs),
            Scalar.and_many_count(&srcs)
        );
        assert_eq!(
            bits(|v| Dispatched.and_many_for_each(&srcs, 7, v)),
            bits(|v| Scalar.and_many_for_each(&srcs, 7, v)),
            "n {n}"
        );
        assert_eq!(
            bits(|v| Dispatched.for_each_set_bit(&a[..n], 0, v)),
            bits(|v| Scalar.for_each_set_bit(&a[..n], 0, v)),
            "n {n}"
        );
    }
    agrees_with_scalar(Dispatched);
    assert_eq!(Dispatched::backend(), Backend::Scalar, "still forced");
    Dispatched::reset();
    assert_eq!(Dispatched::backend(), Backend::best());
}

#[cfg(not(target_family = "wasm"))] // no threads on wasm32-wasip1
#[test]
fn concurrent_first_calls_agree() {
    let _guard = lock();
    Dispatched::reset();
    // Miri interprets every SIMD instruction: fewer rounds there, the same race on the
    // first calls.
    let (len, rounds) = if cfg!(miri) { (64, 4) } else { (1000, 100) };
    let a = words(len, 11);
    let want = Scalar.popcount(&a);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for _ in 0..rounds {
                    assert_eq!(Dispatched.popcount(&a), want);
                }
            });
        }
    });
    assert_eq!(Dispatched::backend(), Backend::best());
}
