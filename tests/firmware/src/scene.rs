//! The seeded test scene on a lattice, shared by the firmware binaries and `build.rs`
//! (which writes the ROM index of the same scene): `core` and `slicemask::Aabb` only.
//!
//! Coordinates are `(n + 0.5) / 128` for integer `n` in `0..128`, so with 16 slices per
//! axis over the unit cube a coordinate lies in slice `n / 8` exactly, whatever rounding
//! the core uses.

use slicemask::Aabb;

/// Lattice steps per axis.
pub const LATTICE: u8 = 128;
/// Slices per axis of the test grid (lattice steps per slice: `LATTICE / SLICES`).
pub const SLICES: usize = 16;
const STEPS_PER_SLICE: u8 = LATTICE / SLICES as u8;

/// A box on the lattice: inclusive integer corners in `0..LATTICE`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LatticeBox {
    /// Lower corner.
    pub lo: [u8; 3],
    /// Upper corner.
    pub hi: [u8; 3],
}

/// The coordinate of lattice point `n`.
pub fn coord(n: u8) -> f32 {
    (f32::from(n) + 0.5) / f32::from(LATTICE)
}

impl LatticeBox {
    /// The box in space.
    pub fn aabb(&self) -> Aabb<3> {
        Aabb::new(self.lo.map(coord), self.hi.map(coord))
    }

    /// First and last slice on `axis`.
    pub fn slices(&self, axis: usize) -> (u8, u8) {
        let (lo, hi) = (self.lo.get(axis), self.hi.get(axis));
        (
            lo.map_or(0, |v| v / STEPS_PER_SLICE),
            hi.map_or(0, |v| v / STEPS_PER_SLICE),
        )
    }

    /// Whether the box covers cell `cell`.
    pub fn covers_cell(&self, cell: [u32; 3]) -> bool {
        (0..3).all(|a| {
            let (lo, hi) = self.slices(a);
            let c = cell.get(a).copied().unwrap_or(0);
            u32::from(lo) <= c && c <= u32::from(hi)
        })
    }

    /// Whether the slice ranges of the two boxes overlap on every axis.
    pub fn slices_overlap(&self, other: &Self) -> bool {
        (0..3).all(|a| {
            let ((alo, ahi), (blo, bhi)) = (self.slices(a), other.slices(a));
            alo <= bhi && blo <= ahi
        })
    }

    /// Whether the two boxes overlap (closed boxes).
    pub fn intersects(&self, other: &Self) -> bool {
        self.lo
            .iter()
            .zip(self.hi.iter())
            .zip(other.lo.iter().zip(other.hi.iter()))
            .all(|((alo, ahi), (blo, bhi))| alo <= bhi && blo <= ahi)
    }
}

/// A small seeded generator (xorshift32).
pub struct Rng(u32);

impl Rng {
    /// A generator from a non-zero seed.
    pub fn new(seed: u32) -> Self {
        Self(seed | 1)
    }

    /// The next value.
    pub fn next_u32(&mut self) -> u32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        x
    }

    /// A value in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u32) -> u32 {
        self.next_u32() % n.max(1)
    }

    /// A box on the lattice, at most `size` steps wide on each axis.
    pub fn lattice_box(&mut self, size: u8) -> LatticeBox {
        let mut b = LatticeBox::default();
        for a in 0..3 {
            let lo = self.below(u32::from(LATTICE)) as u8;
            let room = LATTICE - 1 - lo;
            let width = self.below(u32::from(size.min(room)) + 1) as u8;
            if let (Some(l), Some(h)) = (b.lo.get_mut(a), b.hi.get_mut(a)) {
                *l = lo;
                *h = lo + width;
            }
        }
        b
    }
}

/// Fills `model` and `boxes` with boxes of [`Rng::lattice_box`]`(12)` from `rng`: the
/// brute-force model (every slot live) and the boxes an index is given (the scene of
/// `minimal` and `harness`). In place, so the binaries keep their own arrays.
pub fn fill_lattice_scene<const N: usize>(
    rng: &mut Rng,
    model: &mut [Option<LatticeBox>; N],
    boxes: &mut [Aabb<3>; N],
) {
    for (m, b) in model.iter_mut().zip(boxes.iter_mut()) {
        let l = rng.lattice_box(12);
        *m = Some(l);
        *b = l.aabb();
    }
}

/// The scene of the ROM index: `ROM_OBJECTS` boxes from seed `ROM_SEED`.
pub fn rom_scene() -> [LatticeBox; ROM_OBJECTS] {
    let mut rng = Rng::new(ROM_SEED);
    [0; ROM_OBJECTS].map(|_| rng.lattice_box(12))
}

/// Objects in the ROM index.
pub const ROM_OBJECTS: usize = 192;
/// Seed of the ROM scene.
pub const ROM_SEED: u32 = 1958;
