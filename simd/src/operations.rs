//! The list of kernel operations, written once.
//!
//! Every place that must name each operation (the dispatch [`Table`](crate::table), the
//! scalar and detect tables, the backends' entry points and `Kernel` impls, and the
//! forwarding impls of `AnyKernel` and `Dispatched`) is generated from
//! [`kernel_operations!`], so adding an operation means adding one line here (and its
//! algorithm in `generic.rs`).

/// Calls `$callback! { $($prefix)* plain [..] walks [..] }` with every kernel operation.
///
/// - `plain`: `name(args) -> ret, len: words;` — the same name and signature in
///   `slicemask::Kernel`, in the table and in `generic.rs`; `words` is how many words the
///   call works on (`Dispatched` runs calls of at most one word inline in `Scalar`).
/// - `walks`: `method, word_method / next(args), len: words;` — the set-bit iterations.
///   The `Kernel` methods `method(args, base, visit)` (a bit at a time) and
///   `word_method(args, visit)` (a non-zero word at a time) walk the batches of non-zero
///   words that the table entry and generic function `next(args, from, out)` produce (so
///   the visitor is called from inlined code, not from a `#[target_feature]` function).
///
/// The callback must be in scope by its bare name where this is invoked.
macro_rules! kernel_operations {
    ($callback:ident! { $($prefix:tt)* }) => {
        $callback! {
            $($prefix)*
            plain [
                and_into(dst: &mut [u64], src: &[u64]) -> (), len: dst.len().min(src.len());
                and_not_into(dst: &mut [u64], src: &[u64]) -> (), len: dst.len().min(src.len());
                or_into(dst: &mut [u64], src: &[u64]) -> (), len: dst.len().min(src.len());
                popcount(words: &[u64]) -> u64, len: words.len();
                any(words: &[u64]) -> bool, len: words.len();
                and_many_into(dst: &mut [u64], srcs: &[&[u64]]) -> (),
                    len: dst.len().min(::slicemask::kernel::common_len(srcs));
                and_many_count(srcs: &[&[u64]]) -> u64,
                    len: ::slicemask::kernel::common_len(srcs);
                and_many_any(srcs: &[&[u64]]) -> bool,
                    len: ::slicemask::kernel::common_len(srcs);
            ]
            walks [
                for_each_set_bit, for_each_nonzero_word / next_nonzero(words: &[u64]),
                    len: words.len();
                and_many_for_each, and_many_for_each_word / and_many_next(srcs: &[&[u64]]),
                    len: ::slicemask::kernel::common_len(srcs);
            ]
        }
    };
}
pub(crate) use kernel_operations;
