//! Every kernel operation through `Dispatched`.
#![no_std]
#![no_main]

use slicemask_simd::Dispatched;
use slicemask_simd_size_probe::{exercise, publish};

/// The entry point the linker keeps; everything reachable from it is measured.
#[no_mangle]
pub extern "C" fn _start() -> ! {
    publish(exercise(Dispatched));
    loop {
        core::hint::spin_loop();
    }
}
