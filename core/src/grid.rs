//! The grid: a domain box cut into slices on every axis, and the one rule that maps a
//! coordinate to a slice. BM, SS, RM and the brute-force oracle all use this rule.
//!
//! # The boundary rule
//! Axis `a` of domain `[lo, hi]` with `M` slices: slice `s` is the half-open interval
//! `[lo + s·w, lo + (s+1)·w)` with `w = (hi - lo) / M`, except the last, which is closed at
//! `hi`. A coordinate `x` lies in slice `floor((x - lo) · M / (hi - lo))`, computed in `f64`
//! and clamped to `0..M`. A closed box `[a, b]` covers slices `slice(a)..=slice(b)`: a box
//! whose upper face lies exactly on a slice boundary touches the slice above it, as a closed
//! box should. A box partly outside the domain is clamped to it; one wholly outside is an
//! [`Error::OutsideDomain`].

use crate::{Aabb, Error};

/// The most slices one axis may have, whatever the storage (keeps cell arithmetic in `u32`).
pub const MAX_SLICES_PER_AXIS: usize = 1 << 16;

/// A domain box and a number of slices per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid<const D: usize> {
    domain: Aabb<D>,
    slices: [u32; D],
}

/// An inclusive range of slices on every axis: the cells `lo[a]..=hi[a]`. It is what a box
/// covers, and the answer to Q1 ("which cells does this object touch").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CellRange<const D: usize> {
    /// First slice on each axis.
    pub lo: [u32; D],
    /// Last slice on each axis (inclusive).
    pub hi: [u32; D],
}

impl<const D: usize> Grid<D> {
    /// A grid over `domain` with `slices[a]` slices on axis `a`.
    pub fn new(domain: Aabb<D>, slices: [usize; D]) -> Result<Self, Error> {
        for axis in 0..D {
            let (lo, hi) = (domain.lo[axis], domain.hi[axis]);
            if !lo.is_finite() || !hi.is_finite() || lo >= hi {
                return Err(Error::EmptyDomain { axis });
            }
        }
        let mut counts = [0u32; D];
        for (axis, (&m, count)) in slices.iter().zip(counts.iter_mut()).enumerate() {
            if m == 0 {
                return Err(Error::ZeroSubdivisions { axis });
            }
            if m > MAX_SLICES_PER_AXIS {
                return Err(Error::TooManySubdivisions {
                    axis,
                    requested: m,
                    max: MAX_SLICES_PER_AXIS,
                });
            }
            *count = m as u32;
        }
        Ok(Self {
            domain,
            slices: counts,
        })
    }

    /// A grid over `domain` with `m` slices on every axis.
    pub fn uniform(domain: Aabb<D>, m: usize) -> Result<Self, Error> {
        Self::new(domain, [m; D])
    }

    /// The domain box.
    pub fn domain(&self) -> &Aabb<D> {
        &self.domain
    }

    /// Slices per axis.
    pub fn slices(&self) -> [u32; D] {
        self.slices
    }

    /// Total slices over all axes (`k·M` for a uniform grid): the number of masks BM keeps.
    pub fn total_slices(&self) -> usize {
        self.slices.iter().map(|&m| m as usize).sum()
    }

    /// Number of cells (`M^k` for a uniform grid), `u64::MAX` if that does not fit.
    pub fn cell_count(&self) -> u64 {
        self.slices
            .iter()
            .fold(1u64, |n, &m| n.saturating_mul(u64::from(m)))
    }

    /// The slice holding coordinate `x` on `axis`, by the boundary rule (clamped).
    /// `x` must be finite; `axis < D`.
    #[inline]
    pub fn slice_of(&self, axis: usize, x: f32) -> u32 {
        let lo = f64::from(self.domain.lo[axis]);
        let hi = f64::from(self.domain.hi[axis]);
        let m = self.slices[axis];
        let t = (f64::from(x) - lo) * f64::from(m) / (hi - lo);
        // `as` saturates: negative -> 0; the min keeps `hi` itself in the last slice.
        (t as u32).min(m - 1)
    }

    /// The slices a box covers on every axis, or why the box is bad.
    pub fn cover(&self, b: &Aabb<D>) -> Result<CellRange<D>, Error> {
        b.check()?;
        for axis in 0..D {
            if b.hi[axis] < self.domain.lo[axis] || b.lo[axis] > self.domain.hi[axis] {
                return Err(Error::OutsideDomain { axis });
            }
        }
        let mut range = CellRange {
            lo: [0; D],
            hi: [0; D],
        };
        for axis in 0..D {
            range.lo[axis] = self.slice_of(axis, b.lo[axis]);
            range.hi[axis] = self.slice_of(axis, b.hi[axis]);
        }
        Ok(range)
    }

    /// `Ok` if `cell` names a cell of this grid.
    pub fn check_cell(&self, cell: [u32; D]) -> Result<(), Error> {
        for axis in 0..D {
            if cell[axis] >= self.slices[axis] {
                return Err(Error::CellOutOfRange {
                    axis,
                    index: cell[axis],
                    slices: self.slices[axis],
                });
            }
        }
        Ok(())
    }

    /// The box of one cell (for display and for exact tests against cells).
    pub fn cell_box(&self, cell: [u32; D]) -> Aabb<D> {
        let mut b = self.domain;
        for axis in 0..D {
            let lo = f64::from(self.domain.lo[axis]);
            let w = (f64::from(self.domain.hi[axis]) - lo) / f64::from(self.slices[axis]);
            b.lo[axis] = (lo + w * f64::from(cell[axis])) as f32;
            b.hi[axis] = (lo + w * f64::from(cell[axis] + 1)) as f32;
        }
        b
    }

    /// Linear index of a cell, x fastest (used by SS and RM).
    pub fn cell_index(&self, cell: [u32; D]) -> u64 {
        let mut idx = 0u64;
        for axis in (0..D).rev() {
            idx = idx * u64::from(self.slices[axis]) + u64::from(cell[axis]);
        }
        idx
    }
}

impl<const D: usize> CellRange<D> {
    /// Whether `cell` lies in the range.
    #[inline]
    pub fn contains(&self, cell: [u32; D]) -> bool {
        (0..D).all(|a| self.lo[a] <= cell[a] && cell[a] <= self.hi[a])
    }

    /// Whether two ranges share a cell.
    #[inline]
    pub fn overlaps(&self, other: &Self) -> bool {
        (0..D).all(|a| self.lo[a] <= other.hi[a] && other.lo[a] <= self.hi[a])
    }

    /// Number of cells in the range: 0 if it is inverted (`lo > hi`) on some axis,
    /// `u64::MAX` if the count does not fit.
    pub fn cell_count(&self) -> u64 {
        (0..D).fold(1u64, |n, a| {
            let len = self.hi[a]
                .checked_sub(self.lo[a])
                .map_or(0, |d| u64::from(d) + 1);
            n.saturating_mul(len)
        })
    }

    /// The cells of the range, x fastest.
    pub fn cells(&self) -> Cells<D> {
        Cells {
            range: *self,
            next: Some(self.lo),
        }
    }
}

/// Iterator over the cells of a [`CellRange`], x fastest.
#[derive(Clone, Debug)]
pub struct Cells<const D: usize> {
    range: CellRange<D>,
    next: Option<[u32; D]>,
}

impl<const D: usize> Iterator for Cells<D> {
    type Item = [u32; D];

    fn next(&mut self) -> Option<[u32; D]> {
        let cell = self.next?;
        let mut n = cell;
        self.next = None;
        for axis in 0..D {
            if n[axis] < self.range.hi[axis] {
                n[axis] += 1;
                self.next = Some(n);
                break;
            }
            n[axis] = self.range.lo[axis];
        }
        Some(cell)
    }
}
