//! Every `Kernel` operation on every backend this CPU runs (through `AnyKernel`, and
//! through `Dispatched` forced to each backend), on arbitrary words, lengths and offsets,
//! against a bit-at-a-time oracle built on bitvec. `Scalar` is checked against the same
//! oracle, so any two kernels that pass agree with each other.

#![no_main]

use std::ops::ControlFlow;

use arbitrary::Arbitrary;
use bitvec::prelude::{BitSlice, BitVec, Lsb0};
use libfuzzer_sys::fuzz_target;
use slicemask::{Kernel, Scalar};
use slicemask_simd::{AnyKernel, Backend, Dispatched};

/// Longest word pool: more than four AVX-512 registers, so every loop of every backend
/// (the 4x main loop, the single-register loop, the scalar tail) runs.
const MAX_POOL: usize = 100;
/// Most sources: 0..=4 use the fixed-arity paths, 5 and 6 the dynamic one.
const MAX_SRCS: usize = 6;

/// One word of the pool; the variants make sparse and dense words likely.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Word {
    Zero,
    Ones,
    Bit(u8),
    TwoBits(u8, u8),
    Raw(u64),
}

impl Word {
    fn value(self) -> u64 {
        match self {
            Word::Zero => 0,
            Word::Ones => !0,
            Word::Bit(b) => 1 << (b % 64),
            Word::TwoBits(a, b) => (1 << (a % 64)) | (1 << (b % 64)),
            Word::Raw(x) => x,
        }
    }
}

/// A sub-slice of the pool: any start (so any alignment) and any length.
#[derive(Arbitrary, Debug, Clone, Copy)]
struct Span {
    offset: u8,
    len: u8,
}

#[derive(Arbitrary, Debug)]
struct Input {
    pool: Vec<Word>,
    /// Words before the destination in its own buffer (moves its alignment).
    dst_pad: u8,
    /// Where the destination's initial words come from, and its length.
    dst: Span,
    srcs: Vec<Span>,
    base: u32,
    /// Visitors return `Break` after this many bits (0: never).
    stop_after: u8,
}

/// One resolved test case: plain vectors, so messages can print them.
struct Case {
    pool: Vec<u64>,
    srcs: Vec<(usize, usize)>,
    dst_pad: usize,
    dst_init: Vec<u64>,
    base: usize,
    stop: Option<usize>,
}

impl Case {
    fn new(input: &Input) -> Case {
        let pool: Vec<u64> = input
            .pool
            .iter()
            .take(MAX_POOL)
            .map(|w| w.value())
            .collect();
        let resolve = |s: &Span| {
            let start = usize::from(s.offset) % (pool.len() + 1);
            let len = usize::from(s.len).min(pool.len() - start);
            (start, len)
        };
        let srcs = input.srcs.iter().take(MAX_SRCS).map(resolve).collect();
        let (start, len) = resolve(&input.dst);
        Case {
            dst_init: pool[start..start + len].to_vec(),
            pool: pool.clone(),
            srcs,
            dst_pad: usize::from(input.dst_pad % 8),
            base: input.base as usize,
            stop: (input.stop_after > 0).then(|| usize::from(input.stop_after % 70)),
        }
    }

    fn srcs(&self) -> Vec<&[u64]> {
        self.srcs
            .iter()
            .map(|&(start, len)| &self.pool[start..start + len])
            .collect()
    }

    /// A fresh destination: its own buffer, `dst_pad` words in.
    fn dst_buffer(&self) -> Vec<u64> {
        let mut buf = vec![0x5a5a_5a5a_5a5a_5a5a; self.dst_pad];
        buf.extend_from_slice(&self.dst_init);
        buf
    }
}

impl std::fmt::Debug for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Case")
            .field(
                "srcs",
                &self
                    .srcs()
                    .iter()
                    .map(|s| format!("{s:016x?}"))
                    .collect::<Vec<_>>(),
            )
            .field("src_spans(start,len)", &self.srcs)
            .field("dst_init", &format!("{:016x?}", self.dst_init))
            .field("dst_pad", &self.dst_pad)
            .field("base", &self.base)
            .field("stop_after", &self.stop)
            .finish()
    }
}

// ---------------------------------------------------------------------------------------
// The oracle: one bit at a time through bitvec.

fn bits(words: &[u64]) -> &BitSlice<u64, Lsb0> {
    BitSlice::from_slice(words)
}

/// The AND of `srcs`, bit by bit, over the shortest source (empty for no sources).
fn oracle_and(srcs: &[&[u64]]) -> BitVec<u64, Lsb0> {
    let n = srcs.iter().map(|s| s.len()).min().unwrap_or(0) * 64;
    let views: Vec<_> = srcs.iter().map(|s| bits(s)).collect();
    (0..n).map(|j| views.iter().all(|v| v[j])).collect()
}

/// `dst` after `dst[j] = op(dst[j], src[j])` bit by bit over the shorter length.
fn oracle_binary(dst: &[u64], src: &[u64], op: fn(bool, bool) -> bool) -> Vec<u64> {
    let mut out = BitVec::<u64, Lsb0>::from_slice(dst);
    let n = dst.len().min(src.len()) * 64;
    let s = bits(src);
    for j in 0..n {
        let v = op(out[j], s[j]);
        out.set(j, v);
    }
    out.into_vec()
}

/// `dst` after the AND of `srcs` is written over the shortest length.
fn oracle_and_many_into(dst: &[u64], srcs: &[&[u64]]) -> Vec<u64> {
    let and = oracle_and(srcs);
    let mut out = BitVec::<u64, Lsb0>::from_slice(dst);
    for j in 0..and.len().min(out.len()) {
        out.set(j, and[j]);
    }
    out.into_vec()
}

/// What a visitor that stops after `stop` items (bits or words) sees of `positions`, and
/// the flow returned.
fn oracle_visit<T: Clone>(positions: Vec<T>, stop: Option<usize>) -> (Vec<T>, ControlFlow<()>) {
    match stop {
        Some(n) if positions.len() >= n && n > 0 => {
            (positions[..n].to_vec(), ControlFlow::Break(()))
        }
        _ => (positions, ControlFlow::Continue(())),
    }
}

fn ones(bits: &BitSlice<u64, Lsb0>, base: usize) -> Vec<usize> {
    bits.iter_ones().map(|j| base + j).collect()
}

/// The non-zero words of `bits` and their indexes, in order, as the word walks report them.
fn nonzero_words(bits: &BitSlice<u64, Lsb0>) -> Vec<(u64, usize)> {
    let mut out: Vec<(u64, usize)> = Vec::new();
    for j in bits.iter_ones() {
        match out.last_mut() {
            Some((word, i)) if *i == j / 64 => *word |= 1 << (j % 64),
            _ => out.push((1 << (j % 64), j / 64)),
        }
    }
    out
}

// ---------------------------------------------------------------------------------------

/// Runs `f` with a visitor that records positions and breaks after `stop` of them.
fn visit_with(
    stop: Option<usize>,
    f: impl FnOnce(&mut dyn FnMut(usize) -> ControlFlow<()>) -> ControlFlow<()>,
) -> (Vec<usize>, ControlFlow<()>) {
    let mut seen = Vec::new();
    let flow = f(&mut |p| {
        seen.push(p);
        match stop {
            Some(n) if n > 0 && seen.len() >= n => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    });
    (seen, flow)
}

/// [`visit_with`] for the word walks: records `(word, index)` pairs.
fn visit_words_with(
    stop: Option<usize>,
    f: impl FnOnce(&mut dyn FnMut(u64, usize) -> ControlFlow<()>) -> ControlFlow<()>,
) -> (Vec<(u64, usize)>, ControlFlow<()>) {
    let mut seen = Vec::new();
    let flow = f(&mut |w, i| {
        seen.push((w, i));
        match stop {
            Some(n) if n > 0 && seen.len() >= n => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    });
    (seen, flow)
}

fn mismatch<T: std::fmt::Debug>(label: &str, op: &str, case: &Case, got: T, want: T) -> ! {
    panic!(
        "kernel mismatch: backend `{label}`, operation `{op}`\n  got:  {got:?}\n  want: {want:?}\n  inputs: {case:#?}"
    );
}

fn check_eq<T: std::fmt::Debug + PartialEq>(label: &str, op: &str, case: &Case, got: T, want: T) {
    if got != want {
        mismatch(label, op, case, got, want);
    }
}

/// The expected answers, computed once per input.
struct Expected {
    and_into: Vec<u64>,
    and_not_into: Vec<u64>,
    or_into: Vec<u64>,
    popcount: u64,
    any: bool,
    set_bits: (Vec<usize>, ControlFlow<()>),
    nonzero_words: (Vec<(u64, usize)>, ControlFlow<()>),
    and_many_into: Vec<u64>,
    and_many_count: u64,
    and_many_any: bool,
    and_many_bits: (Vec<usize>, ControlFlow<()>),
    and_many_words: (Vec<(u64, usize)>, ControlFlow<()>),
}

impl Expected {
    fn new(case: &Case) -> Expected {
        let srcs = case.srcs();
        let first: &[u64] = srcs.first().copied().unwrap_or(&[]);
        let second: &[u64] = srcs.get(1).copied().unwrap_or(first);
        let dst = &case.dst_init;
        let and = oracle_and(&srcs);
        Expected {
            and_into: oracle_binary(dst, first, |d, s| d & s),
            and_not_into: oracle_binary(dst, second, |d, s| d & !s),
            or_into: oracle_binary(dst, first, |d, s| d | s),
            popcount: bits(first).count_ones() as u64,
            any: bits(first).any(),
            set_bits: oracle_visit(ones(bits(first), case.base), case.stop),
            nonzero_words: oracle_visit(nonzero_words(bits(first)), case.stop),
            and_many_into: oracle_and_many_into(dst, &srcs),
            and_many_count: and.count_ones() as u64,
            and_many_any: and.any(),
            and_many_bits: oracle_visit(ones(&and, case.base), case.stop),
            and_many_words: oracle_visit(nonzero_words(&and), case.stop),
        }
    }
}

/// A two-operand kernel operation: its name, a call of it, its source and the oracle's answer.
type BinaryCase<'a, K> = (
    &'static str,
    fn(K, &mut [u64], &[u64]),
    &'a [u64],
    &'a Vec<u64>,
);

/// Every operation of `k` against the oracle; the destination's padding must stay put.
fn check_kernel<K: Kernel>(k: K, label: &str, case: &Case, want: &Expected) {
    let srcs = case.srcs();
    let first: &[u64] = srcs.first().copied().unwrap_or(&[]);
    let second: &[u64] = srcs.get(1).copied().unwrap_or(first);
    let pad = case.dst_pad;

    let binary: [BinaryCase<'_, K>; 3] = [
        (
            "and_into",
            |k, d, s| k.and_into(d, s),
            first,
            &want.and_into,
        ),
        (
            "and_not_into",
            |k, d, s| k.and_not_into(d, s),
            second,
            &want.and_not_into,
        ),
        ("or_into", |k, d, s| k.or_into(d, s), first, &want.or_into),
    ];
    for (op, run, src, expected) in binary {
        let mut buf = case.dst_buffer();
        run(k, &mut buf[pad..], src);
        check_eq(label, op, case, &buf[pad..], &expected[..]);
        check_eq(
            label,
            &format!("{op} (padding before dst)"),
            case,
            &buf[..pad],
            &case.dst_buffer()[..pad],
        );
    }

    check_eq(label, "popcount", case, k.popcount(first), want.popcount);
    check_eq(label, "any", case, k.any(first), want.any);
    let got = visit_with(case.stop, |v| k.for_each_set_bit(first, case.base, v));
    check_eq(label, "for_each_set_bit", case, &got, &want.set_bits);
    let got = visit_words_with(case.stop, |v| k.for_each_nonzero_word(first, v));
    check_eq(
        label,
        "for_each_nonzero_word",
        case,
        &got,
        &want.nonzero_words,
    );

    let mut buf = case.dst_buffer();
    k.and_many_into(&mut buf[pad..], &srcs);
    check_eq(
        label,
        "and_many_into",
        case,
        &buf[pad..],
        &want.and_many_into[..],
    );
    check_eq(
        label,
        "and_many_count",
        case,
        k.and_many_count(&srcs),
        want.and_many_count,
    );
    check_eq(
        label,
        "and_many_any",
        case,
        k.and_many_any(&srcs),
        want.and_many_any,
    );
    let got = visit_with(case.stop, |v| k.and_many_for_each(&srcs, case.base, v));
    check_eq(label, "and_many_for_each", case, &got, &want.and_many_bits);
    let got = visit_words_with(case.stop, |v| k.and_many_for_each_word(&srcs, v));
    check_eq(
        label,
        "and_many_for_each_word",
        case,
        &got,
        &want.and_many_words,
    );
}

fuzz_target!(|input: Input| {
    let case = Case::new(&input);
    let want = Expected::new(&case);
    check_kernel(Scalar, "scalar (core)", &case, &want);
    for backend in Backend::available() {
        let Some(k) = AnyKernel::new(backend) else {
            panic!("Backend::available() lists {backend} but AnyKernel::new refuses it");
        };
        check_eq(backend.name(), "name", &case, k.name(), backend.name());
        check_kernel(k, backend.name(), &case, &want);
        if Dispatched::force(backend).is_err() {
            panic!("Backend::available() lists {backend} but Dispatched::force refuses it");
        }
        check_kernel(Dispatched, &format!("dispatched->{backend}"), &case, &want);
    }
    Dispatched::reset();
    check_kernel(Dispatched, "dispatched (auto)", &case, &want);
});
