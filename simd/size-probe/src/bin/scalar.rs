//! Every kernel operation through `Scalar`.
#![no_std]
#![no_main]

use slicemask_simd::Scalar;
use slicemask_simd_size_probe::{exercise, publish};

/// The entry point the linker keeps; everything reachable from it is measured.
#[no_mangle]
pub extern "C" fn _start() -> ! {
    publish(exercise(Scalar));
    loop {
        core::hint::spin_loop();
    }
}
