//! What an entry point hands back: the dispatch [`Table`] of one backend, and the
//! [`Batch`] of non-zero words the set-bit walks are made of.
//!
//! Both sit below the algorithms (`generic.rs` fills batches) and the backends (`arch/`
//! build tables); `dispatch.rs` on top installs and calls the tables.

if_dispatch_table! {
    use crate::backend::Backend;
    use crate::operations::kernel_operations;
}

/// Capacity of a [`Batch`], in non-zero words.
pub(crate) const BATCH: usize = 32;

/// The next non-zero words of an AND, handed from an entry point back to inlined code,
/// which walks their bits with the caller's (then statically known, inlinable) visitor.
///
/// Word `k < len` is the AND's word `idx[k]` (increasing); the scan resumes at word
/// `next`, and is done once `next == end`. Only non-zero words are kept, at most
/// [`BATCH`] of them, so this is never a copy of the AND: one call serves up to 32 words
/// of dense data, or a long stretch of sparse data, instead of one indirect visitor call
/// per set bit (a `#[target_feature]` function cannot inline the visitor).
pub(crate) struct Batch {
    pub(crate) len: usize,
    pub(crate) next: usize,
    pub(crate) end: usize,
    pub(crate) idx: [usize; BATCH],
    pub(crate) words: [u64; BATCH],
}

impl Batch {
    /// An empty batch, to be filled.
    #[inline(always)]
    pub(crate) fn new() -> Batch {
        Batch {
            len: 0,
            next: 0,
            end: 0,
            idx: [0; BATCH],
            words: [0; BATCH],
        }
    }
}

if_dispatch_table! {
    /// Generates [`Table`] from the operation list.
    macro_rules! define_table {
        (
            plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
            walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
        ) => {
            /// One backend's entry points, one per kernel operation; the set-bit walks are
            /// represented by their batch producers (`next(args, from, out)`, which need
            /// `from <=` the walked length).
            ///
            /// The pointers are `unsafe fn` because a SIMD backend's entry points need its CPU
            /// features. A table is only reached through `table` (in `dispatch.rs`), which
            /// checks availability first, so calling through a reachable table is sound.
            pub(crate) struct Table {
                /// Whose table this is.
                pub(crate) backend: Backend,
                $(pub(crate) $op: unsafe fn($($ty),*) -> $ret,)*
                $(pub(crate) $next: unsafe fn($($wty,)* usize, &mut Batch),)*
            }
        };
    }

    kernel_operations!(define_table! {});
}
