//! The minimal firmware use: build an index of 256 boxes (3 axes × 16 slices) in an
//! `ArrayStorage` that is a `static` (in `.bss`, borrowed by the index, never moved),
//! then cell and box queries, each checked against brute force.
#![no_std]
#![no_main]

use core::cell::RefCell;
use core::ops::ControlFlow;

use critical_section::Mutex;

use cortex_m_rt::entry;
use slicemask::storage::ArrayStorage;
use slicemask::{Aabb, BinaryMasks, Grid};
use slicemask_firmware::{
    Console, LatticeBox, Rng, SLICES, brute_box, brute_cells, cell_number, cells,
    fill_lattice_scene, mix,
};

const OBJECTS: usize = 256;
const QUERIES: u32 = 64;

/// The index's words: all zero, so the linker puts them in `.bss`.
static STORAGE: Mutex<RefCell<ArrayStorage<3, SLICES, { OBJECTS / 64 }>>> =
    Mutex::new(RefCell::new(ArrayStorage::new()));

#[entry]
fn main() -> ! {
    let mut out = Console::open();
    let mut rng = Rng::new(2012);
    let mut model = [None::<LatticeBox>; OBJECTS];
    let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); OBJECTS];
    fill_lattice_scene(&mut rng, &mut model, &mut boxes);
    let Ok(grid) = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), SLICES) else {
        out.fail("grid")
    };
    critical_section::with(|cs| {
        let Ok(mut storage) = STORAGE.borrow(cs).try_borrow_mut() else {
            out.fail("storage")
        };
        run(&mut out, grid, &mut storage, &model, &boxes, &mut rng)
    })
}

fn run(
    out: &mut Console,
    grid: Grid<3>,
    storage: &mut ArrayStorage<3, SLICES, { OBJECTS / 64 }>,
    model: &[Option<LatticeBox>; OBJECTS],
    boxes: &[Aabb<3>; OBJECTS],
    rng: &mut Rng,
) -> ! {
    let Ok(mut index) = BinaryMasks::new(grid, storage) else {
        out.fail("new")
    };
    if index.build(boxes).is_err() {
        out.fail("build");
    }
    out.check("len", index.len() as u64, OBJECTS as u64);

    let (mut count, mut print) = (0u64, 0u64);
    for cell in cells() {
        let n = cell_number(cell);
        match index.cell(cell) {
            Ok(ids) => ids.iter().for_each(|id| {
                count += 1;
                print = print.wrapping_add(mix(n, id));
            }),
            Err(_) => out.fail("cell"),
        }
    }
    let (brute_count, brute_print) = brute_cells(model);
    out.check("cell_count", count, brute_count);
    out.check("cell_ids", print, brute_print);

    let (mut counted, mut brute_counted, mut print, mut brute_print) = (0, 0, 0u64, 0u64);
    for n in 0..QUERIES {
        let q = rng.lattice_box(40);
        let [(c, p), _] = brute_box(model, &q, n);
        brute_counted += c;
        brute_print = brute_print.wrapping_add(p);
        let Ok(found) = index.overlapping(&q.aabb()) else {
            out.fail("box")
        };
        counted += found.count() as u64;
        let _ = found.for_each(|id| {
            print = print.wrapping_add(mix(n, id));
            ControlFlow::<()>::Continue(())
        });
    }
    out.check("box_count", counted, brute_counted);
    out.check("box_ids", print, brute_print);
    out.done()
}
