//! The cell walk: the grid cells a ray crosses, in order.

use super::{to_f32, Ray, Real};
use crate::{Aabb, Grid};

/// One cell of a [`CellWalk`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayCell<const D: usize> {
    /// The cell.
    pub cell: [u32; D],
    /// Distance where the ray enters it (the range start for the first cell).
    pub t_enter: f32,
    /// Distance where the ray leaves it (the range end for the last cell, `∞` for a ray
    /// without end).
    pub t_exit: f32,
    /// The axis whose slice changed from the previous cell; `D` for the first cell.
    pub changed: usize,
}

/// The cells a ray crosses, in order (Amanatides–Woo), with their entry and exit distances.
///
/// # Which cells
/// For every `t` of the walked range, every cell holding the point at `t` by the boundary
/// rule of [`Grid::slice_of`], with its clamping, is visited. Outside the domain the point's
/// cell is the edge cell it clamps to, which is where an object sticking out of the domain
/// is registered, so a ray meets every object it hits in some visited cell whatever the
/// object's position.
///
/// Precisely: a boundary's distance is computed in `f64` (in `f32` without the `f64`
/// feature) as [`Ray::clip`] computes a box's slab distances,
/// `(boundary - origin) / direction`, so the walk and the exact box test
/// round alike, and rounding is monotone. On each axis the slices then own closed ranges of
/// `t` that follow each other, and the walk visits, for every `t`, **every** cell whose
/// ranges on all axes hold `t`. A box the exact test hits at `t` holds `t` in the ranges of
/// the slices it is registered in, so it is found in a cell visited at `t`.
///
/// Usually that is one cell, or two at a boundary. Where boundaries of several axes have the
/// same distance (the ray crosses an edge or a corner), or whole runs of boundaries round
/// to one distance (an origin so far away that `f64` cannot tell the slices' distances
/// apart), the cells holding that `t` form a box of slices: the walk visits all of it as
/// cells of zero width, first in a boustrophedon (one slice on one axis per step, each cell
/// once), then straight back to the box's far corner, where it goes on.
///
/// Only boundaries between slices are steps (an axis at its edge slice stays there), so a
/// walk has at most `1 + Σ (M_a - 1)` cells of non-zero width, however long the ray, and at
/// most `Π M_a + Σ (M_a - 1)` cells in all (the boxes of different crossings share only
/// corners; the way back to a far corner revisits at most `Σ (M_a - 1)` cells).
///
/// [`CellWalk::new`] walks the ray's whole accepted range. [`CellWalk::within`] walks only
/// the part inside a box known to hold every object (and the domain), to skip the edge
/// cells a ray crosses after it left every object behind.
///
/// Boundary distances are computed afresh from the slice index at every step, so long walks
/// do not drift, and a subnormal direction component stays finite. The boundaries are
/// [`Grid::boundary`]: the exact `f32` places where [`Grid::slice_of`] changes value, so the
/// walk steps where the rule does.
#[derive(Clone, Debug)]
pub struct CellWalk<const D: usize> {
    cell: [u32; D],
    /// The last slice per axis.
    last: [u32; D],
    /// +1, -1 or 0 per axis.
    step: [i8; D],
    /// Distance of the next boundary between slices per axis (`∞` when there is none).
    t_next: [Real; D],
    origin: [Real; D],
    dir: [Real; D],
    grid: Grid<D>,
    t_enter: Real,
    t_end: Real,
    changed: usize,
    done: bool,
    slack: f32,
    /// The box of cells around a crossing where boundaries tie, while it is visited.
    tie: Tie<D>,
}

/// Where a [`CellWalk`] is in the box of cells of a crossing (see the type's docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Not in a box: the walk steps boundary by boundary.
    Off,
    /// Visiting every cell of the box.
    Sweep,
    /// Going back to the far corner.
    Return,
}

#[derive(Clone, Debug)]
struct Tie<const D: usize> {
    phase: Phase,
    /// The corner the walk came in by.
    from: [u32; D],
    /// The far corner, where the walk goes on.
    to: [u32; D],
    /// The sweep's current direction per axis (+1, -1; 0 where the box is one slice).
    sweep: [i8; D],
}

impl<const D: usize> CellWalk<D> {
    /// The walk of `ray`'s whole accepted range (see the type's documentation).
    pub fn new(grid: &Grid<D>, ray: &Ray<D>) -> Self {
        Self::over(
            grid,
            ray,
            Some((Real::from(ray.t_min()), Real::from(ray.t_max()))),
        )
    }

    /// The walk of the part of `ray`'s range inside the smallest box holding `bounds` and
    /// the domain, padded by a rounding allowance (a millionth of its extent per axis).
    /// Exact when `bounds` holds every object searched; empty when the ray misses it.
    pub fn within(grid: &Grid<D>, ray: &Ray<D>, bounds: &Aabb<D>) -> Self {
        let mut reach = grid.domain().union(bounds);
        for (lo, hi) in reach.lo.iter_mut().zip(reach.hi.iter_mut()) {
            let pad = 1e-6 * (*hi - *lo) + f32::MIN_POSITIVE;
            *lo -= pad;
            *hi += pad;
        }
        Self::over(grid, ray, ray.clip_real(&reach))
    }

    fn over(grid: &Grid<D>, ray: &Ray<D>, range: Option<(Real, Real)>) -> Self {
        let domain = grid.domain();
        let mut walk = CellWalk {
            cell: [0; D],
            last: grid.slices().map(|m| m.saturating_sub(1)),
            step: [0; D],
            t_next: [Real::INFINITY; D],
            origin: ray.origin().map(Real::from),
            dir: ray.direction().map(Real::from),
            grid: *grid,
            t_enter: 0.0,
            t_end: 0.0,
            changed: D,
            done: true,
            slack: 0.0,
            tie: Tie {
                phase: Phase::Off,
                from: [0; D],
                to: [0; D],
                sweep: [0; D],
            },
        };
        let Some((t0, t1)) = range else {
            return walk;
        };
        let mut extent_sum: Real = 0.0;
        let mut dir_max: Real = 0.0;
        for ((&hi, &lo), &d) in domain.hi.iter().zip(&domain.lo).zip(&walk.dir) {
            extent_sum += Real::from(hi) - Real::from(lo);
            dir_max = dir_max.max(d.abs());
        }
        // Rounding allowance for stopping a closest-hit search, in units of t: a small
        // fraction of the time the ray needs to cross the domain (sum of the extents over
        // the largest direction component bounds the diagonal over the length from above).
        walk.slack = to_f32(1e-5 * extent_sum / dir_max);
        walk.t_enter = t0;
        walk.t_end = t1;
        for axis in 0..D {
            let (Some(&d), Some(&o)) = (walk.dir.get(axis), walk.origin.get(axis)) else {
                continue;
            };
            let cell = start_slice(grid, axis, o, d, t0);
            let step: i8 = if d > 0.0 {
                1
            } else if d < 0.0 {
                -1
            } else {
                0
            };
            if let (Some(c), Some(s)) = (walk.cell.get_mut(axis), walk.step.get_mut(axis)) {
                *c = cell;
                *s = step;
            }
            let next = walk.boundary(axis, cell);
            if let Some(t) = walk.t_next.get_mut(axis) {
                *t = next;
            }
        }
        walk.done = false;
        walk
    }

    /// Distance of the boundary between slices a ray in slice `c` of `axis` crosses next,
    /// `∞` when it does not move on the axis or `c` is the edge slice it moves towards.
    #[inline(always)]
    fn boundary(&self, axis: usize, c: u32) -> Real {
        let (Some(&last), Some(&step)) = (self.last.get(axis), self.step.get(axis)) else {
            return Real::INFINITY;
        };
        let s = match step {
            1 if c < last => c + 1,
            -1 if c > 0 => c,
            _ => return Real::INFINITY,
        };
        let (Some(x), Some(&o), Some(&d)) = (
            self.grid.boundary(axis, s),
            self.origin.get(axis),
            self.dir.get(axis),
        ) else {
            return Real::INFINITY;
        };
        // Division, not a reciprocal: the same rounding as `Ray::clip_real`.
        (Real::from(x) - o) / d
    }

    /// A distance allowance for rounding: a closest-hit search that has a hit at `t` may
    /// stop before a cell entered after `t + slack()`.
    #[inline]
    pub fn slack(&self) -> f32 {
        self.slack
    }

    /// The axis the sweep of the tie box steps next: the lowest one that can still move in
    /// its direction (a reflected Gray code over the box's slices).
    fn sweep_axis(&self) -> Option<usize> {
        let t = &self.tie;
        (0..D).find(|&a| {
            let (Some(&c), Some(&f), Some(&to), Some(&s)) =
                (self.cell.get(a), t.from.get(a), t.to.get(a), t.sweep.get(a))
            else {
                return false;
            };
            match s {
                1 => c < f.max(to),
                -1 => c > f.min(to),
                _ => false,
            }
        })
    }

    /// One step inside the tie box: the sweep while it has cells left, then straight to
    /// the far corner. The axis stepped, `None` at the far corner.
    fn tie_step(&mut self) -> Option<usize> {
        if self.tie.phase == Phase::Sweep {
            if let Some(a) = self.sweep_axis() {
                let (Some(c), Some(&s)) = (self.cell.get_mut(a), self.tie.sweep.get(a)) else {
                    return None;
                };
                *c = if s > 0 {
                    c.saturating_add(1)
                } else {
                    c.saturating_sub(1)
                };
                // The lower axes turn round (boustrophedon).
                for s in self.tie.sweep.iter_mut().take(a) {
                    *s = s.wrapping_neg();
                }
                return Some(a);
            }
            self.tie.phase = Phase::Return;
        }
        let axes = self.cell.iter_mut().zip(&self.tie.to).enumerate();
        for (a, (c, &to)) in axes {
            if *c < to {
                *c = c.saturating_add(1);
                return Some(a);
            }
            if *c > to {
                *c = c.saturating_sub(1);
                return Some(a);
            }
        }
        None
    }
}

/// The first slice, in the walk's direction, whose range of distances holds `t0` on
/// `axis`, by the same boundary distances the walk steps on: the number of interior
/// boundaries already crossed before `t0` (binary search). Computing the point `o + t0·d`
/// instead loses everything for a far origin (at `|o| = 1e30` an `f64` cannot tell the
/// domain's slices apart), and the walk would start in the wrong slice.
fn start_slice<const D: usize>(grid: &Grid<D>, axis: usize, o: Real, d: Real, t0: Real) -> u32 {
    let Some(&m) = grid.slices().get(axis) else {
        return 0;
    };
    if d == 0.0 || t0 == 0.0 {
        // The point is the origin, an `f32`.
        return grid.slice_of(axis, to_f32(o));
    }
    let t_of = |s: u32| {
        grid.boundary(axis, s)
            .map_or(Real::INFINITY, |x| (Real::from(x) - o) / d)
    };
    // Boundaries 1..m-1. Moving up, boundary s is behind iff t(s) < t0; moving down, the
    // slices above boundary s come first, so it counts iff t(s) >= t0. Either holds for a
    // prefix of 1..m. A boundary at exactly t0 is then the walk's first crossing.
    let (mut below, mut above) = (1u32, m);
    while below < above {
        let mid = below + (above - below) / 2;
        let reached = if d > 0.0 {
            t0 > t_of(mid)
        } else {
            t0 <= t_of(mid)
        };
        if reached {
            below = mid + 1;
        } else {
            above = mid;
        }
    }
    below - 1
}

impl<const D: usize> Iterator for CellWalk<D> {
    type Item = RayCell<D>;

    #[inline]
    fn next(&mut self) -> Option<RayCell<D>> {
        if self.done {
            return None;
        }
        if self.tie.phase != Phase::Off {
            if let Some(axis) = self.tie_step() {
                self.changed = axis;
                let home = self.cell == self.tie.to
                    && (self.tie.phase == Phase::Return || self.sweep_axis().is_none());
                if !home {
                    let t = to_f32(self.t_enter);
                    return Some(RayCell {
                        cell: self.cell,
                        t_enter: t,
                        t_exit: t,
                        changed: axis,
                    });
                }
            }
            // At the far corner: it is the walk's current cell again.
            self.tie.phase = Phase::Off;
        }
        // The next crossing: the nearest boundary on any axis.
        let mut next = Real::INFINITY;
        for &t in &self.t_next {
            if t < next {
                next = t;
            }
        }
        // Plain comparisons: Real::min/max cost more.
        let mut t_exit = if next < self.t_end { next } else { self.t_end };
        if t_exit < self.t_enter {
            t_exit = self.t_enter;
        }
        let out = RayCell {
            cell: self.cell,
            t_enter: to_f32(self.t_enter),
            t_exit: to_f32(t_exit),
            changed: self.changed,
        };
        // No boundary left (`∞`, also when the range has no end), or past the end; NaN
        // cannot arise, and would end the walk too.
        if next == Real::INFINITY || next.partial_cmp(&self.t_end).is_none_or(|o| o.is_gt()) {
            self.done = true;
            return Some(out);
        }
        // Every axis whose next boundary is at `next` crosses it, and every further
        // boundary of that axis at the same distance (monotone rounding: none nearer).
        let from = self.cell;
        let mut to = self.cell;
        let mut moved = 0usize;
        let mut single = D;
        for axis in 0..D {
            let (Some(&t), Some(&step)) = (self.t_next.get(axis), self.step.get(axis)) else {
                continue;
            };
            if t != next {
                continue;
            }
            let Some(&start) = from.get(axis) else {
                continue;
            };
            let mut c = start;
            let after = loop {
                // A finite boundary means the axis can step that way.
                c = if step > 0 {
                    c.saturating_add(1)
                } else {
                    c.saturating_sub(1)
                };
                let b = self.boundary(axis, c);
                // Also ends at an edge slice (`∞`) and on NaN.
                if b.partial_cmp(&next).is_none_or(|o| o.is_gt()) {
                    break b;
                }
            };
            if let (Some(t), Some(to)) = (self.t_next.get_mut(axis), to.get_mut(axis)) {
                *t = after;
                *to = c;
            }
            moved += 1;
            single = if c.abs_diff(start) == 1 { axis } else { D };
        }
        self.t_enter = t_exit;
        if moved == 1 && single < D {
            // The common case: one axis, one slice.
            self.cell = to;
            self.changed = single;
        } else {
            // A box of cells holds the crossing: visit it all, from this corner.
            self.tie = Tie {
                phase: Phase::Sweep,
                from,
                to,
                sweep: core::array::from_fn(|a| match (from.get(a), to.get(a)) {
                    (Some(f), Some(t)) if t > f => 1,
                    (Some(f), Some(t)) if t < f => -1,
                    _ => 0,
                }),
            };
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Aabb;

    #[test]
    fn walk_2d_through_corners() {
        let grid = Grid::uniform(Aabb::new([0.0, 0.0], [4.0, 4.0]), 4).unwrap();
        let cells = |o: [f32; 2], d: [f32; 2]| {
            let r = Ray::new(o, d).unwrap();
            let mut out = [[0u32; 2]; 16];
            let mut wide = [false; 16];
            let mut n = 0;
            for c in CellWalk::new(&grid, &r) {
                out[n] = c.cell;
                wide[n] = c.t_exit > c.t_enter;
                n += 1;
            }
            (out, wide, n)
        };
        // The main diagonal up: at each corner all four cells holding the corner point, as
        // cells of zero width (sweep, then back to the far corner); the diagonal's own
        // cells have width.
        let (c, wide, n) = cells([-1.0, -1.0], [1.0, 1.0]);
        #[rustfmt::skip]
        assert_eq!(
            &c[..n],
            &[[0, 0],
              [1, 0], [1, 1], [0, 1], [1, 1],
              [2, 1], [2, 2], [1, 2], [2, 2],
              [3, 2], [3, 3], [2, 3], [3, 3]]
        );
        for (i, &w) in wide[..n].iter().enumerate() {
            assert_eq!(w, i % 4 == 0, "cell {i}: {:?}", c[i]);
        }
        // Down-right through corners: the same four cells around each corner point.
        let (c, _, n) = cells([0.0, 4.0], [1.0, -1.0]);
        #[rustfmt::skip]
        assert_eq!(
            &c[..n],
            &[[0, 3],
              [1, 3], [1, 2], [0, 2], [1, 2],
              [2, 2], [2, 1], [1, 1], [2, 1],
              [3, 1], [3, 0], [2, 0], [3, 0]]
        );
        // Axis-parallel along a grid line: the upper slice on the boundary.
        let (c, _, n) = cells([-2.0, 2.0], [1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 2], [1, 2], [2, 2], [3, 2]]);
        // Passing above the domain: the edge cells it clamps to. Pointing away: the one
        // clamped cell of its origin.
        let (c, _, n) = cells([-1.0, 5.0], [1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 3], [1, 3], [2, 3], [3, 3]]);
        let (c, _, n) = cells([-1.0, 1.0], [-1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 1]]);
        // Within the domain as the bounds, those rays walk nothing.
        let walk = |o: [f32; 2], d: [f32; 2]| {
            CellWalk::within(&grid, &Ray::new(o, d).unwrap(), grid.domain()).count()
        };
        assert_eq!(walk([-1.0, 5.0], [1.0, 0.0]), 0);
        assert_eq!(walk([-1.0, 1.0], [-1.0, 0.0]), 0);
        assert_eq!(walk([-1.0, -1.0], [1.0, 1.0]), 13);
        // Starting inside, going down.
        let (c, _, n) = cells([2.5, 2.5], [0.0, -1.0]);
        assert_eq!(&c[..n], &[[2, 2], [2, 1], [2, 0]]);
    }

    #[test]
    fn walk_distances_are_contiguous() {
        let grid = Grid::new(Aabb::new([0.0; 3], [1.0, 2.0, 3.0]), [5, 7, 3]).unwrap();
        let r = Ray::new([-0.5, 0.3, 0.1], [1.0, 0.37, 0.61]).unwrap();
        let mut prev: Option<RayCell<3>> = None;
        let mut n = 0;
        for c in CellWalk::new(&grid, &r) {
            assert!(c.t_enter <= c.t_exit);
            if let Some(p) = prev {
                assert_eq!(p.t_exit, c.t_enter);
                let diff: u32 = (0..3).map(|a| p.cell[a].abs_diff(c.cell[a])).sum();
                assert_eq!(diff, 1);
                assert_eq!(p.cell[c.changed].abs_diff(c.cell[c.changed]), 1);
            } else {
                assert_eq!(c.changed, 3);
            }
            // The midpoint of every cell's span lies in that cell by the boundary rule.
            let mid = r.at(0.5 * (c.t_enter + c.t_exit));
            for a in 0..3 {
                assert_eq!(grid.slice_of(a, mid[a]), c.cell[a]);
            }
            prev = Some(c);
            n += 1;
        }
        assert!(n > 5);
    }
}
