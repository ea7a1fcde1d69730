//! One shared runner: every backend this CPU can run (plus `Dispatched`) against `Scalar`
//! and against a naive bit-at-a-time reference written here.
//!
//! Inputs cover every tail: lengths 0..=70 words and a few long ones, starts at offsets
//! 0..8 of a larger buffer (whose words outside the slice are poison), mismatched lengths
//! (the shortest wins), all-zero, all-one, single-bit, sparse and random words, visitors
//! stopping after every possible number of bits, and `and_many_*` with 0..=6 sources.

use std::ops::ControlFlow;

use slicemask::kernel::{BitVisitor, WordVisitor};
use slicemask_simd::{AnyKernel, Backend, Dispatched, Kernel, Scalar};

// ---------------------------------------------------------------------------------------
// The kernels under test.

/// Every backend `Backend::available` reports, each built through `AnyKernel`.
fn kernels() -> Vec<AnyKernel> {
    Backend::available()
        .map(|b| {
            AnyKernel::new(b).unwrap_or_else(|| panic!("{b} is available but not constructible"))
        })
        .collect()
}

/// Runs `$body` with `$k` bound to every kernel of `$ks`, then to `Dispatched`.
macro_rules! for_kernels {
    ($ks:expr, |$k:ident| $body:block) => {{
        for &$k in $ks.iter() {
            $body
        }
        {
            let $k = Dispatched;
            $body
        }
    }};
}

// ---------------------------------------------------------------------------------------
// Inputs.

/// xorshift64*: small, fixed-seed, good enough for test words.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pattern {
    Zero,
    Ones,
    /// Exactly one set bit, somewhere in the slice.
    OneBit,
    /// About one word in 16 has one bit.
    Sparse,
    Random,
}

const PATTERNS: [Pattern; 5] = [
    Pattern::Zero,
    Pattern::Ones,
    Pattern::OneBit,
    Pattern::Sparse,
    Pattern::Random,
];

fn fill(words: &mut [u64], pattern: Pattern, rng: &mut Rng) {
    match pattern {
        Pattern::Zero => words.fill(0),
        Pattern::Ones => words.fill(!0),
        Pattern::OneBit => {
            words.fill(0);
            if !words.is_empty() {
                let bit = rng.below(64 * words.len());
                words[bit / 64] = 1 << (bit % 64);
            }
        }
        Pattern::Sparse => words.iter_mut().for_each(|w| {
            *w = if rng.below(16) == 0 {
                1 << rng.below(64)
            } else {
                0
            }
        }),
        Pattern::Random => words.iter_mut().for_each(|w| *w = rng.next()),
    }
}

/// A buffer of `offset + len + 9` poison words (`!0`) with `len` words of `pattern` at
/// `offset`; a kernel that reads past the slice sees ones.
struct Buf {
    words: Vec<u64>,
    offset: usize,
    len: usize,
}

impl Buf {
    fn new(len: usize, offset: usize, pattern: Pattern, rng: &mut Rng) -> Buf {
        let mut words = vec![!0; offset + len + 9];
        fill(&mut words[offset..offset + len], pattern, rng);
        Buf { words, offset, len }
    }
    fn get(&self) -> &[u64] {
        &self.words[self.offset..self.offset + self.len]
    }
}

/// Lengths 0..=70 (every tail of every register width and unroll) and a few long ones.
fn lengths() -> impl Iterator<Item = usize> {
    (0..=70).chain([127, 128, 129, 257, 1024, 1031])
}

/// Start offsets to try for a length: all of 0..8 for short slices, a few for long ones.
fn offsets(len: usize) -> &'static [usize] {
    if len <= 70 {
        &[0, 1, 2, 3, 4, 5, 6, 7]
    } else {
        &[0, 3, 5]
    }
}

// ---------------------------------------------------------------------------------------
// The naive reference: one bit at a time, no word operations.

fn bit(words: &[u64], i: usize) -> bool {
    (words[i / 64] >> (i % 64)) & 1 == 1
}

fn put(words: &mut [u64], i: usize, on: bool) {
    let mask = 1u64 << (i % 64);
    if on {
        words[i / 64] |= mask;
    } else {
        words[i / 64] &= !mask;
    }
}

/// `dst` after `dst[i] = op(dst[i], src[i])` on the shorter length.
fn naive_binary(dst: &[u64], src: &[u64], op: BitOp) -> Vec<u64> {
    let mut out = dst.to_vec();
    for i in 0..64 * dst.len().min(src.len()) {
        put(&mut out, i, op(bit(dst, i), bit(src, i)));
    }
    out
}

/// The AND of `srcs` over their shortest length (empty for no sources).
fn naive_and(srcs: &[&[u64]]) -> Vec<u64> {
    let n = srcs.iter().map(|s| s.len()).min().unwrap_or(0);
    let mut out = vec![0; n];
    for i in 0..64 * n {
        put(&mut out, i, srcs.iter().all(|s| bit(s, i)));
    }
    out
}

/// The non-zero words of `words` and their indexes, in order.
fn naive_words(words: &[u64]) -> Vec<(u64, usize)> {
    (0..words.len())
        .map(|i| {
            (
                (0..64).fold(0u64, |w, b| w | u64::from(bit(words, 64 * i + b)) << b),
                i,
            )
        })
        .filter(|&(w, _)| w != 0)
        .collect()
}

fn naive_bits(words: &[u64], base: usize) -> Vec<usize> {
    (0..64 * words.len())
        .filter(|&i| bit(words, i))
        .map(|i| base + i)
        .collect()
}

// ---------------------------------------------------------------------------------------
// Checks of one kernel against precomputed answers.

/// A visitor of one walk's items (a bit position, or a word and its index).
type ItemVisitor<'a, T> = dyn FnMut(T) -> ControlFlow<()> + 'a;

/// Every item a walk hands its visitor, and whether it ran to the end.
fn collect_items<T>(
    run: impl FnOnce(&mut ItemVisitor<'_, T>) -> ControlFlow<()>,
) -> (Vec<T>, bool) {
    let mut got = Vec::new();
    let flow = run(&mut |item| {
        got.push(item);
        ControlFlow::Continue(())
    });
    (got, flow.is_continue())
}

/// Stops a walk's visitor after every possible number of items (and once past the end).
fn check_item_stops<T: PartialEq + std::fmt::Debug>(
    ctx: &str,
    expected: &[T],
    run: impl Fn(&mut ItemVisitor<'_, T>) -> ControlFlow<()>,
) {
    for stop in 1..=expected.len() + 1 {
        let mut got = Vec::new();
        let flow = run(&mut |item| {
            got.push(item);
            if got.len() == stop {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        let seen = stop.min(expected.len());
        assert_eq!(got, expected[..seen], "{ctx}: stop after {stop}");
        assert_eq!(
            flow.is_break(),
            stop <= expected.len(),
            "{ctx}: stop after {stop}"
        );
    }
}

fn collect(run: impl FnOnce(&mut BitVisitor<'_>) -> ControlFlow<()>) -> (Vec<usize>, bool) {
    collect_items(|v| run(&mut |b| v(b)))
}

fn collect_words(
    run: impl FnOnce(&mut WordVisitor<'_>) -> ControlFlow<()>,
) -> (Vec<(u64, usize)>, bool) {
    collect_items(|v| run(&mut |w, i| v((w, i))))
}

/// Stops the visitor after every possible number of bits (and once past the end).
fn check_stops(
    ctx: &str,
    expected: &[usize],
    run: impl Fn(&mut BitVisitor<'_>) -> ControlFlow<()>,
) {
    check_item_stops(ctx, expected, |v| run(&mut |b| v(b)));
}

/// Stops the word visitor after every possible number of words (and once past the end).
fn check_word_stops(
    ctx: &str,
    expected: &[(u64, usize)],
    run: impl Fn(&mut WordVisitor<'_>) -> ControlFlow<()>,
) {
    check_item_stops(ctx, expected, |v| run(&mut |w, i| v((w, i))));
}

/// The three in-place operations, with their bit-level meaning.
/// A bit-level operation.
type BitOp = fn(bool, bool) -> bool;

const BINARY: [(&str, BitOp); 3] = [
    ("and_into", |a, b| a & b),
    ("and_not_into", |a, b| a & !b),
    ("or_into", |a, b| a | b),
];

/// Runs in-place operation `op` (an index into `BINARY`) of `k`.
fn run_binary<K: Kernel>(k: K, op: usize, dst: &mut [u64], src: &[u64]) {
    match op {
        0 => k.and_into(dst, src),
        1 => k.and_not_into(dst, src),
        _ => k.or_into(dst, src),
    }
}

/// `expect[op]` is the whole buffer of `dst` after operation `op`.
fn check_binary<K: Kernel>(k: K, ctx: &str, dst: &Buf, src: &[u64], expect: &[Vec<u64>]) {
    for (op, want) in expect.iter().enumerate() {
        let mut got = dst.words.clone();
        run_binary(k, op, &mut got[dst.offset..dst.offset + dst.len], src);
        assert_eq!(&got, want, "{} {} {ctx}", k.name(), BINARY[op].0);
    }
}

fn check_single<K: Kernel>(k: K, ctx: &str, words: &[u64], bits: &[usize], base: usize) {
    let name = k.name();
    assert_eq!(
        k.popcount(words),
        bits.len() as u64,
        "{name} popcount {ctx}"
    );
    assert_eq!(k.any(words), !bits.is_empty(), "{name} any {ctx}");
    let (got, done) = collect(|v| k.for_each_set_bit(words, base, v));
    assert_eq!(got, bits, "{name} for_each_set_bit {ctx}");
    assert!(done, "{name} for_each_set_bit {ctx}: Break without a Break");
    let (got, done) = collect_words(|v| k.for_each_nonzero_word(words, v));
    assert_eq!(
        got,
        naive_words(words),
        "{name} for_each_nonzero_word {ctx}"
    );
    assert!(
        done,
        "{name} for_each_nonzero_word {ctx}: Break without a Break"
    );
}

fn check_many<K: Kernel>(k: K, ctx: &str, srcs: &[&[u64]], dst: &Buf, and: &[u64], bits: &[usize]) {
    let name = k.name();
    assert_eq!(
        k.and_many_count(srcs),
        bits.len() as u64,
        "{name} and_many_count {ctx}"
    );
    assert_eq!(
        k.and_many_any(srcs),
        !bits.is_empty(),
        "{name} and_many_any {ctx}"
    );
    let (got, done) = collect_words(|v| k.and_many_for_each_word(srcs, v));
    assert_eq!(got, naive_words(and), "{name} and_many_for_each_word {ctx}");
    assert!(
        done,
        "{name} and_many_for_each_word {ctx}: Break without a Break"
    );
    let (got, done) = collect(|v| k.and_many_for_each(srcs, 7, v));
    assert_eq!(got, bits, "{name} and_many_for_each {ctx}");
    assert!(
        done,
        "{name} and_many_for_each {ctx}: Break without a Break"
    );

    let mut expect = dst.words.clone();
    let n = dst.len.min(and.len());
    expect[dst.offset..dst.offset + n].copy_from_slice(&and[..n]);
    let mut got = dst.words.clone();
    k.and_many_into(&mut got[dst.offset..dst.offset + dst.len], srcs);
    assert_eq!(got, expect, "{name} and_many_into {ctx}");
}

// ---------------------------------------------------------------------------------------
// The tests.

#[test]
fn binary_ops_match_reference() {
    let ks = kernels();
    let pairs = [
        (Pattern::Random, Pattern::Random),
        (Pattern::Ones, Pattern::Random),
        (Pattern::Random, Pattern::Zero),
        (Pattern::Ones, Pattern::Ones),
        (Pattern::Zero, Pattern::Ones),
        (Pattern::Random, Pattern::OneBit),
        (Pattern::Sparse, Pattern::Ones),
    ];
    let mut rng = Rng::new(1);
    for len in lengths() {
        for &off in offsets(len) {
            for (pd, ps) in pairs {
                // dst and src lengths differ in both directions; the shorter one wins.
                for (dl, sl) in [(len, len), (len + 2, len), (len, len + 1)] {
                    let dst = Buf::new(dl, off, pd, &mut rng);
                    let src = Buf::new(sl, (off * 3 + 1) % 8, ps, &mut rng);
                    let expect: Vec<Vec<u64>> = BINARY
                        .iter()
                        .map(|&(_, op)| {
                            let mut whole = dst.words.clone();
                            whole[off..off + dl].copy_from_slice(&naive_binary(
                                dst.get(),
                                src.get(),
                                op,
                            ));
                            whole
                        })
                        .collect();
                    let ctx = format!("len {dl}/{sl} offset {off} {pd:?}/{ps:?}");
                    for_kernels!(ks, |k| {
                        check_binary(k, &ctx, &dst, src.get(), &expect);
                    });
                }
            }
        }
    }
}

#[test]
fn popcount_any_for_each_match_reference() {
    let ks = kernels();
    let mut rng = Rng::new(2);
    for len in lengths() {
        for &off in offsets(len) {
            for pattern in PATTERNS {
                let buf = Buf::new(len, off, pattern, &mut rng);
                let base = if off % 2 == 0 { 0 } else { 1_000_003 };
                let bits = naive_bits(buf.get(), base);
                let ctx = format!("len {len} offset {off} {pattern:?} base {base}");
                for_kernels!(ks, |k| {
                    check_single(k, &ctx, buf.get(), &bits, base);
                });
            }
        }
    }
}

#[test]
fn single_bit_at_every_position() {
    // `any` and popcount must find a lone bit in every word of every tail.
    let ks = kernels();
    for len in 1..=70 {
        for word in 0..len {
            let mut words = vec![0u64; len];
            let b = (word * 7 + len) % 64;
            words[word] = 1 << b;
            let bits = vec![64 * word + b];
            let ctx = format!("len {len} bit {}", bits[0]);
            for_kernels!(ks, |k| {
                check_single(k, &ctx, &words, &bits, 0);
                let ones = vec![!0u64; len];
                assert!(
                    k.and_many_any(&[&ones, &words, &ones]),
                    "{} {ctx}",
                    k.name()
                );
                assert_eq!(k.and_many_count(&[&words, &ones]), 1, "{} {ctx}", k.name());
            });
        }
    }
}

#[test]
fn and_many_matches_reference() {
    let ks = kernels();
    let mut rng = Rng::new(3);
    // Source patterns by position; the AND of these mixes is zero, sparse, single-bit,
    // random or dense depending on the count.
    let mixes: [&[Pattern]; 5] = [
        &[Pattern::Random; 6],
        &[
            Pattern::Ones,
            Pattern::Random,
            Pattern::Ones,
            Pattern::Random,
            Pattern::Ones,
            Pattern::Ones,
        ],
        &[
            Pattern::Ones,
            Pattern::OneBit,
            Pattern::Ones,
            Pattern::Ones,
            Pattern::Ones,
            Pattern::Ones,
        ],
        &[
            Pattern::Random,
            Pattern::Random,
            Pattern::Zero,
            Pattern::Random,
            Pattern::Random,
            Pattern::Ones,
        ],
        &[
            Pattern::Sparse,
            Pattern::Ones,
            Pattern::Ones,
            Pattern::Sparse,
            Pattern::Ones,
            Pattern::Ones,
        ],
    ];
    for len in lengths() {
        // Fewer starts than elsewhere (the other tests try all eight): sources start at
        // different offsets from one another anyway.
        for &off in &offsets(len)[..offsets(len).len().min(4)] {
            for mix in mixes {
                for count in 0..=6 {
                    // Source `i` is longer by `extra(i)`, source 0 by nothing: the
                    // common length is `len`.
                    let bufs: Vec<Buf> = (0..count)
                        .map(|i| {
                            let extra = (i * 5 + off) % 4 * usize::from(i > 0);
                            Buf::new(len + extra, (off + i) % 8, mix[i], &mut rng)
                        })
                        .collect();
                    let srcs: Vec<&[u64]> = bufs.iter().map(Buf::get).collect();
                    let and = naive_and(&srcs);
                    let bits = naive_bits(&and, 7);
                    for dl in [len + 1, len.saturating_sub(1)] {
                        let dst = Buf::new(dl, off, Pattern::Random, &mut rng);
                        let ctx = format!("len {len} dst {dl} offset {off} {count} of {mix:?}");
                        for_kernels!(ks, |k| {
                            check_many(k, &ctx, &srcs, &dst, &and, &bits);
                        });
                    }
                }
            }
        }
    }
}

#[test]
fn and_many_any_scans_to_the_end() {
    // Pairwise overlapping masks whose AND is empty, except possibly for one bit near the
    // end: `and_many_any` must look at every word.
    let ks = kernels();
    let mut rng = Rng::new(4);
    for len in lengths() {
        let a: Vec<u64> = (0..len).map(|_| rng.next()).collect();
        let b: Vec<u64> = (0..len).map(|_| rng.next()).collect();
        let mut c: Vec<u64> = a.iter().zip(&b).map(|(x, y)| !(x & y)).collect();
        for_kernels!(ks, |k| {
            assert!(!k.and_many_any(&[&a, &b, &c]), "{} len {len}", k.name());
            assert_eq!(k.and_many_count(&[&a, &b, &c]), 0, "{} len {len}", k.name());
        });
        if let Some(last) = (0..len).rev().find(|&i| a[i] & b[i] != 0) {
            c[last] = !0;
            let expect = u64::from((a[last] & b[last]).count_ones());
            for_kernels!(ks, |k| {
                assert!(k.and_many_any(&[&a, &b, &c]), "{} len {len}", k.name());
                assert_eq!(
                    k.and_many_count(&[&a, &b, &c]),
                    expect,
                    "{} len {len}",
                    k.name()
                );
            });
        }
    }
}

#[test]
fn visitors_stop_at_every_position() {
    let ks = kernels();
    let mut rng = Rng::new(5);
    // Dense inputs on short slices, sparse ones on long slices (to reach the unrolled
    // loops with few bits).
    let cases = (0..=20)
        .map(|len| (len, Pattern::Random))
        .chain((0..=9).map(|len| (len, Pattern::Ones)))
        .chain([32, 63, 64, 65, 130, 300].map(|len| (len, Pattern::Sparse)));
    for (len, pattern) in cases {
        for off in [0, 1, 5] {
            let a = Buf::new(len, off, pattern, &mut rng);
            let bits = naive_bits(a.get(), 3);
            let ctx = format!("for_each_set_bit len {len} offset {off} {pattern:?}");
            for_kernels!(ks, |k| {
                check_stops(&format!("{} {ctx}", k.name()), &bits, |v| {
                    k.for_each_set_bit(a.get(), 3, v)
                });
            });
            let words = naive_words(a.get());
            for_kernels!(ks, |k| {
                let ctx = format!("{} for_each_nonzero_word len {len} offset {off}", k.name());
                check_word_stops(&ctx, &words, |v| k.for_each_nonzero_word(a.get(), v));
            });

            // The same walk through the fused AND, with 1, 2 and 5 sources.
            let ones = vec![!0u64; len + 3];
            let b = Buf::new(len + 1, off + 1, Pattern::Ones, &mut rng);
            let all: [&[u64]; 5] = [a.get(), &ones, b.get(), &ones, &ones];
            for n in [1, 2, 5] {
                let srcs = &all[..n];
                let ctx =
                    format!("and_many_for_each {n} sources, len {len} offset {off} {pattern:?}");
                for_kernels!(ks, |k| {
                    check_stops(&format!("{} {ctx}", k.name()), &bits, |v| {
                        k.and_many_for_each(srcs, 3, v)
                    });
                    check_word_stops(&format!("{} {ctx} (words)", k.name()), &words, |v| {
                        k.and_many_for_each_word(srcs, v)
                    });
                });
            }
        }
    }
}

#[test]
fn empty_inputs_give_empty_results() {
    let ks = kernels();
    let some = [!0u64; 9];
    for_kernels!(ks, |k| {
        let name = k.name();
        assert_eq!(k.and_many_count(&[]), 0, "{name}");
        assert!(!k.and_many_any(&[]), "{name}");
        let (got, done) = collect(|v| k.and_many_for_each(&[], 0, v));
        assert!(got.is_empty() && done, "{name}");
        let (got, done) = collect_words(|v| k.and_many_for_each_word(&[], v));
        assert!(got.is_empty() && done, "{name}");
        let mut dst = [5u64; 4];
        k.and_many_into(&mut dst, &[]);
        assert_eq!(dst, [5; 4], "{name}: no sources writes nothing");
        k.and_many_into(&mut [], &[&some, &some]);
        assert_eq!(k.and_many_count(&[&some, &[]]), 0, "{name}");
        assert_eq!(k.popcount(&[]), 0, "{name}");
        assert!(!k.any(&[]), "{name}");
        k.and_into(&mut [], &some);
        k.or_into(&mut dst, &[]);
        assert_eq!(dst, [5; 4], "{name}: empty src writes nothing");
    });
}

#[test]
fn scalar_matches_reference_too() {
    // The reference itself is checked against `Scalar`, so a bug shared by the naive code
    // and every backend would still need `Scalar` to share it.
    let mut rng = Rng::new(6);
    for len in [0, 1, 5, 64] {
        let a = Buf::new(len, 0, Pattern::Random, &mut rng);
        let b = Buf::new(len, 0, Pattern::Random, &mut rng);
        let and = naive_and(&[a.get(), b.get()]);
        let mut got = a.get().to_vec();
        Scalar.and_into(&mut got, b.get());
        assert_eq!(got, and);
        assert_eq!(Scalar.popcount(&and), naive_bits(&and, 0).len() as u64);
    }
}

/// The backends tested (those of `kernels()`, which every test above uses) are exactly
/// the ones this CPU supports by independent detection. Fails loudly if one was skipped.
#[test]
fn every_supported_backend_is_tested() {
    let tested: Vec<Backend> = kernels().iter().map(|k| k.backend()).collect();
    let names: Vec<&str> = tested.iter().map(|b| b.name()).collect();
    println!("backends tested: {}", names.join(", "));

    #[allow(unused_mut)] // not pushed to on every target
    let mut expected = vec![Backend::Scalar, Backend::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as on;
        if on!("sse2") {
            expected.push(Backend::Sse2);
        }
        if on!("avx2") && on!("popcnt") {
            expected.push(Backend::Avx2);
        }
        if on!("avx512f") && on!("avx512bw") && on!("avx512vpopcntdq") && on!("popcnt") {
            expected.push(Backend::Avx512);
        }
    }
    #[cfg(target_arch = "aarch64")]
    if std::arch::is_aarch64_feature_detected!("neon") {
        expected.push(Backend::Neon);
    }
    #[cfg(target_arch = "wasm32")]
    if cfg!(target_feature = "simd128") {
        expected.push(Backend::Simd128);
    }
    expected.sort();
    assert_eq!(
        tested, expected,
        "tested backends differ from the detected ones"
    );
    for b in Backend::ALL {
        assert_eq!(
            b.is_available(),
            expected.contains(&b),
            "{b}.is_available()"
        );
        assert_eq!(
            AnyKernel::new(b).is_some(),
            expected.contains(&b),
            "AnyKernel::new({b})"
        );
        // `Dispatched` reaches every available backend where it has a table; without a
        // SIMD backend it is `Scalar` only.
        let dispatchable = if expected.len() > 2 {
            expected.contains(&b)
        } else {
            b == Backend::Scalar
        };
        assert_eq!(
            Dispatched::supports(b),
            dispatchable,
            "Dispatched::supports({b})"
        );
    }

    // CI can name backends that must run on its machine, e.g. "sse2,avx2,avx512".
    if let Ok(required) = std::env::var("SLICEMASK_REQUIRE_BACKENDS") {
        for name in required.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let b = Backend::from_name(name).unwrap_or_else(|| panic!("unknown backend {name:?}"));
            assert!(
                tested.contains(&b),
                "required backend {name} was not tested"
            );
        }
    }
}
