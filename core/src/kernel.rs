//! The kernel interface: the few word-slice operations every query is built from.
//!
//! Every backend (the scalar one here, the SIMD ones in `slicemask-simd`) implements
//! [`Kernel`]; the index and its queries are written once over it. A kernel value is
//! `Copy` and usually zero-sized; for a SIMD backend, holding the value is the proof that
//! the CPU has the feature, so its methods never re-check.
//!
//! Length rule, for every operation: the kernel works on the shortest of the slices it is
//! given (`dst` included) and ignores the rest; an empty `srcs` list means an empty result.
//! No operation panics, whatever the lengths.

use core::ops::ControlFlow;

/// A visitor of set-bit positions; `Break` stops the walk.
pub type BitVisitor<'a> = dyn FnMut(usize) -> ControlFlow<()> + 'a;

/// A visitor of non-zero words, `visit(word, i)` for word `i`; `Break` stops the walk.
pub type WordVisitor<'a> = dyn FnMut(u64, usize) -> ControlFlow<()> + 'a;

/// The AND/OR/popcount work that backends accelerate.
///
/// `base` in the iteration methods is the bit index of word 0: a set bit `b` of word `i`
/// is reported as `base + 64 * i + b`, in increasing order.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Short lower-case backend name, e.g. `"scalar"` or `"avx2"`.
    fn name(self) -> &'static str;
    /// `dst[i] &= src[i]`.
    fn and_into(self, dst: &mut [u64], src: &[u64]);
    /// `dst[i] &= !src[i]`.
    fn and_not_into(self, dst: &mut [u64], src: &[u64]);
    /// `dst[i] |= src[i]`.
    fn or_into(self, dst: &mut [u64], src: &[u64]);
    /// Number of set bits.
    fn popcount(self, words: &[u64]) -> u64;
    /// Whether any bit is set.
    fn any(self, words: &[u64]) -> bool;
    /// Calls `visit` with every set bit's position, stopping early on `Break`.
    fn for_each_set_bit(
        self,
        words: &[u64],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()>;
    /// `dst[i] = srcs[0][i] & srcs[1][i] & ...`.
    fn and_many_into(self, dst: &mut [u64], srcs: &[&[u64]]);
    /// Popcount of the AND of `srcs`, without writing the AND anywhere.
    fn and_many_count(self, srcs: &[&[u64]]) -> u64;
    /// Whether the AND of `srcs` has any bit set, stopping at the first non-zero word.
    fn and_many_any(self, srcs: &[&[u64]]) -> bool;
    /// Visits the set bits of the AND of `srcs`, without writing the AND anywhere.
    fn and_many_for_each(
        self,
        srcs: &[&[u64]],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()>;
    /// Calls `visit(word, i)` with every non-zero word of `words`, in increasing `i`.
    fn for_each_nonzero_word(self, words: &[u64], visit: &mut WordVisitor<'_>) -> ControlFlow<()>;
    /// Calls `visit(word, i)` with every non-zero word of the AND of `srcs`, in increasing
    /// `i`, without writing the AND anywhere: for callers that want whole words (an
    /// iterator's batch, an exact test a word at a time), one call per word, not per bit.
    fn and_many_for_each_word(
        self,
        srcs: &[&[u64]],
        visit: &mut WordVisitor<'_>,
    ) -> ControlFlow<()>;
}

/// The shortest length among `srcs` (0 when there are none).
#[inline(always)]
pub fn common_len(srcs: &[&[u64]]) -> usize {
    match srcs.split_first() {
        None => 0,
        Some((first, rest)) => rest.iter().fold(first.len(), |n, s| n.min(s.len())),
    }
}

/// The AND of word `i` over every slice in `srcs` (`!0` for an empty list); a slice too
/// short to have word `i` reads as zero there, as the length rule says.
#[inline(always)]
pub fn and_word(srcs: &[&[u64]], i: usize) -> u64 {
    srcs.iter()
        .fold(!0u64, |acc, s| acc & s.get(i).copied().unwrap_or(0))
}

/// Visits the set bits of one word; the shared tail of every backend's iteration.
#[inline(always)]
pub fn visit_word(mut word: u64, base: usize, visit: &mut BitVisitor<'_>) -> ControlFlow<()> {
    while word != 0 {
        visit(base.wrapping_add(word.trailing_zeros() as usize))?;
        word &= word.wrapping_sub(1);
    }
    ControlFlow::Continue(())
}

/// The plain-Rust kernel: the reference every other backend is tested against, and the
/// one `no_std` targets without SIMD use. Its loops are simple enough to autovectorise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Scalar;

impl Kernel for Scalar {
    fn name(self) -> &'static str {
        "scalar"
    }

    #[inline]
    fn and_into(self, dst: &mut [u64], src: &[u64]) {
        dst.iter_mut().zip(src).for_each(|(d, s)| *d &= s);
    }

    #[inline]
    fn and_not_into(self, dst: &mut [u64], src: &[u64]) {
        dst.iter_mut().zip(src).for_each(|(d, s)| *d &= !s);
    }

    #[inline]
    fn or_into(self, dst: &mut [u64], src: &[u64]) {
        dst.iter_mut().zip(src).for_each(|(d, s)| *d |= s);
    }

    #[inline]
    fn popcount(self, words: &[u64]) -> u64 {
        words.iter().map(|w| u64::from(w.count_ones())).sum()
    }

    #[inline]
    fn any(self, words: &[u64]) -> bool {
        words.iter().any(|&w| w != 0)
    }

    #[inline]
    fn for_each_set_bit(
        self,
        words: &[u64],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        for (i, &w) in words.iter().enumerate() {
            visit_word(w, base.wrapping_add(64 * i), visit)?;
        }
        ControlFlow::Continue(())
    }

    #[inline]
    fn and_many_into(self, dst: &mut [u64], srcs: &[&[u64]]) {
        let n = common_len(srcs);
        for (i, d) in dst.iter_mut().take(n).enumerate() {
            *d = and_word(srcs, i);
        }
    }

    #[inline]
    fn and_many_count(self, srcs: &[&[u64]]) -> u64 {
        (0..common_len(srcs))
            .map(|i| u64::from(and_word(srcs, i).count_ones()))
            .sum()
    }

    #[inline]
    fn and_many_any(self, srcs: &[&[u64]]) -> bool {
        (0..common_len(srcs)).any(|i| and_word(srcs, i) != 0)
    }

    #[inline]
    fn and_many_for_each(
        self,
        srcs: &[&[u64]],
        base: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        for i in 0..common_len(srcs) {
            visit_word(and_word(srcs, i), base.wrapping_add(64 * i), visit)?;
        }
        ControlFlow::Continue(())
    }

    #[inline]
    fn for_each_nonzero_word(self, words: &[u64], visit: &mut WordVisitor<'_>) -> ControlFlow<()> {
        for (i, &w) in words.iter().enumerate() {
            if w != 0 {
                visit(w, i)?;
            }
        }
        ControlFlow::Continue(())
    }

    #[inline]
    fn and_many_for_each_word(
        self,
        srcs: &[&[u64]],
        visit: &mut WordVisitor<'_>,
    ) -> ControlFlow<()> {
        for i in 0..common_len(srcs) {
            let w = and_word(srcs, i);
            if w != 0 {
                visit(w, i)?;
            }
        }
        ControlFlow::Continue(())
    }
}
