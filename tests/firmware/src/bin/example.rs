//! The README's firmware example: an index in a `static` (zeroed, so in `.bss`) built in
//! place, and a ROM index whose words `build.rs` wrote into flash.
#![no_std]
#![no_main]

use core::cell::RefCell;

use cortex_m_rt::entry;
use critical_section::Mutex;
use slicemask::storage::{ArrayStorage, RomStorage};
use slicemask::{Aabb, BinaryMasks, Grid};
use slicemask_firmware::Console;

// 3 axes of up to 16 slices, 256 objects (4 words per mask): 1.5 KiB, all in `.bss`.
static STORAGE: Mutex<RefCell<ArrayStorage<3, 16, 4>>> =
    Mutex::new(RefCell::new(ArrayStorage::new()));

// `SCENE_WORDS` (a `static`, so in flash), `SCENE_SHAPE` and `SCENE_OPTIONS`: written by
// build.rs with `slicemask_std::rom::rust_source("SCENE", &grid, options, &boxes)`.
include!(concat!(env!("OUT_DIR"), "/rom_scene.rs"));

#[entry]
fn main() -> ! {
    let mut out = Console::open();
    let Ok(grid) = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 16) else {
        out.fail("grid")
    };
    let boxes = [
        Aabb::new([0.10, 0.10, 0.10], [0.20, 0.20, 0.20]),
        Aabb::new([0.15, 0.12, 0.05], [0.40, 0.30, 0.20]),
        Aabb::new([0.70, 0.70, 0.70], [0.90, 0.90, 0.90]),
    ];
    let query = Aabb::new([0.0; 3], [0.12; 3]);
    critical_section::with(|cs| {
        let Ok(mut storage) = STORAGE.borrow(cs).try_borrow_mut() else {
            out.fail("storage in use")
        };
        // Built in place: the index borrows the static words, nothing is moved.
        let Ok(mut index) = BinaryMasks::new(grid, &mut *storage) else {
            out.fail("new")
        };
        if index.build(&boxes).is_err() {
            out.fail("build");
        }
        // Slices are 1/16 wide: objects 0 and 1 share cell (2, 2, 1); the query box (slices
        // 0..=1) reaches object 0 only.
        let (Ok(cell), Ok(near)) = (index.cell([2, 2, 1]), index.overlapping(&query)) else {
            out.fail("query")
        };
        out.check("static_cell", cell.count() as u64, 2);
        out.check("static_box", near.count() as u64, 1);
        // The exact box test on top: still object 0 alone.
        out.check("static_exact", near.exact(&boxes[..]).count() as u64, 1);
    });
    // The ROM index: queries straight from flash, no RAM for its words.
    let Ok(rom) = RomStorage::new(&SCENE_WORDS, SCENE_SHAPE) else {
        out.fail("rom words")
    };
    let Ok(index) = BinaryMasks::open(grid, rom, SCENE_OPTIONS) else {
        out.fail("rom open")
    };
    out.check("rom_valid", u64::from(index.validate().is_ok()), 1);
    out.info("rom_objects", index.len() as u64);
    out.done()
}
