//! The dispatch table of [`Scalar`] (the core's plain-Rust kernel), generated from the
//! operation list: its plain entries call `Scalar` itself; its batch producers run the
//! generic walk over the one-word register `u64`.

use slicemask::{Kernel, Scalar};

use crate::backend::Backend;
use crate::operations::kernel_operations;
use crate::table::{Batch, Table};

macro_rules! scalar_table {
    (
        plain [$($op:ident($($arg:ident: $ty:ty),*) -> $ret:ty, len: $len:expr;)*]
        walks [$($walk:ident, $wordwalk:ident / $next:ident($($warg:ident: $wty:ty),*), len: $wlen:expr;)*]
    ) => {
        /// The entry points: safe for the plain operations, `from <=` the walked length
        /// for the batch producers.
        mod entry {
            use super::*;

            $(
                pub(super) fn $op($($arg: $ty),*) -> $ret {
                    Scalar.$op($($arg),*)
                }
            )*

            $(
                /// # Safety
                ///
                /// `from` is at most the walked length.
                pub(super) unsafe fn $next($($warg: $wty,)* from: usize, out: &mut Batch) {
                    // SAFETY: `u64` needs no CPU feature; the caller guarantees `from`.
                    unsafe { crate::generic::$next::<u64>($($warg,)* from, out) }
                }
            )*
        }

        /// The scalar table (needing nothing of the CPU).
        pub(crate) static TABLE: Table = Table {
            backend: Backend::Scalar,
            $($op: entry::$op,)*
            $($next: entry::$next,)*
        };
    };
}

kernel_operations!(scalar_table! {});
