//! Every public operation of the core over one storage type, as a firmware program that
//! keeps its index in a `static` `ArrayStorage` links it: the checks of `full` (see
//! `operations.rs`) in both layouts, with and without summaries and curve ids, without
//! the caller's buffer and the ROM index (the storages that make `full` link three copies
//! of much of the core).
#![no_std]
#![no_main]

use core::cell::RefCell;

use critical_section::Mutex;

use cortex_m_rt::entry;
use slicemask::{Aabb, Grid};
use slicemask_firmware::operations::{Owned, every_option};
use slicemask_firmware::{Console, SLICES};

/// All zero, so it lands in `.bss`; the index borrows it in place.
static OWNED: Mutex<RefCell<Owned>> = Mutex::new(RefCell::new(Owned::new()));

#[entry]
fn main() -> ! {
    critical_section::with(|cs| {
        let Ok(mut owned) = OWNED.borrow(cs).try_borrow_mut() else {
            Console::open().fail("storage")
        };
        let mut out = Console::open();
        let Ok(grid) = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), SLICES) else {
            out.fail("grid")
        };
        every_option(&mut out, grid, &mut owned);
        out.done()
    })
}
