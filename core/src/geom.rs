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
}
