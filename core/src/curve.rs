//! The space-filling curves that order objects so that ids close in number are close in
//! space, Hilbert (the default) and Morton (Z-order): one definition for the index's
//! curve-ordered ids and for callers numbering their own objects (the renderer does).

use crate::Aabb;

/// The top 32 bits of the Morton code of the centre of `b`, quantised to `domain` with
/// `32 / D` bits per axis (axis 0 the most significant of each group). Centres outside
/// the domain clamp to its faces; a flat or non-finite domain axis contributes zeros.
/// Computed in `f32` (no soft-float `f64` on a microcontroller): with more than 24 bits
/// per axis (`D = 1`) the lowest bits are those of the rounded position, which only makes
/// the curve order coarser, never wrong.
pub fn morton_key<const D: usize>(domain: &Aabb<D>, b: &Aabb<D>) -> u32 {
    let bits = bits_per_axis(D);
    interleave(&quantise(domain, b, bits), bits)
}

/// The key of the centre of `b` along the Hilbert curve of `domain`, quantised as for
/// [`morton_key`]. Unlike the Z curve, the Hilbert curve never jumps: consecutive keys are
/// neighbouring cells, so a box of space is covered by fewer runs of keys, and a query over
/// curve-ordered ids meets fewer words.
pub fn hilbert_key<const D: usize>(domain: &Aabb<D>, b: &Aabb<D>) -> u32 {
    let bits = bits_per_axis(D);
    let mut x = quantise(domain, b, bits);
    hilbert_transpose(&mut x, bits);
    interleave(&x, bits)
}

fn bits_per_axis(dims: usize) -> u32 {
    (32 / dims.max(1) as u32).max(1)
}

/// Skilling's transform (AIP Conf. Proc. 707, 2004) of quantised coordinates into the
/// "transposed" Hilbert index: the key is then the coordinates' bits interleaved as for
/// the Z curve.
fn hilbert_transpose(x: &mut [u32], bits: u32) {
    let Some((first, rest)) = x.split_first_mut() else {
        return;
    };
    // Written without branches: the bits of random centres are coin flips, and each
    // mispredicted branch costs more than the few masks that replace it.
    let all_if_set = |v: u32, level: u32| 0u32.wrapping_sub((v >> level) & 1);
    for level in (1..bits).rev() {
        let low = (1u32 << level) - 1;
        *first ^= low & all_if_set(*first, level);
        for xi in rest.iter_mut() {
            let set = all_if_set(*xi, level);
            // Set: invert the low bits of the first axis; clear: swap them with this axis's.
            let swap = (*first ^ *xi) & low & !set;
            *first ^= (low & set) | swap;
            *xi ^= swap;
        }
    }
    let mut previous = *first;
    for xi in rest.iter_mut() {
        *xi ^= previous;
        previous = *xi;
    }
    let mut t = 0;
    for level in (1..bits).rev() {
        t ^= ((1u32 << level) - 1) & all_if_set(previous, level);
    }
    *first ^= t;
    rest.iter_mut().for_each(|xi| *xi ^= t);
}

fn interleave<const D: usize>(quantised: &[u32; D], bits: u32) -> u32 {
    let mut key = 0u32;
    for bit in (0..bits).rev() {
        for q in quantised {
            key = (key << 1) | ((q >> bit) & 1);
        }
    }
    key
}

/// The centre of `b` on a `2^bits` grid over `domain`, per axis.
fn quantise<const D: usize>(domain: &Aabb<D>, b: &Aabb<D>, bits: u32) -> [u32; D] {
    let top = ((1u64 << bits) - 1) as f32;
    let mut quantised = [0u32; D];
    for (((q, lo), hi), (b_lo, b_hi)) in quantised
        .iter_mut()
        .zip(&domain.lo)
        .zip(&domain.hi)
        .zip(b.lo.iter().zip(&b.hi))
    {
        // Halved coordinates, so that no sum or difference of finite ones overflows.
        let (lo, hi) = (0.5 * lo, 0.5 * hi);
        let centre = 0.25 * b_lo + 0.25 * b_hi;
        let t = ((centre - lo) / (hi - lo)).clamp(0.0, 1.0);
        // `as` saturates and maps NaN (flat axis) to 0.
        *q = (t * top) as u32;
    }
    quantised
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(p: [f32; 3]) -> Aabb<3> {
        Aabb::new(p, p)
    }

    #[test]
    fn interleaves_axis_0_first() {
        let unit = Aabb::new([0.0; 3], [1.0; 3]);
        assert_eq!(morton_key(&unit, &point([0.0; 3])), 0);
        // 0.501 quantises to 512 of 1023, the top bit alone; axis 0's top bit is the key's
        // bit 29 (10 bits per axis, 30 in all).
        assert_eq!(morton_key(&unit, &point([0.501, 0.0, 0.0])), 1 << 29);
        assert_eq!(morton_key(&unit, &point([0.0, 0.501, 0.0])), 1 << 28);
        assert_eq!(morton_key(&unit, &point([0.0, 0.0, 0.501])), 1 << 27);
        assert_eq!(morton_key(&unit, &point([1.0; 3])), (1 << 30) - 1);
        // Outside clamps to the faces.
        assert_eq!(morton_key(&unit, &point([-5.0; 3])), 0);
        assert_eq!(morton_key(&unit, &point([5.0; 3])), (1 << 30) - 1);
    }

    /// Every cell of a `2^bits` grid in `D` dimensions, in Hilbert key order.
    fn walk<const D: usize>(bits: u32) -> [u32; 2] {
        let cells = 1usize << (bits as usize * D);
        let mut by_key = [[0u32; D]; 4096];
        let mut seen = [false; 4096];
        for cell in 0..cells {
            let x: [u32; D] =
                core::array::from_fn(|a| (cell >> (a * bits as usize)) as u32 & ((1 << bits) - 1));
            let mut t = x;
            hilbert_transpose(&mut t, bits);
            let key = interleave(&t, bits) as usize;
            assert!(
                key < cells && !seen[key],
                "key {key} of {x:?} repeats or is too big"
            );
            seen[key] = true;
            by_key[key] = x;
        }
        let mut steps = [0u32; 2]; // steps of length 1, longer steps
        for pair in by_key[..cells].windows(2) {
            let distance: u32 = pair[0]
                .iter()
                .zip(&pair[1])
                .map(|(a, b)| a.abs_diff(*b))
                .sum();
            steps[usize::from(distance != 1)] += 1;
        }
        steps
    }

    #[test]
    fn hilbert_keys_number_every_cell_once_and_step_to_a_neighbour() {
        assert_eq!(walk::<2>(4), [255, 0]);
        assert_eq!(walk::<3>(3), [511, 0]);
        assert_eq!(walk::<3>(4), [4095, 0]);
        assert_eq!(walk::<1>(5), [31, 0]);
    }

    #[test]
    fn hilbert_key_quantises_as_morton_key_does() {
        let unit = Aabb::new([0.0; 3], [1.0; 3]);
        assert_eq!(hilbert_key(&unit, &point([0.0; 3])), 0);
        assert_eq!(hilbert_key(&unit, &point([-5.0; 3])), 0);
        // The curve ends at a corner next to its start (x = 1, y = z = 0 for 3D).
        assert_eq!(hilbert_key(&unit, &point([1.0, 0.0, 0.0])), (1 << 30) - 1);
        let line = Aabb::new([0.0], [1.0]);
        assert_eq!(hilbert_key(&line, &Aabb::new([1.0], [1.0])), u32::MAX);
        let flat = Aabb::new([0.0; 3], [1.0, 1.0, 0.0]);
        let _ = hilbert_key(&flat, &point([1.0, 1.0, 0.0]));
    }

    #[test]
    fn flat_and_odd_domains_do_not_fail() {
        let flat = Aabb::new([0.0; 3], [1.0, 1.0, 0.0]);
        assert_eq!(morton_key(&flat, &point([0.0, 0.0, 0.0])), 0);
        let key = morton_key(&flat, &point([1.0, 1.0, 0.0]));
        assert_eq!(key & 0o1111111111, 0, "the flat axis 2 contributes no bits");
        let line = Aabb::new([0.0], [1.0]);
        assert_eq!(morton_key(&line, &Aabb::new([1.0], [1.0])), u32::MAX);
    }
}
