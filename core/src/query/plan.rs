//! Every mask query, written once: a *plan* is an AND of terms, each term the OR of a run
//! of consecutive masks; a *sink* consumes the result words (visit, count, any, copy).
//!
//! - plain layout: a slice range `a..=b` on an axis is one term of `b - a + 1` masks;
//! - prefix/suffix layout: it is two one-mask terms, `H[a]` and `L[b]`.
//!
//! Evaluation takes one of three paths: a few words (`W = 1`, say: inline, no dispatch);
//! every term a single mask (the fused kernel forms, no intermediate words); otherwise
//! chunks of words on the stack. With summaries the same evaluation runs one level up first, over the
//! summary words, and only the mask words whose summary bits survive are read; with coarse
//! summaries (large indexes) it starts one level higher still.

use core::ops::ControlFlow;

use crate::index::MAX_DIMS;
use crate::kernel::{visit_word, BitVisitor, Kernel};
use crate::layout::Layout;
use crate::{BinaryMasks, CellRange, Storage};

/// Words evaluated per step of a chunked query: two stack buffers of this many words.
/// On bare-metal targets 32 keeps the frame of a chunked query under 1 KiB (firmware
/// stacks are small); elsewhere 64 halves the per-chunk overhead (the compare bench
/// measured box queries at 10^5 objects 1.3-1.6x slower with 32).
const CHUNK: usize = if cfg!(target_os = "none") { 32 } else { 64 };

/// Levels of at most this many words are evaluated inline, word by word.
const INLINE_WORDS: usize = 4;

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

/// Calls a visitor with the ids of every result word after `keep` narrowed the word (the
/// exact test). The non-zero words are gathered [`KEPT_BATCH`] at a time and `keep(word, i)`
/// runs on all of them before any id is visited: tested one by one between visits, each
/// candidate's box load waited for the previous test's branch; a batch at a time, the
/// loads of several words' candidates overlap.
pub(crate) struct VisitKept<'a, 'b, F> {
    pub(crate) keep: F,
    pub(crate) visit: &'a mut BitVisitor<'b>,
    pub(crate) batch: WordBatch<KEPT_BATCH>,
}

impl<F: FnMut(u64, usize) -> u64> VisitKept<'_, '_, F> {
    #[inline(always)]
    fn word(&mut self, word: u64, i: usize) -> ControlFlow<()> {
        if self.batch.push(word, i).is_break() {
            self.flush()?;
            let _ = self.batch.push(word, i);
        }
        ControlFlow::Continue(())
    }

    /// Narrows and visits the gathered words.
    #[inline(always)]
    pub(crate) fn flush(&mut self) -> ControlFlow<()> {
        let len = self.batch.len;
        self.batch.narrow(&mut self.keep);
        self.batch.len = 0;
        for k in 0..len.min(KEPT_BATCH) {
            visit_word(
                self.batch.words[k],
                64 * self.batch.at[k] as usize,
                self.visit,
            )?;
        }
        ControlFlow::Continue(())
    }
}

impl<K: Kernel, F: FnMut(u64, usize) -> u64> Sink<K> for VisitKept<'_, '_, F> {
    fn words(&mut self, _: K, words: &[u64], base: usize) -> ControlFlow<()> {
        for (k, &word) in words.iter().enumerate() {
            self.word(word, base / 64 + k)?;
        }
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        fused_words(kernel, srcs, base, |word, i| self.word(word, i))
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
        for (dst, &src) in self.0.iter_mut().skip(at).zip(words) {
            *dst = src;
        }
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        kernel.and_many_into(self.0.get_mut(base / 64..).unwrap_or_default(), srcs);
        ControlFlow::Continue(())
    }
}

/// Non-zero result words gathered before the exact test of a large index's visitor
/// ([`VisitKept`]): their candidates' box loads overlap.
pub(crate) const KEPT_BATCH: usize = 8;

/// Non-zero result words per refill of a large index's candidate iterator: fewer than
/// [`KEPT_BATCH`], since every word taken shifts the batch (with 8, a growable index's cell
/// ids by the iterator at p = 1,024 cost 831 instructions a query against 678 by the
/// visitor; with 4, 784).
pub(crate) const ITER_BATCH: usize = 4;

/// Keeps the first `N` non-zero result words from where the evaluation starts, in
/// order, and where to resume after them: the iterator's refill, so that it evaluates the
/// plan exactly as the visitor does (kernel, chunks, summaries) instead of word by word.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WordBatch<const N: usize> {
    words: [u64; N],
    /// The word index of each word (`< W <= MAX_WORDS < 2^32`): 4 bytes, a smaller batch
    /// to reset at every refill.
    at: [u32; N],
    len: usize,
    /// The word to evaluate from next; `None` once the plan is used up.
    pub(crate) resume: Option<usize>,
}

impl<const N: usize> WordBatch<N> {
    /// An empty batch that resumes at word 0.
    pub(crate) const START: Self = Self {
        words: [0; N],
        at: [0; N],
        len: 0,
        resume: Some(0),
    };

    /// An empty batch with nothing to resume: what an evaluation that never fills it leaves.
    pub(crate) const DONE: Self = Self {
        resume: None,
        ..Self::START
    };

    /// Takes the first word and its index. A shift of fixed arrays, never an index by a
    /// variable: an iterator with a variable index into its batch stays in memory, the
    /// small path's words included (a fixed index's cell ids at p = 64 measured 30% more
    /// instructions with a cursor).
    #[inline(always)]
    pub(crate) fn take(&mut self) -> Option<(u64, usize)> {
        if self.len == 0 {
            return None;
        }
        let (words, ats) = (self.words, self.at);
        self.words = core::array::from_fn(|k| words.get(k + 1).copied().unwrap_or(0));
        self.at = core::array::from_fn(|k| ats.get(k + 1).copied().unwrap_or(0));
        self.len -= 1;
        let (word, at) = (words.first().copied(), ats.first().copied());
        Some((word.unwrap_or(0), at.unwrap_or(0) as usize))
    }

    /// Replaces every word by `keep(word, its index)` (the exact test), all of them before
    /// any is used, so their candidates' box loads overlap.
    #[inline(always)]
    pub(crate) fn narrow(&mut self, mut keep: impl FnMut(u64, usize) -> u64) {
        for k in 0..self.len.min(N) {
            self.words[k] = keep(self.words[k], self.at[k] as usize);
        }
    }

    /// Adds word `i` if it is non-zero; a full batch stops the evaluation there.
    #[inline(always)]
    pub(crate) fn push(&mut self, word: u64, i: usize) -> ControlFlow<()> {
        if word == 0 {
            return ControlFlow::Continue(());
        }
        let (Some(w), Some(at)) = (self.words.get_mut(self.len), self.at.get_mut(self.len)) else {
            self.resume = Some(i);
            return ControlFlow::Break(());
        };
        (*w, *at) = (word, i as u32);
        self.len += 1;
        ControlFlow::Continue(())
    }
}

impl<K: Kernel, const N: usize> Sink<K> for WordBatch<N> {
    fn words(&mut self, _: K, words: &[u64], base: usize) -> ControlFlow<()> {
        for (k, &word) in words.iter().enumerate() {
            self.push(word, base / 64 + k)?;
        }
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        fused_words(kernel, srcs, base, |word, i| self.push(word, i))
    }
}

/// The fused AND of `srcs` handed to `on_word` a non-zero result word at a time
/// (`on_word(word, i)` for word `i` of the evaluation, bit 0 of word 0 being id `base`),
/// in increasing order, by the kernel's word walk. (Rebuilding the words from the bit walk
/// cost a visitor call per bit; writing the AND a chunk at a time and scanning it measured
/// slower than either: the kernel skips zero words faster.)
#[inline(always)]
fn fused_words<K: Kernel>(
    kernel: K,
    srcs: &[&[u64]],
    base: usize,
    mut on_word: impl FnMut(u64, usize) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let first = base / 64;
    kernel.and_many_for_each_word(srcs, &mut |word, i| on_word(word, first + i))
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
        let masks = self.storage.parts().masks;
        if self.options.summaries && w > 1 {
            // The same evaluation one level up: the plan over the summaries gives the
            // words that can be non-zero; each is then computed from the masks.
            let sw = self.summary_words_per_mask();
            let summaries = self.storage.parts().summaries;
            let mut expand = Expand {
                plan,
                words: masks,
                len: w,
                first_word,
                head_mask,
                inner: sink,
            };
            let head = !0u64 << (first_word % 64);
            let cw = self.coarse_words_per_mask();
            if cw > 0 {
                // One level further up: the coarse summaries give the summary words
                // worth reading.
                let first_summary = first_word / 64;
                let mut expand_summaries = Expand {
                    plan,
                    words: summaries,
                    len: sw,
                    first_word: first_summary,
                    head_mask: head,
                    inner: &mut expand,
                };
                let coarse = self.storage.parts().coarse;
                let coarse_head = !0u64 << (first_summary % 64);
                return self.run_level(
                    plan,
                    coarse,
                    cw,
                    first_summary / 64,
                    coarse_head,
                    &mut expand_summaries,
                );
            }
            return self.run_level(plan, summaries, sw, first_word / 64, head, &mut expand);
        }
        self.run_level(plan, masks, w, first_word, head_mask, sink)
    }

    /// Evaluates the plan over one level of words (`len` words per mask in `words`) from
    /// word `first` on (bits below `head_mask` of it cleared): fused when every term is
    /// one mask, chunked on the stack otherwise.
    fn run_level(
        &self,
        plan: &Plan,
        words: &[u64],
        len: usize,
        first: usize,
        head_mask: u64,
        sink: &mut impl Sink<K>,
    ) -> ControlFlow<()> {
        if len.saturating_sub(first) <= INLINE_WORDS {
            // A few words (W = 1, or one summary word): inline, no kernel call.
            for i in first..len {
                let mut word = plan_word(plan, words, len, i);
                if i == first {
                    word &= head_mask;
                }
                if word != 0 {
                    sink.words(self.kernel, &[word], 64 * i)?;
                }
            }
            return ControlFlow::Continue(());
        }
        if plan.iter().all(|t| t.count == 1) {
            let mut start = first;
            if head_mask != !0 {
                let word = plan_word(plan, words, len, start) & head_mask;
                sink.words(self.kernel, &[word], 64 * start)?;
                start += 1;
            }
            if start >= len {
                return ControlFlow::Continue(());
            }
            let mut srcs = heapless::Vec::<&[u64], { 2 * MAX_DIMS }>::new();
            for t in plan {
                let row = words.get(t.first * len..).unwrap_or_default();
                let _ = srcs.push(row.get(start..len).unwrap_or_default());
            }
            return sink.fused(self.kernel, &srcs, 64 * start);
        }
        self.run_chunks(plan, words, len, first, head_mask, sink)
    }

    /// Chunks of up to [`CHUNK`] words evaluated on the stack.
    fn run_chunks(
        &self,
        plan: &Plan,
        words: &[u64],
        len: usize,
        first: usize,
        head_mask: u64,
        sink: &mut impl Sink<K>,
    ) -> ControlFlow<()> {
        let mut acc = [0u64; CHUNK];
        let mut tmp = [0u64; CHUNK];
        let mut start = first;
        while start < len {
            let n = CHUNK.min(len - start);
            let mask = |m: usize| {
                let from = m * len + start;
                words.get(from..from + n).unwrap_or_default()
            };
            let acc = &mut acc[..n];
            for (k, term) in plan.iter().enumerate() {
                let out: &mut [u64] = if k == 0 { acc } else { &mut tmp[..n] };
                let first = mask(term.first);
                if first.len() < out.len() {
                    // A short source (only a corrupt plan makes one) leaves zeros behind.
                    out.fill(0);
                }
                out.iter_mut().zip(first).for_each(|(o, &x)| *o = x);
                for m in term.first + 1..term.first + term.count {
                    self.kernel.or_into(out, mask(m));
                }
                if k > 0 {
                    self.kernel.and_into(acc, &tmp[..n]);
                }
            }
            if start == first {
                acc[0] &= head_mask;
            }
            sink.words(self.kernel, acc, 64 * start)?;
            start += n;
        }
        ControlFlow::Continue(())
    }
}

/// The sink of a summary level: every surviving summary bit names a word of the level
/// below (a mask word, or a summary word under a coarse one), which is computed and, if
/// non-zero, handed to the inner sink.
struct Expand<'a, S> {
    plan: &'a Plan,
    /// The level below: `len` words per mask.
    words: &'a [u64],
    len: usize,
    first_word: usize,
    head_mask: u64,
    inner: &'a mut S,
}

impl<S> Expand<'_, S> {
    fn word<K: Kernel>(&mut self, kernel: K, i: usize) -> ControlFlow<()>
    where
        S: Sink<K>,
    {
        if i < self.first_word || i >= self.len {
            return ControlFlow::Continue(());
        }
        let mut word = plan_word(self.plan, self.words, self.len, i);
        if i == self.first_word {
            word &= self.head_mask;
        }
        if word == 0 {
            return ControlFlow::Continue(());
        }
        self.inner.words(kernel, &[word], 64 * i)
    }
}

impl<K: Kernel, S: Sink<K>> Sink<K> for Expand<'_, S> {
    fn words(&mut self, kernel: K, words: &[u64], base: usize) -> ControlFlow<()> {
        for (k, &bits) in words.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                let i = base + 64 * k + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                self.word(kernel, i)?;
            }
        }
        ControlFlow::Continue(())
    }
    fn fused(&mut self, kernel: K, srcs: &[&[u64]], base: usize) -> ControlFlow<()> {
        kernel.and_many_for_each(srcs, base, &mut |i| self.word(kernel, i))
    }
}

/// Word `i` of the plan's result, read from one level of flat words (`w` per mask).
#[inline(always)]
fn plan_word(plan: &Plan, masks: &[u64], w: usize, i: usize) -> u64 {
    plan.iter().fold(!0u64, |acc, t| {
        acc & (t.first..t.first + t.count)
            .fold(0u64, |o, m| o | masks.get(m * w + i).copied().unwrap_or(0))
    })
}
