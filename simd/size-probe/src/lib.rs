//! Shared body of the size-probe binaries: every kernel operation once, on inputs the
//! compiler cannot see through, so nothing is folded away.
#![no_std]

use core::hint::black_box;
use core::ops::ControlFlow;

use slicemask_simd::Kernel;

/// Runs every operation of `k` and folds the answers into one number.
pub fn exercise<K: Kernel>(k: K) -> u64 {
    let a: [u64; 16] = black_box([0x0f0f_0f0f_0f0f_0f0f; 16]);
    let b: [u64; 16] = black_box([0x00ff_00ff_00ff_00ff; 16]);
    let c: [u64; 16] = black_box([u64::MAX; 16]);
    let n = black_box(16usize);
    let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
    let mut dst = [0u64; 16];
    let dst = &mut dst[..n];
    dst.copy_from_slice(a);
    k.and_into(dst, b);
    k.and_not_into(dst, c);
    k.or_into(dst, a);
    let srcs: [&[u64]; 3] = [a, b, c];
    k.and_many_into(dst, &srcs);
    let mut total = k.popcount(dst) + k.and_many_count(&srcs);
    total += u64::from(k.any(dst)) + u64::from(k.and_many_any(&srcs));
    let mut sum = 0usize;
    let _ = k.for_each_set_bit(dst, 0, &mut |bit| {
        sum = sum.wrapping_add(bit);
        ControlFlow::Continue(())
    });
    let _ = k.and_many_for_each(&srcs, 64, &mut |bit| {
        sum = sum.wrapping_add(bit);
        ControlFlow::Continue(())
    });
    let _ = k.for_each_nonzero_word(dst, &mut |word, i| {
        sum = sum.wrapping_add(i ^ word as usize);
        ControlFlow::Continue(())
    });
    let _ = k.and_many_for_each_word(&srcs, &mut |word, i| {
        sum = sum.wrapping_add(i ^ word as usize);
        ControlFlow::Continue(())
    });
    total.wrapping_add(sum as u64)
}

/// Where the answer goes, so it is not optimised out.
pub fn publish(value: u64) {
    black_box(value);
}

/// The panic handler of both binaries (the probe measures size, it never runs).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
