//! Axis-aligned boxes in `D` dimensions.

use crate::Error;

/// A closed axis-aligned box `[lo, hi]` in `D` dimensions. Points are boxes with `lo == hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<const D: usize> {
    /// Lower corner.
    pub lo: [f32; D],
    /// Upper corner.
    pub hi: [f32; D],
}

impl<const D: usize> Aabb<D> {
    /// A box from its corners; not checked (see [`Aabb::check`]).
    pub const fn new(lo: [f32; D], hi: [f32; D]) -> Self {
        Self { lo, hi }
    }

    /// The smallest box holding both points, in any order.
    pub fn from_points(a: [f32; D], b: [f32; D]) -> Self {
        let mut lo = a;
        let mut hi = b;
        for axis in 0..D {
            lo[axis] = a[axis].min(b[axis]);
            hi[axis] = a[axis].max(b[axis]);
        }
        Self { lo, hi }
    }

    /// `Ok` if every coordinate is finite and `lo <= hi` on every axis.
    pub fn check(&self) -> Result<(), Error> {
        for axis in 0..D {
            if !self.lo[axis].is_finite() || !self.hi[axis].is_finite() {
                return Err(Error::NonFinite { axis });
            }
        }
        for axis in 0..D {
            if self.lo[axis] > self.hi[axis] {
                return Err(Error::InvertedBox { axis });
            }
        }
        Ok(())
    }

    /// The exact closed-box overlap test (the paper's `DET_TEST` for boxes).
    #[inline]
    pub fn intersects(&self, other: &Self) -> bool {
        (0..D).all(|a| self.lo[a] <= other.hi[a] && other.lo[a] <= self.hi[a])
    }

    /// The box's centre.
    pub fn center(&self) -> [f32; D] {
        let mut c = self.lo;
        for (a, c) in c.iter_mut().enumerate() {
            *c = 0.5 * (self.lo[a] + self.hi[a]);
        }
        c
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Self) -> Self {
        let mut out = *self;
        for a in 0..D {
            out.lo[a] = self.lo[a].min(other.lo[a]);
            out.hi[a] = self.hi[a].max(other.hi[a]);
        }
        out
    }
}
