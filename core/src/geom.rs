//! Axis-aligned boxes in `D` dimensions.

use crate::Error;

/// A closed axis-aligned box `[lo, hi]` in `D` dimensions. Points are boxes with `lo == hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Aabb<const D: usize> {
    /// Lower corner.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub lo: [f32; D],
    /// Upper corner.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub hi: [f32; D],
}

impl<const D: usize> Aabb<D> {
    /// A box from its corners; not checked (see [`Aabb::check`]).
    pub const fn new(lo: [f32; D], hi: [f32; D]) -> Self {
        Self { lo, hi }
    }

    /// The smallest box holding both points, in any order. A NaN coordinate stays NaN in
    /// both corners (so [`Aabb::check`] and every insert reject the box), where `f32::min`
    /// would silently drop it.
    pub fn from_points(a: [f32; D], b: [f32; D]) -> Self {
        let mut out = Self { lo: a, hi: b };
        for ((lo, hi), (&x, &y)) in out
            .lo
            .iter_mut()
            .zip(out.hi.iter_mut())
            .zip(a.iter().zip(&b))
        {
            *lo = min_keeping_nan(x, y);
            *hi = max_keeping_nan(x, y);
        }
        out
    }

    /// `Ok` if every coordinate is finite and `lo <= hi` on every axis.
    pub fn check(&self) -> Result<(), Error> {
        let axes = || self.lo.iter().zip(&self.hi).enumerate();
        if let Some((axis, _)) = axes().find(|(_, (lo, hi))| !lo.is_finite() || !hi.is_finite()) {
            return Err(Error::NonFinite { axis });
        }
        if let Some((axis, _)) = axes().find(|(_, (lo, hi))| lo > hi) {
            return Err(Error::InvertedBox { axis });
        }
        Ok(())
    }

    /// The exact closed-box overlap test (the paper's `DET_TEST` for boxes). Every
    /// comparison is made (`&`, not `&&`): one branch per test instead of up to `2·D`,
    /// so a scan of candidates whose boxes miss the cache overlaps their loads.
    #[inline]
    pub fn intersects(&self, other: &Self) -> bool {
        let mut hit = true;
        for axis in 0..D {
            hit &= (self.lo[axis] <= other.hi[axis]) & (other.lo[axis] <= self.hi[axis]);
        }
        hit
    }

    /// [`Aabb::intersects`] for 2 to 4 axes in two 4-lane compares. This box's `2·D`
    /// faces `F = lo ++ hi` are read as two windows of four, `F[0..4]` (every `lo` first)
    /// and `F[2D-4..2D]` (every `hi` last), each one load of consecutive floats; lane by
    /// lane, a `lo` is compared with `other`'s `hi` and a `hi` with `other`'s `lo`, and the
    /// lanes holding the other kind of face are compared with an infinity, which holds
    /// unless that face is NaN (then its own lane fails too). So the answer is the scalar
    /// test's, NaN included. Without vectors, and for other `D`, the scalar test.
    ///
    /// For loops over candidates whose `other` is loaded once from memory nobody just
    /// wrote (the pair pass's own box): where `other` sits in a struct the caller just
    /// filled, the 16-byte loads of its faces can span two of those stores and stall
    /// store forwarding (a box query on the growable index: 10 -> 13.5 ns), so
    /// [`Aabb::intersects`] stays scalar.
    #[cfg_attr(
        not(any(
            target_feature = "sse2",
            target_feature = "simd128",
            all(target_arch = "aarch64", target_feature = "neon")
        )),
        allow(dead_code) // used only where the lanes are
    )]
    #[inline(always)]
    pub(crate) fn intersects_in_lanes(&self, other: &Self) -> bool {
        #[cfg(any(
            target_feature = "sse2",
            target_feature = "simd128",
            all(target_arch = "aarch64", target_feature = "neon")
        ))]
        if (2..=4).contains(&D) {
            return self.intersects_by_windows(other);
        }
        self.intersects(other)
    }

    #[cfg(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_arch = "aarch64", target_feature = "neon")
    ))]
    #[inline(always)]
    fn intersects_by_windows(&self, other: &Self) -> bool {
        use wide::{f32x4, CmpLe};
        let face = |k: usize| match k.checked_sub(D) {
            None => self.lo.get(k),
            Some(k) => self.hi.get(k),
        };
        let window = |from: usize| {
            f32x4::from(core::array::from_fn::<f32, 4, _>(|j| {
                face(from + j).copied().unwrap_or(0.0)
            }))
        };
        // Window 1 lane `i`: `lo[i] <= other.hi[i]` (i < D), else `hi[i - D] <= inf`.
        let above = f32x4::from(core::array::from_fn::<f32, 4, _>(|i| {
            other.hi.get(i).copied().unwrap_or(f32::INFINITY)
        }));
        // Window 2 lane `j`: `other.lo[j - pad] <= hi[j - pad]` (j >= pad), else
        // `-inf <= lo[..]`.
        let pad = 4 - D;
        let below = f32x4::from(core::array::from_fn::<f32, 4, _>(|j| {
            j.checked_sub(pad)
                .and_then(|axis| other.lo.get(axis))
                .copied()
                .unwrap_or(f32::NEG_INFINITY)
        }));
        (window(0).cmp_le(above) & below.cmp_le(window(2 * D - 4))).all()
    }

    /// The box's centre.
    pub fn center(&self) -> [f32; D] {
        let mut c = self.lo;
        for (c, &hi) in c.iter_mut().zip(&self.hi) {
            *c = 0.5 * (*c + hi);
        }
        c
    }

    /// The smallest box holding both. NaN in either box stays NaN (see
    /// [`Aabb::from_points`]).
    pub fn union(&self, other: &Self) -> Self {
        let mut out = *self;
        for (lo, &other_lo) in out.lo.iter_mut().zip(&other.lo) {
            *lo = min_keeping_nan(*lo, other_lo);
        }
        for (hi, &other_hi) in out.hi.iter_mut().zip(&other.hi) {
            *hi = max_keeping_nan(*hi, other_hi);
        }
        out
    }
}

/// The smaller of two floats, NaN if either is NaN.
#[inline]
fn min_keeping_nan(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else {
        a.min(b)
    }
}

/// The larger of two floats, NaN if either is NaN.
#[inline]
fn max_keeping_nan(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else {
        a.max(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_is_kept() {
        let b = Aabb::from_points([1.0, f32::NAN], [0.0, 2.0]);
        assert_eq!(b.lo[0], 0.0);
        assert_eq!(b.hi[0], 1.0);
        assert!(b.lo[1].is_nan() && b.hi[1].is_nan());
        assert_eq!(b.check(), Err(Error::NonFinite { axis: 1 }));
        let u = Aabb::new([0.0; 2], [1.0; 2]).union(&b);
        assert!(u.lo[1].is_nan() && u.hi[1].is_nan());
        assert_eq!(u.lo[0], 0.0);
    }

    /// Faces drawn from a few values, so that ties, infinities and NaN meet often.
    fn faces<const D: usize>(state: &mut u64) -> [f32; D] {
        const VALUES: [f32; 8] = [
            -1.0,
            0.0,
            -0.0,
            0.5,
            1.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        core::array::from_fn(|_| {
            *state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            VALUES[(*state >> 61) as usize]
        })
    }

    fn lanes_match_scalar<const D: usize>(rounds: usize) {
        let mut state = 0x5eed_0000 + D as u64;
        for _ in 0..rounds {
            let a = Aabb::<D>::new(faces(&mut state), faces(&mut state));
            let b = Aabb::<D>::new(faces(&mut state), faces(&mut state));
            assert_eq!(a.intersects_in_lanes(&b), a.intersects(&b), "{a:?} {b:?}");
        }
    }

    #[test]
    fn the_lane_test_is_the_scalar_test() {
        // Every axis count (the lanes serve 2 to 4), NaN, infinities and signed zeros.
        let rounds = if cfg!(miri) { 200 } else { 200_000 };
        lanes_match_scalar::<1>(rounds);
        lanes_match_scalar::<2>(rounds);
        lanes_match_scalar::<3>(rounds);
        lanes_match_scalar::<4>(rounds);
        lanes_match_scalar::<5>(rounds);
    }
}
