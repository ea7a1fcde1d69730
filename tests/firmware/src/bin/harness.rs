//! The test program of `minimal` without the index: the same scene, brute force, checks
//! and output, with the brute-force answer standing in for the index's (so its CHECK lines
//! cannot fail, and the CI script does not count them). Its size is
//! subtracted from `minimal`'s to give what the index costs (build, cell and box queries
//! and the calls into them).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use slicemask::Aabb;
use slicemask_firmware::{Console, LatticeBox, Rng, brute_box, brute_cells, fill_lattice_scene};

const OBJECTS: usize = 256;
const QUERIES: u32 = 64;

#[entry]
fn main() -> ! {
    let mut out = Console::open();
    let mut rng = Rng::new(2012);
    let mut model = [None::<LatticeBox>; OBJECTS];
    let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); OBJECTS];
    fill_lattice_scene(&mut rng, &mut model, &mut boxes);
    // `minimal` gives these boxes to the index; here they only have to exist.
    core::hint::black_box(&boxes);
    out.check("len", OBJECTS as u64, OBJECTS as u64);
    let (count, print) = brute_cells(&model);
    out.check("cell_count", count, count);
    out.check("cell_ids", print, print);
    let (mut counted, mut printed) = (0, 0u64);
    for n in 0..QUERIES {
        let q = rng.lattice_box(40);
        let [(c, p), _] = brute_box(&model, &q, n);
        counted += c;
        printed = printed.wrapping_add(p);
    }
    out.check("box_count", counted, counted);
    out.check("box_ids", printed, printed);
    out.done()
}
