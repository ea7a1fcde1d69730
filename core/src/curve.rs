//! The Morton (Z-order) curve that orders objects so that ids close in number are close in
//! space: one definition for the index's curve-ordered ids and for callers numbering their
//! own objects (the renderer does).

use crate::Aabb;

/// The top 32 bits of the Morton code of the centre of `b`, quantised to `domain` with
/// `32 / D` bits per axis (axis 0 the most significant of each group). Centres outside
/// the domain clamp to its faces; a flat or non-finite domain axis contributes zeros.
/// Computed in `f32` (no soft-float `f64` on a microcontroller): with more than 24 bits
/// per axis (`D = 1`) the lowest bits are those of the rounded position, which only makes
/// the curve order coarser, never wrong.
pub fn morton_key<const D: usize>(domain: &Aabb<D>, b: &Aabb<D>) -> u32 {
    let bits = (32 / D.max(1) as u32).max(1);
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
    let mut key = 0u32;
    for bit in (0..bits).rev() {
        for q in &quantised {
            key = (key << 1) | ((q >> bit) & 1);
        }
    }
    key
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
