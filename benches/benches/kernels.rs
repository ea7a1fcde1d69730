//! Kernel throughput: the AND of 3 slice masks, fused with popcount, any-test or set-bit
//! iteration, for every backend this CPU runs plus `Dispatched`.
//!
//! Sizes are objects per mask (`p`), so `p / 64` words per mask; the reported throughput
//! is bytes of mask data read (`3 * words * 8`), i.e. GB/s over the three inputs.
//!
//! ```text
//! cargo bench -p slicemask-benches --bench kernels            # short timings, all groups
//! cargo bench -p slicemask-benches --bench kernels -- --test  # one iteration each (CI)
//! ```

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use slicemask::Kernel;
use slicemask_simd::{AnyKernel, Backend, Dispatched};

/// Objects per mask.
const SIZES: [usize; 5] = [64, 1024, 4096, 65_536, 1_048_576];

/// xorshift64: fixed-seed mask words.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Three masks of `words` words each.
struct Masks {
    a: Vec<u64>,
    b: Vec<u64>,
    c: Vec<u64>,
}

impl Masks {
    fn srcs(&self) -> [&[u64]; 3] {
        [&self.a, &self.b, &self.c]
    }

    /// Random masks, each bit set with probability 1/2 (the AND has 1/8 of the bits).
    fn random(words: usize, seed: u64) -> Masks {
        let mut rng = Rng(seed);
        let mut mask = || (0..words).map(|_| rng.next()).collect::<Vec<u64>>();
        Masks {
            a: mask(),
            b: mask(),
            c: mask(),
        }
    }

    /// Pairwise overlapping masks whose AND is all zero, so `and_many_any` has to read
    /// every word before it can answer `false`.
    fn disjoint(words: usize) -> Masks {
        let Masks { a, b, c } = Masks::random(words, 3);
        let c = c
            .iter()
            .zip(a.iter().zip(&b))
            .map(|(c, (a, b))| c & !(a & b))
            .collect();
        Masks { a, b, c }
    }

    /// Random `a` and `b`; `c` has one bit per 64 words, placed inside `a & b`: the AND
    /// has about one set bit per 64 words (4096 objects).
    fn sparse(words: usize) -> Masks {
        let Masks { mut a, mut b, .. } = Masks::random(words, 5);
        let mut rng = Rng(9);
        let mut c = vec![0u64; words];
        for i in (0..words).step_by(64) {
            let bit = 1u64 << (rng.next() % 64);
            a[i] |= bit;
            b[i] |= bit;
            c[i] = bit;
        }
        Masks { a, b, c }
    }

    /// Masks with 7 of 8 bits set: the AND keeps about 2/3 of the bits.
    fn dense(words: usize) -> Masks {
        let mut rng = Rng(11);
        let mut mask = || {
            (0..words)
                .map(|_| !(rng.next() & rng.next() & rng.next()))
                .collect::<Vec<u64>>()
        };
        Masks {
            a: mask(),
            b: mask(),
            c: mask(),
        }
    }
}

/// One benchmarked kernel: a concrete backend, or the dispatching one.
#[derive(Clone, Copy)]
enum Subject {
    Backend(AnyKernel),
    Dispatched,
}

impl Subject {
    fn all() -> Vec<(String, Subject)> {
        let mut all: Vec<(String, Subject)> = Backend::available()
            .filter_map(AnyKernel::new)
            .map(|k| (k.name().to_string(), Subject::Backend(k)))
            .collect();
        all.push((
            format!("dispatched({})", Dispatched::backend()),
            Subject::Dispatched,
        ));
        all
    }
}

/// Runs `$body` with `$k` bound to the subject's kernel (statically typed per arm, so
/// `Dispatched` is measured through its own jump, not through `AnyKernel`'s `match`).
macro_rules! with_subject {
    ($s:expr, |$k:ident| $body:expr) => {
        match $s {
            Subject::Backend($k) => $body,
            Subject::Dispatched => {
                let $k = Dispatched;
                $body
            }
        }
    };
}

/// One benchmark group: `run` on masks made by `make`, for every subject and size.
fn group(
    c: &mut Criterion,
    name: &str,
    make: fn(usize) -> Masks,
    run: fn(Subject, &[&[u64]]) -> u64,
) {
    let subjects = Subject::all();
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_millis(500))
        .sample_size(20);
    for p in SIZES {
        let words = p / 64;
        let masks = make(words);
        let srcs = masks.srcs();
        // Every subject must agree before any is timed.
        let want = run(
            Subject::Backend(AnyKernel::new(Backend::Scalar).unwrap()),
            &srcs,
        );
        g.throughput(Throughput::Bytes((3 * words * 8) as u64));
        for (label, s) in &subjects {
            assert_eq!(run(*s, &srcs), want, "{name}: {label} disagrees at p = {p}");
            g.bench_with_input(BenchmarkId::new(label.as_str(), p), &srcs, |bench, srcs| {
                bench.iter(|| run(*s, black_box(srcs)))
            });
        }
    }
    g.finish();
}

fn count(s: Subject, srcs: &[&[u64]]) -> u64 {
    with_subject!(s, |k| k.and_many_count(srcs))
}

fn any(s: Subject, srcs: &[&[u64]]) -> u64 {
    with_subject!(s, |k| u64::from(k.and_many_any(srcs)))
}

/// Sums the visited positions (so the visitor's work cannot be optimised away).
fn for_each(s: Subject, srcs: &[&[u64]]) -> u64 {
    let mut sum = 0u64;
    let _ = with_subject!(s, |k| k.and_many_for_each(srcs, 0, &mut |b| {
        sum = sum.wrapping_add(b as u64);
        ControlFlow::Continue(())
    }));
    sum
}

fn kernels(c: &mut Criterion) {
    group(c, "and3_count", |w| Masks::random(w, 1), count);
    // The AND is all zero: `any` reads everything (its worst case).
    group(c, "and3_any_all_zero", Masks::disjoint, any);
    group(c, "and3_for_each_sparse", Masks::sparse, for_each);
    group(c, "and3_for_each_dense", Masks::dense, for_each);
}

criterion_group!(benches, kernels);
criterion_main!(benches);
