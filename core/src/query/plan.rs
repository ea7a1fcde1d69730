//! Every mask query, written once: a *plan* is an AND of terms, each term the OR of a run
//! of consecutive masks; a *sink* consumes the result words (visit, count, any, copy).
//!
//! - plain layout: a slice range `a..=b` on an axis is one term of `b - a + 1` masks;
//! - prefix/suffix layout: it is two one-mask terms, `H[a]` and `L[b]`.
//!
//! Evaluation takes one of three paths: one word (`W = 1`, inline, no dispatch); every term a
//! single mask (the fused kernel forms, no intermediate words); otherwise chunks of words
//! on the stack. With summaries, only the words whose summary bits survive the AND are
//! read at all.

use core::ops::ControlFlow;

use crate::index::MAX_DIMS;
use crate::kernel::{visit_word, BitVisitor, Kernel};
use crate::layout::Layout;
use crate::{BinaryMasks, CellRange, Storage};

/// Words evaluated per step of a chunked query: two stack buffers of this many words.
const CHUNK: usize = 64;

/// The OR of masks `first..first + count`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Term {
    first: usize,
    count: usize,
}

/// An AND of at most `2·D` terms.
pub(crate) type Plan = heapless::Vec<Term, { 2 * MAX_DIMS }>;

/// What a query does with its result words.
pub(crate) trait Sink<K: Kernel> {
    /// Consumes result words; `base` is the id of bit 0 of `words[0]`.
    fn words(&mut self, kernel: K, words: &[u64], base: usize) -> ControlFlow<()>;
    /// Consumes the AND of `srcs` without it being written anywhere.
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()>;
}

/// Calls a visitor with every id.
pub(crate) struct Visit<'a, 'b>(pub &'a mut BitVisitor<'b>);

impl<K: Kernel> Sink<K> for Visit<'_, '_> {
    fn words(&mut self, kernel: K, words: &[u64], base: usize) -> ControlFlow<()> {
        if let [word] = words {
            return visit_word(*word, base, self.0);
        }
        kernel.for_each_set_bit(words, base, self.0)
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        kernel.and_many_for_each(srcs, base, self.0)
    }
}

/// Counts the ids.
pub(crate) struct Count(pub u64);

impl<K: Kernel> Sink<K> for Count {
    fn words(&mut self, kernel: K, words: &[u64], _: usize) -> ControlFlow<()> {
        self.0 += kernel.popcount(words);
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], _: usize) -> ControlFlow<()> {
        self.0 += kernel.and_many_count(srcs);
        ControlFlow::Continue(())
    }
}

/// Stops at the first id.
pub(crate) struct Any;

impl<K: Kernel> Sink<K> for Any {
    fn words(&mut self, kernel: K, words: &[u64], _: usize) -> ControlFlow<()> {
        if kernel.any(words) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], _: usize) -> ControlFlow<()> {
        if kernel.and_many_any(srcs) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Copies the result mask into a buffer of `W` zeroed words.
pub(crate) struct CopyInto<'a>(pub &'a mut [u64]);

impl<K: Kernel> Sink<K> for CopyInto<'_> {
    fn words(&mut self, _: K, words: &[u64], base: usize) -> ControlFlow<()> {
        let at = base / 64;
        self.0[at..at + words.len()].copy_from_slice(words);
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        kernel.and_many_into(&mut self.0[base / 64..], srcs);
        ControlFlow::Continue(())
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The plan of the objects covering some cell of `range` (all in the grid).
    pub(crate) fn plan(&self, range: &CellRange<D>) -> Plan {
        let mut plan = Plan::new();
        for axis in 0..D {
            let (lo, hi) = (range.lo[axis], range.hi[axis]);
            // At most 2 terms per axis and D <= MAX_DIMS: the pushes always fit.
            match self.options.layout {
                Layout::Slices => {
                    let first = self.low_mask_index(axis, lo);
                    let count = (hi - lo) as usize + 1;
                    let _ = plan.push(Term { first, count });
                }
                Layout::PrefixSuffix => {
                    let high = self.high_mask_index(axis, lo);
                    let low = self.low_mask_index(axis, hi);
                    let _ = plan.push(Term {
                        first: high,
                        count: 1,
                    });
                    let _ = plan.push(Term {
                        first: low,
                        count: 1,
                    });
                }
            }
        }
        plan
    }

    /// Word `i` of the plan's result.
    #[inline(always)]
    fn plan_word(&self, plan: &Plan, i: usize) -> u64 {
        plan.iter().fold(!0u64, |acc, t| {
            acc & (t.first..t.first + t.count).fold(0u64, |o, m| o | self.mask(m)[i])
        })
    }

    /// Summary word `j` of the plan's result: a superset of its non-zero words.
    #[inline(always)]
    fn plan_summary_word(&self, plan: &Plan, j: usize) -> u64 {
        plan.iter().fold(!0u64, |acc, t| {
            acc & (t.first..t.first + t.count).fold(0u64, |o, m| o | self.summary(m)[j])
        })
    }

    /// Feeds the plan's result, from id `first_id` on, to `sink`.
    pub(crate) fn run_plan(
        &self,
        plan: &Plan,
        first_id: usize,
        sink: &mut impl Sink<K>,
    ) -> ControlFlow<()> {
        let w = self.words_per_mask();
        let first_word = first_id / 64;
        if first_word >= w {
            return ControlFlow::Continue(());
        }
        let head_mask = !0u64 << (first_id % 64);
        if w == 1 {
            let word = self.plan_word(plan, 0) & head_mask;
            return sink.words(self.kernel, &[word], 0);
        }
        if self.options.summaries {
            return self.run_sparse(plan, first_word, head_mask, sink);
        }
        if plan.iter().all(|t| t.count == 1) {
            let mut start = first_word;
            if head_mask != !0 {
                let word = self.plan_word(plan, start) & head_mask;
                sink.words(self.kernel, &[word], 64 * start)?;
                start += 1;
            }
            let mut srcs = heapless::Vec::<&[u64], { 2 * MAX_DIMS }>::new();
            for t in plan {
                let _ = srcs.push(&self.mask(t.first)[start..]);
            }
            return sink.fused(self.kernel, &srcs, 64 * start);
        }
        self.run_chunks(plan, first_word, head_mask, sink)
    }

    /// Only the words whose summary bits survive the AND of the terms' summaries.
    fn run_sparse(
        &self,
        plan: &Plan,
        first_word: usize,
        head_mask: u64,
        sink: &mut impl Sink<K>,
    ) -> ControlFlow<()> {
        let sw = self.summary_words_per_mask();
        for j in first_word / 64..sw {
            let mut candidates = self.plan_summary_word(plan, j);
            if j == first_word / 64 {
                candidates &= !0u64 << (first_word % 64);
            }
            while candidates != 0 {
                let i = 64 * j + candidates.trailing_zeros() as usize;
                candidates &= candidates - 1;
                let mut word = self.plan_word(plan, i);
                if i == first_word {
                    word &= head_mask;
                }
                if word != 0 {
                    sink.words(self.kernel, &[word], 64 * i)?;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// Chunks of up to [`CHUNK`] words evaluated on the stack.
    fn run_chunks(
        &self,
        plan: &Plan,
        first_word: usize,
        head_mask: u64,
        sink: &mut impl Sink<K>,
    ) -> ControlFlow<()> {
        let w = self.words_per_mask();
        let mut acc = [0u64; CHUNK];
        let mut tmp = [0u64; CHUNK];
        let mut start = first_word;
        while start < w {
            let n = CHUNK.min(w - start);
            let acc = &mut acc[..n];
            for (k, term) in plan.iter().enumerate() {
                if k == 0 {
                    self.union_of_term(term, start, acc);
                } else if term.count == 1 {
                    self.kernel
                        .and_into(acc, &self.mask(term.first)[start..start + n]);
                } else {
                    let tmp = &mut tmp[..n];
                    self.union_of_term(term, start, tmp);
                    self.kernel.and_into(acc, tmp);
                }
            }
            if start == first_word {
                acc[0] &= head_mask;
            }
            sink.words(self.kernel, acc, 64 * start)?;
            start += n;
        }
        ControlFlow::Continue(())
    }

    /// `out` = the OR of the term's masks, words `start..start + out.len()`.
    #[inline]
    fn union_of_term(&self, term: &Term, start: usize, out: &mut [u64]) {
        let n = out.len();
        out.copy_from_slice(&self.mask(term.first)[start..start + n]);
        for m in term.first + 1..term.first + term.count {
            self.kernel.or_into(out, &self.mask(m)[start..start + n]);
        }
    }
}
