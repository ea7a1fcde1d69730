//! The cell walk: the grid cells a ray crosses, in order.

use super::Ray;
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
/// For every `t` of the walked range, the cell [`Grid::slice_of`] gives for the point at
/// `t` is visited: the boundary rule with its clamping. Outside the domain the point's
/// cell is the edge cell it clamps to, which is where an object sticking out of the domain
/// is registered, so a ray meets every object it hits in some visited cell whatever the
/// object's position. Only boundaries between slices are steps (an axis at its edge slice
/// stays there), so a walk has at most `1 + Σ (M_a - 1)` cells, however long the ray.
///
/// [`CellWalk::new`] walks the ray's whole accepted range. [`CellWalk::within`] walks only
/// the part inside a box known to hold every object (and the domain), to skip the edge
/// cells a ray crosses after it left every object behind.
///
/// Where the ray crosses several boundaries at once (an edge or a corner), the axes moving
/// up step before those moving down (the boundary belongs to the slice above it), so the
/// cell holding the crossing point itself is visited, as a cell of zero width.
///
/// Boundary distances are computed afresh in `f64` from the slice index at every step, so
/// long walks do not drift, and a subnormal direction component stays finite. The
/// boundaries themselves are [`Grid::boundary`]: the exact `f32` places where
/// [`Grid::slice_of`] changes value, so the walk steps where the rule does.
#[derive(Clone, Debug)]
pub struct CellWalk<const D: usize> {
    cell: [u32; D],
    /// The last slice per axis.
    last: [u32; D],
    /// +1, -1 or 0 per axis.
    step: [i8; D],
    /// Distance of the next boundary between slices per axis (`∞` when there is none).
    t_next: [f64; D],
    origin: [f64; D],
    inv_dir: [f64; D],
    grid: Grid<D>,
    t_enter: f64,
    t_end: f64,
    changed: usize,
    done: bool,
    slack: f32,
}

impl<const D: usize> CellWalk<D> {
    /// The walk of `ray`'s whole accepted range (see the type's documentation).
    pub fn new(grid: &Grid<D>, ray: &Ray<D>) -> Self {
        Self::over(
            grid,
            ray,
            Some((f64::from(ray.t_min()), f64::from(ray.t_max()))),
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
        Self::over(grid, ray, ray.clip_f64(&reach))
    }

    fn over(grid: &Grid<D>, ray: &Ray<D>, range: Option<(f64, f64)>) -> Self {
        let domain = grid.domain();
        let mut walk = CellWalk {
            cell: [0; D],
            last: grid.slices().map(|m| m.saturating_sub(1)),
            step: [0; D],
            t_next: [f64::INFINITY; D],
            origin: ray.origin().map(f64::from),
            inv_dir: [0.0; D],
            grid: *grid,
            t_enter: 0.0,
            t_end: 0.0,
            changed: D,
            done: true,
            slack: 0.0,
        };
        let Some((t0, t1)) = range else {
            return walk;
        };
        let dir = ray.direction();
        let mut extent_sum = 0.0f64;
        let mut dir_max = 0.0f64;
        for ((&hi, &lo), &d) in domain.hi.iter().zip(&domain.lo).zip(&dir) {
            extent_sum += f64::from(hi) - f64::from(lo);
            dir_max = dir_max.max(f64::from(d.abs()));
        }
        // Rounding allowance for stopping a closest-hit search, in units of t: a small
        // fraction of the time the ray needs to cross the domain (sum of the extents over
        // the largest direction component bounds the diagonal over the length from above).
        walk.slack = (1e-5 * extent_sum / dir_max) as f32;
        walk.t_enter = t0;
        walk.t_end = t1;
        for axis in 0..D {
            let (Some(&d), Some(&o)) = (dir.get(axis), walk.origin.get(axis)) else {
                continue;
            };
            let d = f64::from(d);
            let cell = start_slice(grid, axis, o, d, t0);
            let step: i8 = if d > 0.0 {
                1
            } else if d < 0.0 {
                -1
            } else {
                0
            };
            if let (Some(c), Some(s), Some(inv)) = (
                walk.cell.get_mut(axis),
                walk.step.get_mut(axis),
                walk.inv_dir.get_mut(axis),
            ) {
                *c = cell;
                *s = step;
                // In f64 the reciprocal of a subnormal f32 is finite.
                *inv = if step == 0 { 0.0 } else { 1.0 / d };
            }
            let next = walk.boundary(axis);
            if let Some(t) = walk.t_next.get_mut(axis) {
                *t = next;
            }
        }
        walk.done = false;
        walk
    }

    /// Distance of the next boundary between slices on `axis` from the current cell, `∞`
    /// when the ray does not move on it or has reached the edge slice it moves towards.
    #[inline(always)]
    fn boundary(&self, axis: usize) -> f64 {
        let (Some(&c), Some(&last), Some(&step)) = (
            self.cell.get(axis),
            self.last.get(axis),
            self.step.get(axis),
        ) else {
            return f64::INFINITY;
        };
        let s = match step {
            1 if c < last => c + 1,
            -1 if c > 0 => c,
            _ => return f64::INFINITY,
        };
        let (Some(x), Some(&o), Some(&inv)) = (
            self.grid.boundary(axis, s),
            self.origin.get(axis),
            self.inv_dir.get(axis),
        ) else {
            return f64::INFINITY;
        };
        (f64::from(x) - o) * inv
    }

    /// A distance allowance for rounding: a closest-hit search that has a hit at `t` may
    /// stop before a cell entered after `t + slack()`.
    #[inline]
    pub fn slack(&self) -> f32 {
        self.slack
    }
}

/// The slice of the point at `t0` on `axis`, by the same boundary distances the walk
/// steps on: the number of interior boundaries crossed by `t0` (binary search). Computing
/// the point `o + t0·d` instead loses everything for a far origin (at `|o| = 1e30` an
/// `f64` cannot tell the domain's slices apart), and the walk would start in the wrong
/// slice.
fn start_slice<const D: usize>(grid: &Grid<D>, axis: usize, o: f64, d: f64, t0: f64) -> u32 {
    let Some(&m) = grid.slices().get(axis) else {
        return 0;
    };
    if d == 0.0 || t0 == 0.0 {
        // The point is the origin, an `f32`.
        return grid.slice_of(axis, o as f32);
    }
    let t_of = |s: u32| {
        grid.boundary(axis, s)
            .map_or(f64::INFINITY, |x| (f64::from(x) - o) / d)
    };
    // Boundaries 1..m-1; moving up, the point is at or above boundary s iff t0 >= t(s);
    // moving down iff t0 <= t(s). Either holds for a prefix of 1..m.
    let (mut below, mut above) = (1u32, m);
    while below < above {
        let mid = below + (above - below) / 2;
        let reached = if d > 0.0 {
            t0 >= t_of(mid)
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
        // The axis that crosses first; on a tie, one moving up before one moving down
        // (the shared boundary point belongs to the slice above), else the lowest axis.
        let mut axis = 0;
        let mut next = f64::INFINITY;
        let mut up = false;
        for (a, (&t, &step)) in self.t_next.iter().zip(&self.step).enumerate() {
            if t < next || (t == next && step > 0 && !up) {
                (axis, next, up) = (a, t, step > 0);
            }
        }
        // Plain comparisons: f64::min/max cost more.
        let mut t_exit = if next < self.t_end { next } else { self.t_end };
        if t_exit < self.t_enter {
            t_exit = self.t_enter;
        }
        let out = RayCell {
            cell: self.cell,
            t_enter: self.t_enter as f32,
            t_exit: t_exit as f32,
            changed: self.changed,
        };
        // No boundary left (`∞`, also when the range has no end), or past the end; NaN
        // cannot arise, and would end the walk too.
        if next == f64::INFINITY || next.partial_cmp(&self.t_end).is_none_or(|o| o.is_gt()) {
            self.done = true;
            return Some(out);
        }
        // A finite boundary means the axis can step that way.
        let (Some(c), Some(&step)) = (self.cell.get_mut(axis), self.step.get(axis)) else {
            self.done = true;
            return Some(out);
        };
        *c = if step > 0 {
            c.saturating_add(1)
        } else {
            c.saturating_sub(1)
        };
        self.t_enter = t_exit;
        let b = self.boundary(axis);
        if let Some(t) = self.t_next.get_mut(axis) {
            *t = if b > t_exit { b } else { t_exit };
        }
        self.changed = axis;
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
            let mut n = 0;
            for c in CellWalk::new(&grid, &r) {
                out[n] = c.cell;
                n += 1;
            }
            (out, n)
        };
        // The main diagonal up: each corner's upper cell comes right after the previous.
        let (c, n) = cells([-1.0, -1.0], [1.0, 1.0]);
        assert_eq!(
            &c[..n],
            &[[0, 0], [1, 0], [1, 1], [2, 1], [2, 2], [3, 2], [3, 3]]
        );
        // Down-right through corners: the cell above each corner point is visited.
        let (c, n) = cells([0.0, 4.0], [1.0, -1.0]);
        assert_eq!(
            &c[..n],
            &[[0, 3], [1, 3], [1, 2], [2, 2], [2, 1], [3, 1], [3, 0]]
        );
        // Axis-parallel along a grid line: the upper slice on the boundary.
        let (c, n) = cells([-2.0, 2.0], [1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 2], [1, 2], [2, 2], [3, 2]]);
        // Passing above the domain: the edge cells it clamps to. Pointing away: the one
        // clamped cell of its origin.
        let (c, n) = cells([-1.0, 5.0], [1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 3], [1, 3], [2, 3], [3, 3]]);
        let (c, n) = cells([-1.0, 1.0], [-1.0, 0.0]);
        assert_eq!(&c[..n], &[[0, 1]]);
        // Within the domain as the bounds, those rays walk nothing.
        let walk = |o: [f32; 2], d: [f32; 2]| {
            CellWalk::within(&grid, &Ray::new(o, d).unwrap(), grid.domain()).count()
        };
        assert_eq!(walk([-1.0, 5.0], [1.0, 0.0]), 0);
        assert_eq!(walk([-1.0, 1.0], [-1.0, 0.0]), 0);
        assert_eq!(walk([-1.0, -1.0], [1.0, 1.0]), 7);
        // Starting inside, going down.
        let (c, n) = cells([2.5, 2.5], [0.0, -1.0]);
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
