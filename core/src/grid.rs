//! The grid: a domain box cut into slices on every axis, and the one rule that maps a
//! coordinate to a slice. BM, SS, RM and the brute-force oracle all use this rule.
//!
//! # The boundary rule
//! Axis `a` of domain `[lo, hi]` with `M` slices: slice `s` is the half-open interval
//! `[lo + s·w, lo + (s+1)·w)` with `w = (hi - lo) / M`, except the last, which is closed at
//! `hi`. A coordinate `x` lies in slice `floor((x - lo) · scale)` with the per-axis
//! `scale = M / (hi - lo)` computed once, everything in `f32` (one subtraction, one
//! multiplication, no division per call: no soft-float `f64` on a single-precision FPU),
//! clamped to `0..M`. A closed box `[a, b]` covers slices `slice(a)..=slice(b)`: a box
//! whose upper face lies exactly on a slice boundary touches the slice above it, as a closed
//! box should.
//!
//! # Why rounding does not matter, and where it would
//! The `f32` rule rounds, so its boundaries are not exactly at `lo + s·w`. Box, cell and
//! pair answers need only that the rule is **monotone** (it is: each step is a monotone
//! rounding): then two overlapping boxes have overlapping slice ranges, and the candidates
//! are a superset of the exact answer. The ray walk needs more: it must step exactly where
//! the rule changes value, so it takes its boundaries from [`Grid::boundary`], the least
//! `f32` whose slice is at least `s`, found by searching the rule itself.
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
#[derive(Clone, Copy, PartialEq)]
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
    /// Slices per unit of length on each axis, `M / (hi - lo)`: derived from the two
    /// fields above once, so that [`Grid::slice_of`] does not divide.
    scale: [f32; D],
    /// The same constants as 4-lane rows for [`Grid::cover`] (up to four axes), derived once
    /// so that a cover loads them instead of assembling them from the fields above.
    #[cfg(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_arch = "aarch64", target_feature = "neon")
    ))]
    lanes: CoverLanes,
}

// By hand: the lanes repeat the fields and stay out of the output.
impl<const D: usize> core::fmt::Debug for Grid<D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Grid")
            .field("domain", &self.domain)
            .field("slices", &self.slices)
            .field("scale", &self.scale)
            .finish()
    }
}

/// [`Grid::cover`]'s constants, one lane an axis (the lanes past `D` zero): the domain's
/// low faces, the scales, the last slice `M - 1` as an `f32` (exact: `M <= 2^16`), and the
/// domain's high faces (for [`Grid::cover_and_holds`]).
#[cfg(any(
    target_feature = "sse2",
    target_feature = "simd128",
    all(target_arch = "aarch64", target_feature = "neon")
))]
#[derive(Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
struct CoverLanes {
    origin: [f32; 4],
    scale: [f32; 4],
    last: [f32; 4],
    top: [f32; 4],
}

#[cfg(any(
    target_feature = "sse2",
    target_feature = "simd128",
    all(target_arch = "aarch64", target_feature = "neon")
))]
impl CoverLanes {
    fn new<const D: usize>(domain: &Aabb<D>, scale: &[f32; D], slices: &[u32; D]) -> Self {
        let lane = |x: Option<f32>| x.unwrap_or(0.0);
        Self {
            origin: core::array::from_fn(|i| lane(domain.lo.get(i).copied())),
            top: core::array::from_fn(|i| lane(domain.hi.get(i).copied())),
            scale: core::array::from_fn(|i| lane(scale.get(i).copied())),
            last: core::array::from_fn(|i| {
                lane(slices.get(i).map(|&m| m.saturating_sub(1) as f32))
            }),
        }
    }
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
        let mut scale = [0f32; D];
        let axes = slices.iter().zip(counts.iter_mut()).zip(scale.iter_mut());
        for (axis, ((&m, count), scale)) in axes.enumerate() {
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
            *scale = axis_scale(domain.lo[axis], domain.hi[axis], m as u32);
        }
        Ok(Self {
            domain,
            slices: counts,
            scale,
            #[cfg(any(
                target_feature = "sse2",
                target_feature = "simd128",
                all(target_arch = "aarch64", target_feature = "neon")
            ))]
            lanes: CoverLanes::new(&domain, &scale, &counts),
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

    /// Slices on `axis` (0 past `D`). Read in place: indexing the array `slices()` returns
    /// with an axis known only at run time puts a copy of it on the stack first.
    #[inline(always)]
    pub(crate) fn slices_on(&self, axis: usize) -> u32 {
        self.slices.get(axis).copied().unwrap_or(0)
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
        let (Some(&lo), Some(&scale), Some(&m)) = (
            self.domain.lo.get(axis),
            self.scale.get(axis),
            self.slices.get(axis),
        ) else {
            return 0;
        };
        slice_in(x, lo, scale, m)
    }

    /// Boundary `s` on `axis`: the least `f32` whose slice is at least `s`, for `s` in
    /// `1..M` (the places where [`Grid::slice_of`] changes value, as the ray walk steps on
    /// them); `None` for `s = 0`, `s >= M` and an axis past `D`. It lies in `(lo, hi]` and
    /// near `lo + s·(hi - lo)/M`; found by searching the rule itself, so it is exact
    /// whatever the rule's rounding.
    #[inline]
    pub fn boundary(&self, axis: usize, s: u32) -> Option<f32> {
        let (Some(&lo), Some(&hi), Some(&scale), Some(&m)) = (
            self.domain.lo.get(axis),
            self.domain.hi.get(axis),
            self.scale.get(axis),
            self.slices.get(axis),
        ) else {
            return None;
        };
        if s == 0 || s >= m {
            return None;
        }
        // Usually the guess `lo + s/scale` is the boundary itself or one ulp off. (`max`
        // and `min`, not `clamp`: clamp panics on bounds it cannot prove ordered.)
        let guess = (lo + s as f32 / scale).max(lo).min(hi);
        let reached = |key: u32| slice_in(key_to_f32(key), lo, scale, m) >= s;
        if slice_in(guess, lo, scale, m) >= s {
            if slice_in(guess.next_down(), lo, scale, m) < s {
                return Some(guess);
            }
        } else if slice_in(guess.next_up(), lo, scale, m) >= s {
            return Some(guess.next_up());
        }
        Some(boundary_search(lo, hi, guess, &reached))
    }

    /// Whether box `b` lies inside the domain (faces on its boundary included).
    #[inline]
    pub fn holds(&self, b: &Aabb<D>) -> bool {
        let mut inside = true;
        for axis in 0..D {
            inside &= (self.domain.lo[axis] <= b.lo[axis]) & (b.hi[axis] <= self.domain.hi[axis]);
        }
        inside
    }

    /// The slices a box covers on every axis (clamped to the edge slices where it lies
    /// outside the domain), or why the box is bad (NaN, infinite, inverted).
    #[inline(always)]
    pub fn cover(&self, b: &Aabb<D>) -> Result<CellRange<D>, Error> {
        self.cover_and_holds(b).map(|(range, _)| range)
    }

    /// [`Grid::cover`] and [`Grid::holds`] at once: the updates need both, and in lanes the
    /// second is two compares on what the first loaded.
    #[inline(always)]
    pub(crate) fn cover_and_holds(&self, b: &Aabb<D>) -> Result<(CellRange<D>, bool), Error> {
        #[cfg(any(
            target_feature = "sse2",
            target_feature = "simd128",
            all(target_arch = "aarch64", target_feature = "neon")
        ))]
        if D <= 4 {
            return self.cover_in_lanes(b);
        }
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
        Ok((range, self.holds(b)))
    }

    /// [`Grid::cover`] for up to four axes, each step of the rule on all axes and both
    /// faces in one vector instruction (the scalar form spent about 80 instructions of a
    /// 3D move, most of them clamping six saturating float-to-int conversions). Same
    /// rounding as [`slice_in`]: the subtraction and multiplication are the same IEEE
    /// operations, and clamping to `0..=M-1` before truncating (NaN to 0) gives what the
    /// saturating `as u32` and `min` give (`M - 1 < 2^16` is exact in `f32`).
    #[cfg(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_arch = "aarch64", target_feature = "neon")
    ))]
    #[inline(always)]
    fn cover_in_lanes(&self, b: &Aabb<D>) -> Result<(CellRange<D>, bool), Error> {
        use wide::{f32x4, CmpGe, CmpGt, CmpLe, CmpLt};
        let lanes = |x: &[f32; D]| {
            let mut a = [0f32; 4];
            a.iter_mut().zip(x).for_each(|(a, &x)| *a = x);
            f32x4::from(a)
        };
        let (lo, hi) = (lanes(&b.lo), lanes(&b.hi));
        // Finite and not inverted: `-inf < lo <= hi < inf` (NaN fails every compare).
        let sound = lo.cmp_gt(f32x4::splat(f32::NEG_INFINITY))
            & lo.cmp_le(hi)
            & hi.cmp_lt(f32x4::splat(f32::INFINITY));
        if !sound.all() {
            // The padding lanes (0 <= 0) are sound: the fault is on a real axis.
            b.check()?;
        }
        let CoverLanes {
            origin,
            scale,
            last,
            top,
        } = self.lanes;
        let (origin, scale, last) = (f32x4::from(origin), f32x4::from(scale), f32x4::from(last));
        // The padding lanes (0 in the box and the domain) are inside.
        let inside = (lo.cmp_ge(origin) & hi.cmp_le(f32x4::from(top))).all();
        // `t & (t >= 0)`: negative and NaN (`0 · ∞`) lanes to 0, on every backend alike;
        // then no lane is NaN, so `fast_min` is exact.
        let slice = |x: f32x4| {
            let t = (x - origin) * scale;
            (t & t.cmp_ge(f32x4::ZERO)).fast_min(last).fast_trunc_int()
        };
        let (lo, hi) = (slice(lo).to_array(), slice(hi).to_array());
        let mut range = CellRange {
            lo: [0; D],
            hi: [0; D],
        };
        range.lo.iter_mut().zip(lo).for_each(|(r, s)| *r = s as u32);
        range.hi.iter_mut().zip(hi).for_each(|(r, s)| *r = s as u32);
        Ok((range, inside))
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

    /// The box of one cell (for display and for exact tests against cells): from boundary
    /// `c` to boundary `c + 1` on each axis ([`Grid::boundary`]; the domain's faces for the
    /// edge slices), so the points of the box's interior lie in the cell.
    pub fn cell_box(&self, cell: [u32; D]) -> Aabb<D> {
        let mut b = self.domain;
        let axes = b.lo.iter_mut().zip(b.hi.iter_mut()).enumerate();
        for ((axis, (lo, hi)), &c) in axes.zip(cell.iter()) {
            if let Some(x) = self.boundary(axis, c) {
                *lo = x;
            }
            if let Some(x) = self.boundary(axis, c.saturating_add(1)) {
                *hi = x;
            }
            // A cell past the last slice: the last slice's box (never inverted).
            if *lo > *hi {
                *lo = *hi;
            }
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

/// [`Grid::boundary`] when the guess is more than an ulp off: the least key `reached`
/// accepts, by galloping from the guess and halving (at most about 64 evaluations).
#[inline(never)]
fn boundary_search(lo: f32, hi: f32, guess: f32, reached: &dyn Fn(u32) -> bool) -> f32 {
    // Invariant: `below` is short of slice `s`, `above` reaches it (`lo` is in slice 0,
    // `hi` in the last: see `axis_scale`).
    let (mut below, mut above) = (f32_key(lo), f32_key(hi));
    let guess = f32_key(guess);
    // From the guess, gallop outwards (1, 2, 4, ... steps) to a bracket, then halve it:
    // a couple of evaluations when the guess is off by an ulp or two, at most about 64
    // however far it is (a catastrophic `x - lo` can make it far).
    if guess > below && guess < above {
        let up = !reached(guess);
        if up {
            below = guess;
        } else {
            above = guess;
        }
        let mut step = 1u32;
        for _ in 0..32 {
            let probe = if up {
                below.saturating_add(step)
            } else {
                above.saturating_sub(step)
            };
            if probe <= below || probe >= above {
                break;
            }
            match (reached(probe), up) {
                (true, true) => {
                    above = probe;
                    break;
                }
                (false, false) => {
                    below = probe;
                    break;
                }
                (true, false) => above = probe,
                (false, true) => below = probe,
            }
            step = step.saturating_mul(2);
        }
    }
    for _ in 0..33 {
        if above - below <= 1 {
            break;
        }
        let mid = below + (above - below) / 2;
        if reached(mid) {
            above = mid;
        } else {
            below = mid;
        }
    }
    key_to_f32(above)
}

/// `M / (hi - lo)` in `f32` for a finite domain axis `lo < hi`: `lo` is then in slice 0 and
/// `hi` in slice `M - 1` or above (the product `(hi - lo)·scale` rounds to within an ulp of
/// `M`, and `M - 1 < M·(1 - 2^-24)` for `M <= 2^16`). A domain wider than `f32::MAX` is
/// halved first so the scale stays finite; one narrower than `M / f32::MAX` (a few
/// subnormals) gets an infinite scale, which keeps the rule monotone (its only property
/// answers depend on) with every point above `lo` in the last slice.
fn axis_scale(lo: f32, hi: f32, m: u32) -> f32 {
    let extent = hi - lo;
    if extent.is_finite() {
        m as f32 / extent
    } else {
        (m as f32 * 0.5) / (hi * 0.5 - lo * 0.5)
    }
}

/// The boundary rule on one axis: `floor((x - lo) · scale)` clamped to `0..m`.
#[inline(always)]
fn slice_in(x: f32, lo: f32, scale: f32, m: u32) -> u32 {
    // `as` saturates (negative and NaN -> 0, also `0 · ∞`); the min keeps `hi` and
    // everything above it in the last slice. `m >= 1` by construction.
    (((x - lo) * scale) as u32).min(m.saturating_sub(1))
}

/// An order-preserving `u32` key of an `f32` (`-0.0` just below `+0.0`), so that the
/// floats between two finite ones are the keys between theirs.
fn f32_key(x: f32) -> u32 {
    let bits = x.to_bits();
    if bits >> 31 == 1 {
        !bits
    } else {
        bits | 1 << 31
    }
}

/// The inverse of [`f32_key`].
fn key_to_f32(key: u32) -> f32 {
    f32::from_bits(if key >> 31 == 1 {
        key & !(1 << 31)
    } else {
        !key
    })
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
    /// A small seeded generator (xorshift64*), so the random grids below are reproducible.
    struct Gen(u64);

    impl Gen {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }

        fn below(&mut self, n: u64) -> u64 {
            self.next() % n.max(1)
        }

        /// A finite `f32` of any magnitude: random bits, re-drawn until finite.
        fn any_finite(&mut self) -> f32 {
            loop {
                let x = f32::from_bits(self.next() as u32);
                if x.is_finite() {
                    return x;
                }
            }
        }

        /// A domain axis `lo < hi`: ordinary, far from zero, tiny, huge or random bits.
        fn axis(&mut self) -> (f32, f32) {
            loop {
                let (lo, hi) = match self.below(6) {
                    0 => (-(self.below(100) as f32), 1.0 + self.below(100) as f32),
                    1 => {
                        let base = 1e6 + self.below(1000) as f32;
                        (base, base + 0.5 + self.below(50) as f32)
                    }
                    2 => (0.0, f32::from_bits(1 + self.below(1 << 24) as u32)),
                    3 => (-f32::MAX, f32::MAX),
                    4 => (-3.0e38, 1.0 + self.below(10) as f32),
                    _ => {
                        let (a, b) = (self.any_finite(), self.any_finite());
                        (a.min(b), a.max(b))
                    }
                };
                if lo < hi {
                    return (lo, hi);
                }
            }
        }
    }

    fn random_grid(gen: &mut Gen) -> Grid<1> {
        let (lo, hi) = gen.axis();
        let m = match gen.below(3) {
            0 => 1 + gen.below(8),
            1 => 1 + gen.below(300),
            _ => 1 + gen.below(MAX_SLICES_PER_AXIS as u64),
        };
        Grid::uniform(Aabb::new([lo], [hi]), m as usize).unwrap()
    }

    #[test]
    fn boundaries_are_where_the_rule_changes() {
        let mut gen = Gen(0x5eed_0fb0_a4a4);
        // Fewer rounds under Miri, which interprets every operation.
        for _ in 0..if cfg!(miri) { 30 } else { 3000 } {
            let g = random_grid(&mut gen);
            let m = g.slices()[0];
            let (lo, hi) = (g.domain().lo[0], g.domain().hi[0]);
            assert_eq!(g.slice_of(0, lo), 0, "{g:?}");
            assert_eq!(g.slice_of(0, hi), m - 1, "{g:?}");
            assert_eq!(g.boundary(0, 0), None);
            assert_eq!(g.boundary(0, m), None);
            assert_eq!(g.boundary(1, 1), None, "an axis past D");
            // Every boundary when there are few, else a random sample of them.
            let count = (m - 1).min(200);
            let mut previous = lo;
            for k in 1..=count {
                let s = if m - 1 <= 200 {
                    k
                } else {
                    1 + gen.below(u64::from(m - 1)) as u32
                };
                let b = g.boundary(0, s).unwrap();
                assert!(lo < b && b <= hi, "boundary {s} = {b} of {g:?}");
                assert!(g.slice_of(0, b) >= s, "at boundary {s} = {b} of {g:?}");
                assert!(
                    g.slice_of(0, b.next_down()) < s,
                    "below boundary {s} = {b} of {g:?}"
                );
                if m - 1 <= 200 {
                    assert!(previous <= b, "boundaries in order: {g:?}");
                    previous = b;
                }
            }
        }
    }

    #[test]
    fn the_rule_is_monotone() {
        let mut gen = Gen(0x0b5e_55ed);
        // Fewer rounds under Miri, which interprets every operation.
        for _ in 0..if cfg!(miri) { 20 } else { 2000 } {
            let g = random_grid(&mut gen);
            let (lo, hi) = (g.domain().lo[0], g.domain().hi[0]);
            let mut xs = [0f32; 64];
            for x in xs.iter_mut() {
                *x = match gen.below(3) {
                    0 => gen.any_finite(),
                    // A point of the domain, so most pairs land on different slices.
                    _ => lo + (hi - lo) * (gen.below(1 << 20) as f32 / (1 << 20) as f32),
                };
            }
            xs.sort_by(f32::total_cmp);
            for pair in xs.windows(2) {
                let (a, b) = (g.slice_of(0, pair[0]), g.slice_of(0, pair[1]));
                assert!(
                    a <= b,
                    "{} -> {a} above {} -> {b} in {g:?}",
                    pair[0],
                    pair[1]
                );
            }
        }
    }

    /// Per axis, what `cover` must give: the scalar rule on each face, or the first bad
    /// axis's error.
    fn cover_by_axes<const D: usize>(g: &Grid<D>, b: &Aabb<D>) -> Result<CellRange<D>, Error> {
        b.check()?;
        Ok(CellRange {
            lo: core::array::from_fn(|axis| g.slice_of(axis, b.lo[axis])),
            hi: core::array::from_fn(|axis| g.slice_of(axis, b.hi[axis])),
        })
    }

    /// A coordinate for `cover`'s tests: near the domain, on a boundary, far outside,
    /// signed zero, or (rarely) NaN or infinite.
    fn coordinate(gen: &mut Gen, g: &Grid<1>) -> f32 {
        let (lo, hi) = (g.domain().lo[0], g.domain().hi[0]);
        match gen.below(12) {
            0 => gen.any_finite(),
            1 => g
                .boundary(0, gen.below(u64::from(g.slices()[0])) as u32)
                .unwrap_or(lo),
            2 => [lo, hi, -0.0, 0.0, f32::MAX, -f32::MAX][gen.below(6) as usize],
            3 if gen.below(8) == 0 => {
                [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][gen.below(3) as usize]
            }
            _ => lo + (hi - lo) * (gen.below(1 << 20) as f32 / (1 << 20) as f32),
        }
    }

    fn cover_matches_the_rule_in<const D: usize>(gen: &mut Gen, rounds: usize) {
        for _ in 0..rounds {
            let axes: [Grid<1>; D] = core::array::from_fn(|_| random_grid(gen));
            let g = Grid::<D>::new(
                Aabb::<D>::new(
                    core::array::from_fn(|a| axes[a].domain().lo[0]),
                    core::array::from_fn(|a| axes[a].domain().hi[0]),
                ),
                core::array::from_fn(|a| axes[a].slices()[0] as usize),
            )
            .unwrap();
            let mut b = Aabb::<D>::new(
                core::array::from_fn(|a| coordinate(gen, &axes[a])),
                core::array::from_fn(|a| coordinate(gen, &axes[a])),
            );
            if gen.below(4) != 0 {
                // Mostly sound boxes, so most rounds reach the slices.
                for a in 0..D {
                    if b.lo[a] > b.hi[a] {
                        core::mem::swap(&mut b.lo[a], &mut b.hi[a]);
                    }
                }
            }
            assert_eq!(g.cover(&b), cover_by_axes(&g, &b), "{b:?} in {g:?}");
            // The lanes' domain test is `holds`, faces included, padding lanes inside.
            let by_axes = cover_by_axes(&g, &b).map(|range| (range, g.holds(&b)));
            assert_eq!(g.cover_and_holds(&b), by_axes, "{b:?} in {g:?}");
        }
    }

    #[test]
    fn cover_matches_the_rule_on_every_axis() {
        // `cover` takes a vector path for up to four axes: it must give the scalar rule's
        // slices and errors, whatever the domain's scale (tiny domains: an infinite scale,
        // `0 · ∞` at the lower face) and whatever the box.
        let mut gen = Gen(0xc0de_2026_1225);
        let rounds = if cfg!(miri) { 20 } else { 3000 };
        cover_matches_the_rule_in::<1>(&mut gen, rounds);
        cover_matches_the_rule_in::<2>(&mut gen, rounds);
        cover_matches_the_rule_in::<3>(&mut gen, rounds);
        cover_matches_the_rule_in::<4>(&mut gen, rounds);
        cover_matches_the_rule_in::<5>(&mut gen, rounds);
        // An infinite scale: the lower face itself is `0 · ∞`, slice 0 by the rule.
        let tiny = f32::from_bits(1);
        let g = Grid::uniform(Aabb::new([0.0; 3], [tiny; 3]), MAX_SLICES_PER_AXIS).unwrap();
        let b = Aabb::new([0.0; 3], [tiny; 3]);
        assert_eq!(g.cover(&b), cover_by_axes(&g, &b));
        assert_eq!(g.cover(&b).map(|r| r.lo), Ok([0; 3]));
    }

    #[test]
    fn cell_boxes_hold_their_cells() {
        let g = Grid::new(Aabb::new([-1.0, 1e6], [3.0, 1e6 + 7.0]), [7, 13]).unwrap();
        for cell in (CellRange {
            lo: [0, 0],
            hi: [6, 12],
        })
        .cells()
        {
            let b = g.cell_box(cell);
            for axis in 0..2 {
                assert_eq!(g.slice_of(axis, b.lo[axis]), cell[axis]);
                let top = g.slice_of(axis, b.hi[axis].next_down());
                assert_eq!(top, cell[axis], "{cell:?} {b:?}");
            }
        }
        let b = g.cell_box([0, 12]);
        assert_eq!(
            (b.lo[0], b.hi[1]),
            (-1.0, 1e6 + 7.0),
            "edge cells reach the faces"
        );
    }
    #[test]
    fn the_ray_walk_steps_on_the_boundaries() {
        use crate::ray::{CellWalk, Ray, Real};
        let mut gen = Gen(0x0a1c_e5ee);
        // Fewer rounds under Miri, which interprets every operation.
        for _ in 0..if cfg!(miri) { 10 } else { 500 } {
            let g = random_grid(&mut gen);
            let m = g.slices()[0];
            if m > 5000 {
                continue; // long walks: the sampled boundary test covers those grids
            }
            let (lo, hi) = (g.domain().lo[0], g.domain().hi[0]);
            if cfg!(not(feature = "f64")) && !(hi - lo).is_finite() {
                // In `f32` the distances past `f32::MAX` are infinite: no boundary there.
                continue;
            }
            let up = gen.below(2) == 0;
            let o = if up { lo } else { hi };
            let ray = Ray::new([o], [if up { 1.0 } else { -1.0 }]).unwrap();
            let mut expected = g.slice_of(0, o);
            let mut n = 0;
            for c in CellWalk::new(&g, &ray) {
                assert_eq!(c.cell, [expected], "{g:?} from {o}");
                // Where the walk leaves the cell: exactly at the boundary it crosses.
                let crosses = if up { expected + 1 < m } else { expected > 0 };
                if crosses {
                    let b = g.boundary(0, if up { expected + 1 } else { expected });
                    let t = (Real::from(b.unwrap()) - Real::from(o)).abs();
                    let t = crate::ray::to_f32(t);
                    assert_eq!(c.t_exit, t, "exit of {expected} in {g:?}");
                }
                expected = if up {
                    expected + 1
                } else {
                    expected.wrapping_sub(1)
                };
                n += 1;
            }
            let want = if up {
                m - g.slice_of(0, o)
            } else {
                g.slice_of(0, o) + 1
            };
            assert_eq!(n, want, "every slice once: {g:?}");
        }
    }
}
