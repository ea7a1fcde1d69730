//! [`backend_kernel!`]: a backend's `#[target_feature]` entry points, its dispatch table
//! and its `Kernel` impl, generated from the operation list.

/// Implements [`slicemask::Kernel`] for a backend type and builds its dispatch table.
///
/// ```text
/// backend_kernel! {
///     kernel: Sse2,                               // the backend type
///     vector: __m128i,                            // its `Vector` register type
///     backend: Sse2,                              // its `Backend` variant
///     entry_attr: target_feature(enable = "sse2"), // on every entry point (or `inline`)
/// }
/// ```
///
/// For every operation of `kernel_operations!` this makes one `unsafe fn` entry point (in
/// a module `entry`) whose body is the generic algorithm, a safe `Kernel` method that
/// calls it (sound because a `$kernel` value exists only on a CPU with the features), and
/// a `TABLE` of the entry points for `dispatch.rs`.
macro_rules! backend_kernel {
    (
        kernel: $kernel:ident,
        vector: $vector:ty,
        backend: $backend:ident,
        entry_attr: $attr:meta $(,)?
    ) => {
        $crate::operations::kernel_operations!(backend_kernel! {
            @items kernel: $kernel, vector: $vector, backend: $backend, entry_attr: $attr,
        });
    };
    (
        @items kernel: $kernel:ident, vector: $vector:ty, backend: $backend:ident,
        entry_attr: $attr:meta,
        plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
        walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
    ) => {
        /// The entry points; their only obligation is the CPU's features (and, for the
        /// batch producers, `from <=` the walked length).
        pub(crate) mod entry {
            use super::*;

            $(
                #[$attr]
                #[doc = concat!("See [`slicemask::Kernel::", stringify!($op), "`].")]
                #[doc = ""]
                #[doc = "# Safety"]
                #[doc = ""]
                #[doc = "The CPU must support the backend's features."]
                pub(crate) unsafe fn $op($($arg: $ty),*) -> $ret {
                    // SAFETY: the caller guarantees the CPU features; this function is
                    // compiled with them, so the generic code may use them.
                    unsafe { $crate::generic::$op::<$vector>($($arg),*) }
                }
            )*

            $(
                #[$attr]
                #[doc = concat!("The next non-zero words, for [`slicemask::Kernel::", stringify!($walk), "`].")]
                #[doc = ""]
                #[doc = "# Safety"]
                #[doc = ""]
                #[doc = "`from` is at most the walked length; the CPU must support the backend's features."]
                pub(crate) unsafe fn $next(
                    $($warg: $wty,)*
                    from: usize,
                    out: &mut $crate::table::Batch,
                ) {
                    // SAFETY: the caller guarantees `from` and the CPU features.
                    unsafe { $crate::generic::$next::<$vector>($($warg,)* from, out) }
                }
            )*
        }

        if_dispatch_table! {
            /// The dispatch table of this backend: its entry points, installed by
            /// `dispatch.rs` only after the CPU was found to support it.
            pub(crate) static TABLE: $crate::table::Table = $crate::table::Table {
                backend: $crate::Backend::$backend,
                $($op: entry::$op,)*
                $($next: entry::$next,)*
            };
        }

        impl slicemask::Kernel for $kernel {
            #[inline]
            fn name(self) -> &'static str {
                $crate::Backend::$backend.name()
            }

            $(
                #[inline]
                fn $op(self, $($arg: $ty),*) -> $ret {
                    // SAFETY: a `Self` value exists only on a CPU with the features.
                    unsafe { entry::$op($($arg),*) }
                }
            )*

            $(
                #[inline]
                fn $walk(
                    self,
                    $($warg: $wty,)*
                    base: usize,
                    visit: &mut slicemask::kernel::BitVisitor<'_>,
                ) -> core::ops::ControlFlow<()> {
                    $crate::generic::visit_batches(
                        // SAFETY: a `Self` value exists only on a CPU with the features,
                        // and `visit_batches` passes `from <=` the walked length.
                        |from, out| unsafe { entry::$next($($warg,)* from, out) },
                        base,
                        visit,
                    )
                }

                #[inline]
                fn $wordwalk(
                    self,
                    $($warg: $wty,)*
                    visit: &mut slicemask::kernel::WordVisitor<'_>,
                ) -> core::ops::ControlFlow<()> {
                    $crate::generic::visit_word_batches(
                        // SAFETY: a `Self` value exists only on a CPU with the features,
                        // and `visit_word_batches` passes `from <=` the walked length.
                        |from, out| unsafe { entry::$next($($warg,)* from, out) },
                        visit,
                    )
                }
            )*
        }
    };
}
pub(crate) use backend_kernel;
