//! Shared parts of the firmware binaries: the panic handler that cannot link, output over
//! semihosting without `core::fmt`, a seeded scene on a lattice, and brute-force answers.
//!
//! The scene's coordinates are `(n + 0.5) / 128` for integer `n` in `0..128`, so with 16
//! slices per axis over the unit cube a coordinate lies in slice `n / 8` exactly, whatever
//! rounding the core uses. The brute-force answers below work on those integers only:
//! they share no code with the index.
#![no_std]

use cortex_m_semihosting::{debug, hio};

pub mod operations;
pub mod scene;
pub use scene::*;

// A panic anywhere in the linked program references this symbol, which nothing defines:
// the link fails, so a binary that links has no reachable panic path.
#[cfg(not(feature = "locate-panics"))]
unsafe extern "C" {
    safe fn slicemask_firmware_found_a_panic_path() -> !;
}

#[cfg(not(feature = "locate-panics"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    slicemask_firmware_found_a_panic_path()
}

// With `locate-panics` the binaries link with their panic paths, so that
// `locate-panics.sh` can list the functions that branch to `core::panicking`.
#[cfg(feature = "locate-panics")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    exit(false)
}

/// 10^19 down to 1: the decimal places of a `u64`.
const POWERS_OF_TEN: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut i = 19;
    while i > 0 {
        p[i - 1] = p[i] * 10;
        i -= 1;
    }
    p
};

/// A line of output, sent over semihosting when complete.
pub struct Console {
    out: Option<hio::HostStream>,
    buf: [u8; 160],
    len: usize,
}

impl Console {
    /// Opens the host's standard output (output is dropped if there is none).
    pub fn open() -> Self {
        Self {
            out: hio::hstdout().ok(),
            buf: [0; 160],
            len: 0,
        }
    }

    /// Appends text.
    pub fn text(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        self
    }

    /// Appends a number in decimal. Digits come from subtracting powers of ten, not from
    /// dividing: Cortex-M4 has no 64-bit divide, and the division builtin this would link
    /// (about 900 B) is not in the harness, whose numbers are constants folded at compile
    /// time, so it would be counted as the index's cost in the size table.
    pub fn num(&mut self, n: u64) -> &mut Self {
        let mut rest = n;
        let mut started = false;
        for (i, &power) in POWERS_OF_TEN.iter().enumerate() {
            let mut digit = 0u8;
            while rest >= power {
                rest -= power;
                digit += 1;
            }
            if digit > 0 || started || i + 1 == POWERS_OF_TEN.len() {
                started = true;
                if let Some(slot) = self.buf.get_mut(self.len) {
                    *slot = b'0' + digit;
                    self.len += 1;
                }
            }
        }
        self
    }

    /// Ends the line and sends it.
    pub fn end(&mut self) {
        self.text("\n");
        if let (Some(out), Some(line)) = (self.out.as_mut(), self.buf.get(..self.len)) {
            let _ = out.write_all(line);
        }
        self.len = 0;
    }

    /// Prints `CHECK name index brute`; the CI script compares the two values.
    pub fn check(&mut self, name: &str, index: u64, brute: u64) {
        self.text("CHECK ")
            .text(name)
            .text(" ")
            .num(index)
            .text(" ")
            .num(brute)
            .end();
    }

    /// Prints `INFO name value`.
    pub fn info(&mut self, name: &str, value: u64) {
        self.text("INFO ").text(name).text(" ").num(value).end();
    }

    /// Prints `DONE` and ends the program successfully.
    pub fn done(&mut self) -> ! {
        self.text("DONE").end();
        exit(true)
    }

    /// Prints `ERROR what` and ends the program with a failure.
    pub fn fail(&mut self, what: &str) -> ! {
        self.text("ERROR ").text(what).end();
        exit(false)
    }
}

fn exit(success: bool) -> ! {
    debug::exit(if success {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        core::hint::spin_loop();
    }
}

/// An order-independent fingerprint of one (query, id) answer; answers are summed.
pub fn mix(query: u32, id: u32) -> u64 {
    let mut x = (u64::from(query) << 32 | u64::from(id)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The linear number of a cell, x fastest.
pub fn cell_number(cell: [u32; 3]) -> u32 {
    let m = SLICES as u32;
    cell.iter().rev().fold(0, |n, &c| n * m + c)
}

/// Every cell of the test grid, x fastest.
pub fn cells() -> impl Iterator<Item = [u32; 3]> {
    let m = SLICES as u32;
    (0..m * m * m).map(move |n| [n % m, n / m % m, n / (m * m)])
}

/// Brute force over a model (`model[id]` is object `id`'s box, if live): the count and
/// fingerprint of the objects covering every cell, summed over the cells.
pub fn brute_cells(model: &[Option<LatticeBox>]) -> (u64, u64) {
    let (mut count, mut print) = (0u64, 0u64);
    for cell in cells() {
        for (id, b) in model.iter().enumerate() {
            if b.is_some_and(|b| b.covers_cell(cell)) {
                count += 1;
                print = print.wrapping_add(mix(cell_number(cell), id as u32));
            }
        }
    }
    (count, print)
}

/// Brute force: count and fingerprint of the objects whose slices overlap query `q`'s
/// (slice granularity) and, second, of those whose boxes overlap it exactly.
pub fn brute_box(model: &[Option<LatticeBox>], q: &LatticeBox, n: u32) -> [(u64, u64); 2] {
    let mut out = [(0u64, 0u64); 2];
    for (id, b) in model.iter().enumerate() {
        let Some(b) = b else { continue };
        let f = mix(n, id as u32);
        if b.slices_overlap(q) {
            out[0].0 += 1;
            out[0].1 = out[0].1.wrapping_add(f);
        }
        if b.intersects(q) {
            out[1].0 += 1;
            out[1].1 = out[1].1.wrapping_add(f);
        }
    }
    out
}

/// Brute force: count and fingerprint of the pairs `a < b` whose slices overlap, then of
/// those whose boxes overlap exactly.
pub fn brute_pairs(model: &[Option<LatticeBox>]) -> (u64, u64, u64, u64) {
    let mut out = (0u64, 0u64, 0u64, 0u64);
    for (a, ba) in model.iter().enumerate() {
        let Some(ba) = ba else { continue };
        for (b, bb) in model.iter().enumerate().skip(a + 1) {
            let Some(bb) = bb else { continue };
            let f = mix(a as u32, b as u32);
            if ba.slices_overlap(bb) {
                out.0 += 1;
                out.1 = out.1.wrapping_add(f);
            }
            if ba.intersects(bb) {
                out.2 += 1;
                out.3 = out.3.wrapping_add(f);
            }
        }
    }
    out
}
