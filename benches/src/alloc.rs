//! Memory measured the same way for every index: a global allocator that keeps a running
//! total of live heap bytes while a measurement is on.
//!
//! The bench binary installs it with
//! `#[global_allocator] static ALLOC: CountingAlloc = CountingAlloc;`; when no measurement
//! is on, each allocation pays one relaxed load of a flag.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering::Relaxed};

/// The system allocator, counting live bytes while [`heap_delta`] runs.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAlloc;

static COUNTING: AtomicBool = AtomicBool::new(false);
static LIVE: AtomicIsize = AtomicIsize::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

#[inline]
fn note(delta: isize) {
    if COUNTING.load(Relaxed) {
        LIVE.fetch_add(delta, Relaxed);
    }
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged, so the
// `GlobalAlloc` contract holds as it does for `System`; the counters touch no memory the
// allocator hands out.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        INSTALLED.store(true, Relaxed);
        // SAFETY: the caller upholds `alloc`'s contract, which `System.alloc` shares.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator (so from `System`) with `layout`.
        unsafe { System.dealloc(ptr, layout) };
        note(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller upholds `realloc`'s contract, which `System.realloc` shares.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            note(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// Runs `f` and returns its value with the heap bytes it left allocated (allocated minus
/// freed during the call). Returns `None` for the bytes when [`CountingAlloc`] is not the
/// global allocator.
pub fn heap_delta<T>(f: impl FnOnce() -> T) -> (T, Option<usize>) {
    COUNTING.store(true, Relaxed);
    let before = LIVE.load(Relaxed);
    let out = f();
    let after = LIVE.load(Relaxed);
    COUNTING.store(false, Relaxed);
    let installed = INSTALLED.load(Relaxed);
    (out, installed.then(|| (after - before).max(0) as usize))
}
