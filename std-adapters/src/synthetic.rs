//! Seeded synthetic scenes: the built-in default of the main job, and test and bench inputs.

use slicemask::Aabb;

/// SplitMix64: a tiny, fixed, portable generator, so a seed means the same scene everywhere.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }
}

/// `n` boxes in the unit cube `[0, 1]^D`, each of edge `size · [0.5, 1.5)` on every axis,
/// their lower corners uniform so that boxes may poke out of the top faces (and get clamped).
pub fn uniform_boxes<const D: usize>(n: usize, size: f32, seed: u64) -> Vec<Aabb<D>> {
    uniform_boxes_iter(n, size, seed).collect()
}

/// [`uniform_boxes`] for a user-given `n`: [`Error::AllocationFailed`](slicemask::Error)
/// when memory cannot hold `n` boxes, instead of a "capacity overflow" panic or an abort.
pub fn try_uniform_boxes<const D: usize>(
    n: usize,
    size: f32,
    seed: u64,
) -> Result<Vec<Aabb<D>>, slicemask::Error> {
    let mut out = Vec::new();
    out.try_reserve_exact(n)
        .map_err(|_| slicemask::Error::AllocationFailed {
            bytes: n.saturating_mul(size_of::<Aabb<D>>()),
        })?;
    out.extend(uniform_boxes_iter(n, size, seed));
    Ok(out)
}

fn uniform_boxes_iter<const D: usize>(
    n: usize,
    size: f32,
    seed: u64,
) -> impl Iterator<Item = Aabb<D>> {
    let mut rng = SplitMix64::new(seed);
    (0..n).map(move |_| {
        let lo: [f32; D] = core::array::from_fn(|_| rng.next_f32());
        let hi = core::array::from_fn(|a| lo[a] + size * (0.5 + rng.next_f32()));
        Aabb::new(lo, hi)
    })
}

/// `n` boxes in `clusters` tight Gaussian-ish clumps inside the unit cube.
pub fn clustered_boxes<const D: usize>(
    n: usize,
    clusters: usize,
    size: f32,
    seed: u64,
) -> Vec<Aabb<D>> {
    let mut rng = SplitMix64::new(seed);
    let centres: Vec<[f32; D]> = (0..clusters.max(1))
        .map(|_| core::array::from_fn(|_| 0.1 + 0.8 * rng.next_f32()))
        .collect();
    (0..n)
        .map(|_| {
            let c = centres[rng.below(centres.len() as u64) as usize];
            let lo: [f32; D] = core::array::from_fn(|a| {
                let spread = (rng.next_f32() + rng.next_f32() + rng.next_f32() - 1.5) * 0.05;
                (c[a] + spread).clamp(0.0, 1.0)
            });
            let hi = core::array::from_fn(|a| lo[a] + size * (0.5 + rng.next_f32()));
            Aabb::new(lo, hi)
        })
        .collect()
}

/// The unit cube `[0, 1]^D`.
pub fn unit_domain<const D: usize>() -> Aabb<D> {
    Aabb::new([0.0; D], [1.0; D])
}
