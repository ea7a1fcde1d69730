//! Every public operation of the core on a microcontroller, each answer checked against
//! brute force over a model of the scene (see `operations.rs`): in both layouts, with and
//! without summaries and curve ids, in `static` storage (in `.bss`, borrowed in place), in
//! a caller's buffer, and in read-only words placed in flash at compile time (the ROM
//! index). Three storage types, so three copies of much of the core: `full_owned` is the
//! same over the first alone, as a firmware program with one storage links it.
#![no_std]
#![no_main]

use core::cell::RefCell;

use critical_section::Mutex;

use cortex_m_rt::entry;
use slicemask::storage::{BufferStorage, RomStorage};
use slicemask::{Aabb, BinaryMasks, Grid, Options};
use slicemask_firmware::operations::{
    CAPACITY, Model, Owned, WORDS, check_all, check_rays, every_option, exercise,
};
use slicemask_firmware::{Console, ROM_OBJECTS, Rng, SLICES, rom_scene};

/// Words of a caller's buffer with summaries and an id map, plain layout.
const BUFFER_WORDS: usize = WORDS * (3 * SLICES + 1) + 3 * SLICES + 64 * WORDS;

/// Both storages are all zero, so they land in `.bss`; the index borrows them in place.
static OWNED: Mutex<RefCell<Owned>> = Mutex::new(RefCell::new(Owned::new()));
static BUFFER: Mutex<RefCell<[u64; BUFFER_WORDS]>> = Mutex::new(RefCell::new([0; BUFFER_WORDS]));

// The ROM index: SCENE_WORDS, SCENE_SHAPE and SCENE_OPTIONS, written by build.rs.
include!(concat!(env!("OUT_DIR"), "/rom_scene.rs"));

#[entry]
fn main() -> ! {
    critical_section::with(|cs| {
        let (Ok(mut owned), Ok(mut buffer)) = (
            OWNED.borrow(cs).try_borrow_mut(),
            BUFFER.borrow(cs).try_borrow_mut(),
        ) else {
            Console::open().fail("storage")
        };
        run(&mut owned, &mut buffer)
    })
}

fn run(owned: &mut Owned, words: &mut [u64; BUFFER_WORDS]) -> ! {
    let mut out = Console::open();
    let Ok(grid) = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), SLICES) else {
        out.fail("grid")
    };
    every_option(&mut out, grid, owned);

    // A caller's buffer, sized by the shape the options ask for.
    let options = Options::PLAIN.with_summaries(true).with_curve_ids(true);
    let shape = options.shape(&grid, CAPACITY);
    out.check("buffer_words", words.len() as u64, shape.words() as u64);
    let Ok(buffer) = BufferStorage::with_shape(words, shape) else {
        out.fail("buffer")
    };
    let Ok(index) = BinaryMasks::with_options(grid, buffer, options) else {
        out.fail("buffer index")
    };
    exercise(&mut out, index, 99);

    // The ROM index: queries over words in flash.
    out.info("rom", ROM_OBJECTS as u64);
    let Ok(rom) = RomStorage::new(&SCENE_WORDS, SCENE_SHAPE) else {
        out.fail("rom storage")
    };
    let Ok(index) = BinaryMasks::open(grid, rom, SCENE_OPTIONS) else {
        out.fail("rom open")
    };
    let mut model: Model = [None; CAPACITY];
    let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); CAPACITY];
    for ((m, b), l) in model.iter_mut().zip(boxes.iter_mut()).zip(rom_scene()) {
        *m = Some(l);
        *b = l.aabb();
    }
    let rom_words = ROM_OBJECTS.div_ceil(64);
    check_all(
        &mut out,
        &index,
        &model,
        &boxes,
        rom_words,
        &mut Rng::new(5),
    );
    check_rays(&mut out, &index, &model, &boxes, &mut Rng::new(6));
    out.done()
}
