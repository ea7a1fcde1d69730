//! The grid: a domain box cut into slices on every axis, and the one rule that maps a
//! coordinate to a slice. BM, SS, RM and the brute-force oracle all use this rule.
//!
//! # The boundary rule
//! Axis `a` of domain `[lo, hi]` with `M` slices: slice `s` is the half-open interval
//! `[lo + s·w, lo + (s+1)·w)` with `w = (hi - lo) / M`, except the last, which is closed at
//! `hi`. A coordinate `x` lies in slice `floor((x - lo) · M / (hi - lo))`, computed in `f64`
//! and clamped to `0..M`. A closed box `[a, b]` covers slices `slice(a)..=slice(b)`: a box
//! whose upper face lies exactly on a slice boundary touches the slice above it, as a closed
//! box should.
//!
//! # Outside the domain
//! The domain is where the slices are fine, not a limit on the objects: a coordinate below
//! `lo` lies in slice 0, one above `hi` in the last slice. So a box partly or wholly outside
//! the domain covers the edge slices it clamps to, a query box does the same, and two boxes
//! that overlap always share a cell (clamping keeps the order of coordinates). The candidates
//! are then a superset of the true answer everywhere, and the exact test decides: answers
//! are exact inside and outside the domain, only slower where many objects crowd the edge
//! slices. Rays follow the same rule (see [`crate::ray::CellWalk`]).
use crate::{Aabb, Error};

/// The most slices one axis may have, whatever the storage (keeps cell arithmetic in `u32`).
pub const MAX_SLICES_PER_AXIS: usize = 1 << 16;

/// A domain box and a number of slices per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_arrays::GridFields<D>",
        into = "crate::serde_arrays::GridFields<D>"
    )
)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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

    /// Number of cells (`M^k` for a uniform grid), or `None` when it does not fit a `u64`
    /// (`k = 8, M = 256` is already `2^64`).
    pub fn checked_cell_count(&self) -> Option<u64> {
        self.slices
            .iter()
            .try_fold(1u64, |n, &m| n.checked_mul(u64::from(m)))
    }

    /// Number of cells, saturated at `u64::MAX` (see [`Grid::checked_cell_count`]).
    pub fn cell_count(&self) -> u64 {
        self.checked_cell_count().unwrap_or(u64::MAX)
    }

    /// The slice holding coordinate `x` on `axis`, by the boundary rule: clamped to the
    /// edge slices outside the domain; NaN gives slice 0, and an axis past `D` slice 0.
    #[inline]
    pub fn slice_of(&self, axis: usize, x: f32) -> u32 {
        self.slice_of_f64(axis, f64::from(x))
    }

    /// [`Grid::slice_of`] for a coordinate computed in `f64` (any value, even one past
    /// the `f32` range).
    #[inline]
    pub(crate) fn slice_of_f64(&self, axis: usize, x: f64) -> u32 {
        let (Some(&lo), Some(&hi), Some(&m)) = (
            self.domain.lo.get(axis),
            self.domain.hi.get(axis),
            self.slices.get(axis),
        ) else {
            return 0;
        };
        let (lo, hi) = (f64::from(lo), f64::from(hi));
        let t = (x - lo) * f64::from(m) / (hi - lo);
        // `as` saturates (negative and NaN -> 0); the min keeps `hi` and everything above
        // it in the last slice. `m >= 1` by construction.
        (t as u32).min(m.saturating_sub(1))
    }

    /// The slices a box covers on every axis (clamped to the edge slices where it lies
    /// outside the domain), or why the box is bad (NaN, infinite, inverted).
    pub fn cover(&self, b: &Aabb<D>) -> Result<CellRange<D>, Error> {
        b.check()?;
        let mut range = CellRange {
            lo: [0; D],
            hi: [0; D],
        };
        let axes = range.lo.iter_mut().zip(range.hi.iter_mut());
        for (axis, ((lo, hi), (&b_lo, &b_hi))) in axes.zip(b.lo.iter().zip(&b.hi)).enumerate() {
            *lo = self.slice_of(axis, b_lo);
            *hi = self.slice_of(axis, b_hi);
        }
        Ok(range)
    }

    /// `Ok` if `cell` names a cell of this grid.
    pub fn check_cell(&self, cell: [u32; D]) -> Result<(), Error> {
        let bad = cell
            .iter()
            .zip(&self.slices)
            .enumerate()
            .find(|(_, (c, m))| c >= m);
        match bad {
            Some((axis, (&index, &slices))) => Err(Error::CellOutOfRange {
                axis,
                index,
                slices,
            }),
            None => Ok(()),
        }
    }

    /// The box of one cell (for display and for exact tests against cells).
    pub fn cell_box(&self, cell: [u32; D]) -> Aabb<D> {
        let mut b = self.domain;
        let axes = b.lo.iter_mut().zip(b.hi.iter_mut());
        for ((lo, hi), (&c, &m)) in axes.zip(cell.iter().zip(&self.slices)) {
            let start = f64::from(*lo);
            let w = (f64::from(*hi) - start) / f64::from(m);
            *lo = (start + w * f64::from(c)) as f32;
            *hi = (start + w * (f64::from(c) + 1.0)) as f32;
        }
        b
    }

    /// Linear index of a cell, x fastest (used by SS and RM). Meaningful for a cell of
    /// this grid when [`Grid::checked_cell_count`] is `Some`; it wraps (never panics)
    /// otherwise.
    pub fn cell_index(&self, cell: [u32; D]) -> u64 {
        cell.iter()
            .zip(&self.slices)
            .rev()
            .fold(0u64, |idx, (&c, &m)| {
                idx.wrapping_mul(u64::from(m)).wrapping_add(u64::from(c))
            })
    }
}

impl<const D: usize> CellRange<D> {
    /// Whether `cell` lies in the range.
    #[inline]
    pub fn contains(&self, cell: [u32; D]) -> bool {
        self.axes()
            .zip(&cell)
            .all(|((lo, hi), c)| lo <= c && c <= hi)
    }

    /// Whether two ranges share a cell.
    #[inline]
    pub fn overlaps(&self, other: &Self) -> bool {
        self.axes()
            .zip(other.axes())
            .all(|((lo, hi), (other_lo, other_hi))| lo <= other_hi && other_lo <= hi)
    }

    /// `(lo, hi)` per axis.
    #[inline]
    fn axes(&self) -> impl Iterator<Item = (&u32, &u32)> {
        self.lo.iter().zip(&self.hi)
    }

    /// Number of cells in the range: 0 when it is inverted on some axis (`lo > hi`), `None`
    /// when the count does not fit a `u64`.
    pub fn checked_cell_count(&self) -> Option<u64> {
        if self.is_empty() {
            return Some(0);
        }
        self.axes()
            .try_fold(1u64, |n, (&lo, &hi)| n.checked_mul(u64::from(hi - lo) + 1))
    }

    /// Number of cells in the range, saturated at `u64::MAX`; 0 for an inverted range.
    pub fn cell_count(&self) -> u64 {
        self.checked_cell_count().unwrap_or(u64::MAX)
    }

    /// Whether the range holds no cell (inverted on some axis).
    pub fn is_empty(&self) -> bool {
        self.axes().any(|(lo, hi)| lo > hi)
    }

    /// The cells of the range, x fastest (none for an inverted range).
    pub fn cells(&self) -> Cells<D> {
        Cells {
            range: *self,
            next: (!self.is_empty()).then_some(self.lo),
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
        for (c, (&lo, &hi)) in n.iter_mut().zip(self.range.axes()) {
            if *c < hi {
                *c += 1;
                self.next = Some(n);
                break;
            }
            *c = lo;
        }
        Some(cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(m: usize) -> Grid<1> {
        Grid::uniform(Aabb::new([0.0], [1.0]), m).unwrap()
    }

    #[test]
    fn faces_and_interior_boundaries() {
        let g = unit(4);
        // The lower face is slice 0, the upper face belongs to the last slice.
        assert_eq!(g.slice_of(0, 0.0), 0);
        assert_eq!(g.slice_of(0, 1.0), 3);
        // A boundary belongs to the slice above it.
        assert_eq!(g.slice_of(0, 0.25), 1);
        assert_eq!(g.slice_of(0, 0.5), 2);
        assert_eq!(g.slice_of(0, 0.75), 3);
        // Just below a boundary: the slice below.
        assert_eq!(g.slice_of(0, f32::from_bits(0.5f32.to_bits() - 1)), 1);
        assert_eq!(g.slice_of(0, f32::from_bits(1.0f32.to_bits() - 1)), 3);
    }

    #[test]
    fn ties_of_a_box_face_on_a_boundary() {
        let g = Grid::uniform(Aabb::new([0.0; 2], [4.0; 2]), 4).unwrap();
        // Upper face on a boundary touches the slice above; lower face on one starts there.
        let r = g.cover(&Aabb::new([1.0, 0.5], [2.0, 3.0])).unwrap();
        assert_eq!((r.lo, r.hi), ([1, 0], [2, 3]));
        // A point on a corner lies in the cell above-right of it.
        let r = g.cover(&Aabb::new([2.0; 2], [2.0; 2])).unwrap();
        assert_eq!((r.lo, r.hi), ([2, 2], [2, 2]));
    }

    #[test]
    fn outside_clamps_to_the_edge_slices() {
        let g = unit(8);
        assert_eq!(g.slice_of(0, -1.0), 0);
        assert_eq!(g.slice_of(0, -f32::MAX), 0);
        assert_eq!(g.slice_of(0, 1.5), 7);
        assert_eq!(g.slice_of(0, f32::MAX), 7);
        assert_eq!(g.slice_of(0, f32::NAN), 0);
        assert_eq!(g.slice_of(1, 0.5), 0, "an axis past D");
        assert_eq!(g.slice_of_f64(0, 1e300), 7);
        let r = g.cover(&Aabb::new([2.0], [3.0])).unwrap();
        assert_eq!((r.lo, r.hi), ([7], [7]));
        let r = g.cover(&Aabb::new([-3.0], [-2.0])).unwrap();
        assert_eq!((r.lo, r.hi), ([0], [0]));
        let r = g.cover(&Aabb::new([-3.0], [3.0])).unwrap();
        assert_eq!((r.lo, r.hi), ([0], [7]));
        assert_eq!(
            g.cover(&Aabb::new([0.5], [0.4])),
            Err(Error::InvertedBox { axis: 0 })
        );
    }

    #[test]
    fn subnormal_coordinates_and_domains() {
        let g = unit(8);
        let tiny = f32::from_bits(1);
        assert!(tiny.is_subnormal());
        assert_eq!(g.slice_of(0, tiny), 0);
        assert_eq!(g.slice_of(0, -tiny), 0);
        // A domain of one normal float's width cut in two: the subnormal half is slice 0.
        let g = Grid::uniform(Aabb::new([0.0], [f32::MIN_POSITIVE]), 2).unwrap();
        assert_eq!(g.slice_of(0, f32::MIN_POSITIVE / 2.0), 1);
        assert_eq!(g.slice_of(0, f32::MIN_POSITIVE / 4.0), 0);
        assert_eq!(g.slice_of(0, f32::MIN_POSITIVE), 1);
    }

    #[test]
    fn counts_are_checked() {
        let g = Grid::uniform(Aabb::new([0.0; 4], [1.0; 4]), 65536).unwrap();
        assert_eq!(g.checked_cell_count(), None);
        assert_eq!(g.cell_count(), u64::MAX);
        let g = Grid::new(Aabb::new([0.0; 3], [1.0; 3]), [2, 3, 4]).unwrap();
        assert_eq!(g.checked_cell_count(), Some(24));
        let r = CellRange {
            lo: [0, 5],
            hi: [65535, 4],
        };
        assert!(r.is_empty());
        assert_eq!(r.cell_count(), 0);
        assert_eq!(r.cells().next(), None);
        let r = CellRange {
            lo: [1, 2],
            hi: [2, 4],
        };
        assert_eq!(r.cell_count(), 6);
        assert_eq!(r.cells().count(), 6);
    }
}
