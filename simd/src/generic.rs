//! Every kernel algorithm, written once over the small [`Vector`] trait.
//!
//! A backend supplies a `Vector` type (a register of `LANES` words) and instantiates these
//! functions inside its `#[target_feature]` entry points. Everything here is
//! `#[inline(always)]`, so after inlining the intrinsics end up in a function compiled
//! with the backend's features, where they can inline too.
//!
//! Shape of every loop: a main loop over 4 vectors per iteration (2 for the in-place
//! operations), a loop over single vectors, then a scalar tail of fewer than `LANES`
//! words. The fused `and_many_*` forms keep the AND in registers and never write it to
//! memory; set-bit iteration hands back only the non-zero words, a [`Batch`] at a time.
//!
//! # Safety, for the whole module
//!
//! Every `unsafe fn` here has one obligation beyond its own pointer rules: the CPU running
//! it must support the target features of the `Vector` type it is instantiated with (the
//! backend value proves it; see each backend's `new`).

use core::marker::PhantomData;
use core::ops::ControlFlow;

use slicemask::kernel::{visit_word, BitVisitor, WordVisitor};

use crate::table::{Batch, BATCH};
use crate::vector::Vector;

// ---------------------------------------------------------------------------------------
// Sources: where the ANDed words come from.

/// The AND of one or more equally long word slices, read without materialising it.
pub(crate) trait Sources: Copy {
    /// Whether a fused scan reads the first two sources first and the others only where
    /// those two leave a bit: for the many sources of a 3D prefix/suffix plan (six), whose
    /// first two, one axis's pair, are zero over most of a large curve-ordered index
    /// (10^6 objects: 10% faster box queries). A few sources are read at once: with
    /// random ids the first two rarely clear a whole group of words, and waiting on them
    /// made 3D cell queries at 65,536 objects 1.6x slower.
    const HEAD_FIRST: bool;
    /// Words available in every source.
    fn len(self) -> usize;
    /// The AND of the registers at word `i` of every source.
    ///
    /// # Safety
    ///
    /// `i + V::LANES <= self.len()`; the CPU must support `V`'s features.
    unsafe fn load_and<V: Vector>(self, i: usize) -> V;
    /// The AND of the registers at word `i` of the first two sources (of all of them when
    /// there are fewer): in a query's plan the two masks of one axis, whose AND alone is
    /// zero for most words of a large index. By default (no head-first reading) the AND
    /// of every source, so that with [`Sources::load_and_tail`] it is always the full AND.
    ///
    /// # Safety
    ///
    /// As for [`Sources::load_and`].
    #[inline(always)]
    unsafe fn load_and_head<V: Vector>(self, i: usize) -> V {
        // SAFETY: the caller's promise, passed on.
        unsafe { self.load_and(i) }
    }
    /// `head` ANDed with the registers at word `i` of the sources `load_and_head` left out
    /// (by default none).
    ///
    /// # Safety
    ///
    /// As for [`Sources::load_and`].
    #[inline(always)]
    unsafe fn load_and_tail<V: Vector>(self, head: V, _i: usize) -> V {
        head
    }
    /// The AND of word `i` of every source.
    ///
    /// # Safety
    ///
    /// `i < self.len()`.
    unsafe fn word(self, i: usize) -> u64;
}

/// A fixed number of sources, so the AND over them unrolls.
#[derive(Clone, Copy)]
pub(crate) struct Fixed<'a, const K: usize> {
    ptrs: [*const u64; K],
    len: usize,
    _borrow: PhantomData<&'a [u64]>,
}

impl<'a, const K: usize> Fixed<'a, K> {
    /// Borrows `srcs`, cut to the shortest of them.
    #[inline(always)]
    pub(crate) fn new(srcs: [&'a [u64]; K]) -> Self {
        let len = srcs.iter().map(|s| s.len()).min().unwrap_or(0);
        Fixed {
            ptrs: srcs.map(<[u64]>::as_ptr),
            len,
            _borrow: PhantomData,
        }
    }
}

impl<const K: usize> Sources for Fixed<'_, K> {
    const HEAD_FIRST: bool = false;

    #[inline(always)]
    fn len(self) -> usize {
        self.len
    }

    #[inline(always)]
    unsafe fn load_and<V: Vector>(self, i: usize) -> V {
        // SAFETY: every source holds at least `len >= i + LANES` words (the caller's
        // promise about `i`, `new`'s choice of `len`), and the caller vouches for the CPU.
        unsafe {
            let mut v = V::load(self.ptrs[0].add(i));
            for p in &self.ptrs[1..] {
                v = v.and(V::load(p.add(i)));
            }
            v
        }
    }

    #[inline(always)]
    unsafe fn word(self, i: usize) -> u64 {
        // SAFETY: `i < len`, and every source holds at least `len` words.
        self.ptrs
            .iter()
            .fold(!0, |acc, p| acc & unsafe { *p.add(i) })
    }
}

/// Any number of sources (the fallback past [`Fixed`]'s cases).
#[derive(Clone, Copy)]
pub(crate) struct Dyn<'a> {
    srcs: &'a [&'a [u64]],
    len: usize,
}

impl<'a> Dyn<'a> {
    /// Borrows `srcs` (at least one), cut to the shortest of them.
    #[inline(always)]
    pub(crate) fn new(srcs: &'a [&'a [u64]]) -> Self {
        Dyn {
            srcs,
            len: slicemask::kernel::common_len(srcs),
        }
    }
}

impl Sources for Dyn<'_> {
    const HEAD_FIRST: bool = true;

    #[inline(always)]
    fn len(self) -> usize {
        self.len
    }

    #[inline(always)]
    unsafe fn load_and<V: Vector>(self, i: usize) -> V {
        // SAFETY: `srcs` is not empty (`new`'s contract via `with_sources!`), every slice
        // holds at least `len >= i + LANES` words, and the caller vouches for the CPU.
        unsafe {
            let mut v = V::load(self.srcs.get_unchecked(0).as_ptr().add(i));
            for s in self.srcs.get_unchecked(1..) {
                v = v.and(V::load(s.as_ptr().add(i)));
            }
            v
        }
    }

    #[inline(always)]
    unsafe fn load_and_head<V: Vector>(self, i: usize) -> V {
        // SAFETY: as in `load_and`, over the first `min(len, 2)` slices.
        unsafe {
            let mut v = V::load(self.srcs.get_unchecked(0).as_ptr().add(i));
            for s in self.srcs.iter().take(2).skip(1) {
                v = v.and(V::load(s.as_ptr().add(i)));
            }
            v
        }
    }

    #[inline(always)]
    unsafe fn load_and_tail<V: Vector>(self, head: V, i: usize) -> V {
        // SAFETY: as in `load_and`, over the slices after the first two.
        unsafe {
            let mut v = head;
            for s in self.srcs.iter().skip(2) {
                v = v.and(V::load(s.as_ptr().add(i)));
            }
            v
        }
    }

    #[inline(always)]
    unsafe fn word(self, i: usize) -> u64 {
        // SAFETY: `i < len`, and every slice holds at least `len` words.
        self.srcs
            .iter()
            .fold(!0, |acc, s| acc & unsafe { *s.get_unchecked(i) })
    }
}

/// Runs `$body` with `$s` bound to the best [`Sources`] for `$srcs`, or yields `$empty`
/// when there are no sources.
macro_rules! with_sources {
    ($srcs:expr, $empty:expr, |$s:ident| $body:expr) => {
        match $srcs {
            [] => $empty,
            &[a] => {
                let $s = Fixed::new([a]);
                $body
            }
            &[a, b] => {
                let $s = Fixed::new([a, b]);
                $body
            }
            &[a, b, c] => {
                let $s = Fixed::new([a, b, c]);
                $body
            }
            &[a, b, c, d] => {
                let $s = Fixed::new([a, b, c, d]);
                $body
            }
            &[a, b, c, d, e, f] => {
                let $s = Fixed::new([a, b, c, d, e, f]);
                $body
            }
            many => {
                let $s = Dyn::new(many);
                $body
            }
        }
    };
}

// ---------------------------------------------------------------------------------------
// The fused reductions, over any `Sources`.

/// Popcount of the AND of `s`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
unsafe fn count<V: Vector, S: Sources>(s: S) -> u64 {
    let (n, l) = (s.len(), V::LANES);
    let mut i = 0;
    // SAFETY: each load at `j` has `j + LANES <= n` by the loop conditions; the caller
    // vouches for the CPU.
    let mut total = unsafe {
        let mut acc = V::count_new();
        while i + 4 * l <= n {
            let a = s.load_and::<V>(i);
            let b = s.load_and::<V>(i + l);
            let c = s.load_and::<V>(i + 2 * l);
            let d = s.load_and::<V>(i + 3 * l);
            acc = V::count_add4(acc, a, b, c, d);
            i += 4 * l;
        }
        while i + l <= n {
            acc = V::count_add(acc, s.load_and::<V>(i));
            i += l;
        }
        V::count_total(acc)
    };
    while i < n {
        // SAFETY: `i < n`.
        total += u64::from(unsafe { s.word(i) }.count_ones());
        i += 1;
    }
    total
}

/// Whether the AND of `s` has a set bit.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
unsafe fn any_of<V: Vector, S: Sources>(s: S) -> bool {
    let (n, l) = (s.len(), V::LANES);
    let mut i = 0;
    // SAFETY: each load at `j` has `j + LANES <= n` by the loop conditions; the caller
    // vouches for the CPU.
    unsafe {
        while i + 4 * l <= n {
            let a = s.load_and::<V>(i);
            let b = s.load_and::<V>(i + l);
            let c = s.load_and::<V>(i + 2 * l);
            let d = s.load_and::<V>(i + 3 * l);
            if !a.or(b).or(c.or(d)).is_zero() {
                return true;
            }
            i += 4 * l;
        }
        while i + l <= n {
            if !s.load_and::<V>(i).is_zero() {
                return true;
            }
            i += l;
        }
    }
    // SAFETY: `j < n` for every `j` in the range.
    (i..n).any(|j| unsafe { s.word(j) } != 0)
}

impl Batch {
    /// Appends the non-zero words of register `v` (the AND's words `at..at + LANES`).
    ///
    /// # Safety
    ///
    /// `self.len + V::LANES <= BATCH`; the CPU must support `V`'s features.
    #[inline(always)]
    unsafe fn push<V: Vector>(&mut self, v: V, at: usize) {
        const { assert!(V::LANES <= 8) };
        let mut tmp = [0u64; 8];
        // SAFETY: `tmp` has room for `LANES <= 8` words; the caller vouches for the CPU.
        unsafe { v.store(tmp.as_mut_ptr()) };
        for (j, &w) in tmp[..V::LANES].iter().enumerate() {
            // Branch-free: always write, keep only if non-zero (there is room for all).
            let k = self.len.min(BATCH - 1);
            self.idx[k] = at + j;
            self.words[k] = w;
            self.len += usize::from(w != 0);
        }
    }
}

/// Fills `out` with the non-zero words of the AND of `s` from word `from` on, until the
/// end or until `out` is full; skips all-zero stretches four registers at a time.
///
/// # Safety
///
/// `from <= s.len()`; the CPU must support `V`'s features.
#[inline(always)]
unsafe fn next_batch<V: Vector, S: Sources>(s: S, from: usize, out: &mut Batch) {
    let (n, l) = (s.len(), V::LANES);
    out.len = 0;
    out.end = n;
    let mut i = from;
    // SAFETY: each load at `j` has `j + LANES <= n` (the loop conditions), each `push`
    // has room for `LANES` more words (the loop conditions), and the caller vouches for
    // the CPU.
    unsafe {
        while i + 4 * l <= n && out.len + 4 * l <= BATCH {
            let (a, b, c, d) = if S::HEAD_FIRST {
                // The first two sources first; where their AND is zero the others are
                // not read.
                let a = s.load_and_head::<V>(i);
                let b = s.load_and_head::<V>(i + l);
                let c = s.load_and_head::<V>(i + 2 * l);
                let d = s.load_and_head::<V>(i + 3 * l);
                if a.or(b).or(c.or(d)).is_zero() {
                    i += 4 * l;
                    continue;
                }
                (
                    s.load_and_tail::<V>(a, i),
                    s.load_and_tail::<V>(b, i + l),
                    s.load_and_tail::<V>(c, i + 2 * l),
                    s.load_and_tail::<V>(d, i + 3 * l),
                )
            } else {
                (
                    s.load_and::<V>(i),
                    s.load_and::<V>(i + l),
                    s.load_and::<V>(i + 2 * l),
                    s.load_and::<V>(i + 3 * l),
                )
            };
            if !a.or(b).or(c.or(d)).is_zero() {
                for (r, v) in [a, b, c, d].into_iter().enumerate() {
                    if !v.is_zero() {
                        out.push(v, i + r * l);
                    }
                }
            }
            i += 4 * l;
        }
        while i + l <= n && out.len + l <= BATCH {
            let v = s.load_and::<V>(i);
            if !v.is_zero() {
                out.push(v, i);
            }
            i += l;
        }
    }
    if i + l <= n {
        // Full: the caller comes back for the rest.
        out.next = i;
        return;
    }
    // Fewer than `LANES` words are left.
    while i < n && out.len < BATCH {
        // SAFETY: `i < n`.
        let w = unsafe { s.word(i) };
        if w != 0 {
            out.idx[out.len] = i;
            out.words[out.len] = w;
            out.len += 1;
        }
        i += 1;
    }
    out.next = i;
}

/// Walks the bits of the batches `fill(from, batch)` produces, from word 0 to the end,
/// reporting bit `b` of word `i` as `base + 64 * i + b`. Inlined into the `Kernel`
/// methods, so the visitor is called directly from the caller's code.
#[inline(always)]
pub(crate) fn visit_batches(
    fill: impl FnMut(usize, &mut Batch),
    base: usize,
    visit: &mut BitVisitor<'_>,
) -> ControlFlow<()> {
    walk_batches(fill, |w, i| visit_word(w, base + 64 * i, visit))
}

/// Walks the non-zero words of the batches `fill(from, batch)` produces, from word 0 to
/// the end, as `visit(word, i)`.
#[inline(always)]
pub(crate) fn visit_word_batches(
    fill: impl FnMut(usize, &mut Batch),
    visit: &mut WordVisitor<'_>,
) -> ControlFlow<()> {
    walk_batches(fill, visit)
}

/// The loop of [`visit_batches`] and [`visit_word_batches`]: `on_word(word, i)` for every
/// word the batches hold, in order.
#[inline(always)]
fn walk_batches(
    mut fill: impl FnMut(usize, &mut Batch),
    mut on_word: impl FnMut(u64, usize) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let mut batch = Batch::new();
    let mut from = 0;
    loop {
        fill(from, &mut batch);
        let len = batch.len.min(BATCH);
        for (&i, &w) in batch.idx[..len].iter().zip(&batch.words[..len]) {
            on_word(w, i)?;
        }
        // `next` only grows; a stalled or finished scan ends the walk.
        if batch.next >= batch.end || (batch.next <= from && len == 0) {
            return ControlFlow::Continue(());
        }
        from = batch.next;
    }
}

/// `dst[i] = AND of s at i`, for `i < min(dst.len(), s.len())`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
unsafe fn and_sources_into<V: Vector, S: Sources>(dst: &mut [u64], s: S) {
    let (n, l) = (dst.len().min(s.len()), V::LANES);
    let out = dst.as_mut_ptr();
    let mut i = 0;
    // SAFETY: each access at `j` has `j + LANES <= n`, within `dst` and every source;
    // `dst` is a unique borrow, so it overlaps no source. The caller vouches for the CPU.
    unsafe {
        while i + 4 * l <= n {
            let a = s.load_and::<V>(i);
            let b = s.load_and::<V>(i + l);
            let c = s.load_and::<V>(i + 2 * l);
            let d = s.load_and::<V>(i + 3 * l);
            a.store(out.add(i));
            b.store(out.add(i + l));
            c.store(out.add(i + 2 * l));
            d.store(out.add(i + 3 * l));
            i += 4 * l;
        }
        while i + l <= n {
            s.load_and::<V>(i).store(out.add(i));
            i += l;
        }
    }
    for (j, d) in (i..n).zip(&mut dst[i..n]) {
        // SAFETY: `j < n`.
        *d = unsafe { s.word(j) };
    }
}

// ---------------------------------------------------------------------------------------
// The in-place binary operations.

/// A lane-wise binary operation `dst = op(dst, src)`.
pub(crate) trait BinOp {
    /// The operation on registers.
    ///
    /// # Safety
    ///
    /// The CPU must support `V`'s features.
    unsafe fn vector<V: Vector>(d: V, s: V) -> V;
    /// The operation on words.
    fn word(d: u64, s: u64) -> u64;
}

/// `dst & src`.
pub(crate) struct And;
/// `dst & !src`.
pub(crate) struct AndNot;
/// `dst | src`.
pub(crate) struct Or;

impl BinOp for And {
    #[inline(always)]
    unsafe fn vector<V: Vector>(d: V, s: V) -> V {
        // SAFETY: the caller vouches for the CPU.
        unsafe { d.and(s) }
    }
    #[inline(always)]
    fn word(d: u64, s: u64) -> u64 {
        d & s
    }
}

impl BinOp for AndNot {
    #[inline(always)]
    unsafe fn vector<V: Vector>(d: V, s: V) -> V {
        // SAFETY: the caller vouches for the CPU.
        unsafe { d.and_not(s) }
    }
    #[inline(always)]
    fn word(d: u64, s: u64) -> u64 {
        d & !s
    }
}

impl BinOp for Or {
    #[inline(always)]
    unsafe fn vector<V: Vector>(d: V, s: V) -> V {
        // SAFETY: the caller vouches for the CPU.
        unsafe { d.or(s) }
    }
    #[inline(always)]
    fn word(d: u64, s: u64) -> u64 {
        d | s
    }
}

/// `dst[i] = O(dst[i], src[i])` over the shorter length.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
unsafe fn binary_into<V: Vector, O: BinOp>(dst: &mut [u64], src: &[u64]) {
    let (n, l) = (dst.len().min(src.len()), V::LANES);
    let (out, inp) = (dst.as_mut_ptr(), src.as_ptr());
    let mut i = 0;
    // SAFETY: each access at `j` has `j + LANES <= n`, within both slices; `dst` is a
    // unique borrow, so it cannot overlap `src`. The caller vouches for the CPU.
    unsafe {
        while i + 2 * l <= n {
            let a = O::vector(V::load(out.add(i)), V::load(inp.add(i)));
            let b = O::vector(V::load(out.add(i + l)), V::load(inp.add(i + l)));
            a.store(out.add(i));
            b.store(out.add(i + l));
            i += 2 * l;
        }
        while i + l <= n {
            O::vector(V::load(out.add(i)), V::load(inp.add(i))).store(out.add(i));
            i += l;
        }
    }
    for (d, &s) in dst[i..n].iter_mut().zip(&src[i..n]) {
        *d = O::word(*d, s);
    }
}

// ---------------------------------------------------------------------------------------
// The kernel operations, one per `Kernel` method.

/// `dst[i] &= src[i]`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_into<V: Vector>(dst: &mut [u64], src: &[u64]) {
    // SAFETY: passed on from the caller.
    unsafe { binary_into::<V, And>(dst, src) }
}

/// `dst[i] &= !src[i]`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_not_into<V: Vector>(dst: &mut [u64], src: &[u64]) {
    // SAFETY: passed on from the caller.
    unsafe { binary_into::<V, AndNot>(dst, src) }
}

/// `dst[i] |= src[i]`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn or_into<V: Vector>(dst: &mut [u64], src: &[u64]) {
    // SAFETY: passed on from the caller.
    unsafe { binary_into::<V, Or>(dst, src) }
}

/// Number of set bits.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn popcount<V: Vector>(words: &[u64]) -> u64 {
    // SAFETY: passed on from the caller.
    unsafe { count::<V, _>(Fixed::new([words])) }
}

/// Whether any bit is set.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn any<V: Vector>(words: &[u64]) -> bool {
    // SAFETY: passed on from the caller.
    unsafe { any_of::<V, _>(Fixed::new([words])) }
}

/// The next non-zero words of `words` from `from` on (see [`Batch`]).
///
/// # Safety
///
/// `from <= words.len()`; the CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn next_nonzero<V: Vector>(words: &[u64], from: usize, out: &mut Batch) {
    // SAFETY: passed on from the caller.
    unsafe { next_batch::<V, _>(Fixed::new([words]), from, out) }
}

/// `dst[i] = srcs[0][i] & srcs[1][i] & ...`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_many_into<V: Vector>(dst: &mut [u64], srcs: &[&[u64]]) {
    // SAFETY: passed on from the caller.
    with_sources!(srcs, (), |s| unsafe { and_sources_into::<V, _>(dst, s) })
}

/// Popcount of the AND of `srcs`.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_many_count<V: Vector>(srcs: &[&[u64]]) -> u64 {
    // SAFETY: passed on from the caller.
    with_sources!(srcs, 0, |s| unsafe { count::<V, _>(s) })
}

/// Whether the AND of `srcs` has a set bit.
///
/// # Safety
///
/// The CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_many_any<V: Vector>(srcs: &[&[u64]]) -> bool {
    // SAFETY: passed on from the caller.
    with_sources!(srcs, false, |s| unsafe { any_of::<V, _>(s) })
}

/// The next non-zero words of the AND of `srcs` from `from` on (see [`Batch`]).
///
/// # Safety
///
/// `from <= common_len(srcs)`; the CPU must support `V`'s features.
#[inline(always)]
pub(crate) unsafe fn and_many_next<V: Vector>(srcs: &[&[u64]], from: usize, out: &mut Batch) {
    if srcs.is_empty() {
        out.len = 0;
        out.next = 0;
        out.end = 0;
        return;
    }
    // SAFETY: passed on from the caller.
    with_sources!(srcs, (), |s| unsafe { next_batch::<V, _>(s, from, out) })
}
