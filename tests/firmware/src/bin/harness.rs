//! The test harness of `minimal` without the index: the same scene, brute force and
//! output. Its size is subtracted from `minimal`'s to give what the index costs.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use slicemask_firmware::{Console, LatticeBox, Rng, brute_box, brute_cells};

const OBJECTS: usize = 256;
const QUERIES: u32 = 64;

#[entry]
fn main() -> ! {
    let mut out = Console::open();
    let mut rng = Rng::new(2012);
    let mut model = [None::<LatticeBox>; OBJECTS];
    for m in model.iter_mut() {
        *m = Some(rng.lattice_box(12));
    }
    let (count, print) = brute_cells(&model);
    out.info("cell_count", count);
    out.info("cell_ids", print);
    let (mut counted, mut printed) = (0, 0u64);
    for n in 0..QUERIES {
        let q = rng.lattice_box(40);
        let [(c, p), _] = brute_box(&model, &q, n);
        counted += c;
        printed = printed.wrapping_add(p);
    }
    out.info("box_count", counted);
    out.info("box_ids", printed);
    out.done()
}
