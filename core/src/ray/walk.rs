//! The cell walk: the grid cells a ray crosses, in order.

use super::Ray;
use crate::Grid;

/// One cell of a [`CellWalk`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayCell<const D: usize> {
    /// The cell.
    pub cell: [u32; D],
    /// Distance where the ray enters it (the clipped start for the first cell).
    pub t_enter: f32,
    /// Distance where the ray leaves it (the clipped end for the last cell).
    pub t_exit: f32,
    /// The axis whose slice changed from the previous cell; `D` for the first cell.
    pub changed: usize,
}

/// The cells a ray crosses, in order (Amanatides–Woo), with their entry and exit distances.
///
/// Boundary distances are computed afresh in `f64` from the slice index at every step, so
/// long walks do not drift.
#[derive(Clone, Debug)]
pub struct CellWalk<const D: usize> {
    cell: [u32; D],
    slices: [u32; D],
    /// +1, -1 or 0 per axis.
    step: [i8; D],
    /// Distance of the next boundary per axis (`∞` on an axis the ray does not move on).
    t_next: [f64; D],
    origin: [f64; D],
    inv_dir: [f64; D],
    lo: [f64; D],
    width: [f64; D],
    t_enter: f64,
    t_end: f64,
    changed: usize,
    done: bool,
    slack: f32,
}

impl<const D: usize> CellWalk<D> {
    /// The walk of `ray`'s accepted range, clipped to the grid's domain. Empty when the ray
    /// misses the domain.
    pub fn new(grid: &Grid<D>, ray: &Ray<D>) -> Self {
        let domain = grid.domain();
        let slices = grid.slices();
        let mut walk = CellWalk {
            cell: [0; D],
            slices,
            step: [0; D],
            t_next: [f64::INFINITY; D],
            origin: ray.origin.map(f64::from),
            inv_dir: [0.0; D],
            lo: domain.lo.map(f64::from),
            width: [0.0; D],
            t_enter: 0.0,
            t_end: 0.0,
            changed: D,
            done: true,
            slack: 0.0,
        };
        let Some((t0, t1)) = ray.clip(domain) else {
            return walk;
        };
        let mut extent_sum = 0.0f64;
        let mut dir_max = 0.0f64;
        for a in 0..D {
            let extent = f64::from(domain.hi[a]) - walk.lo[a];
            walk.width[a] = extent / f64::from(slices[a]);
            extent_sum += extent;
            dir_max = dir_max.max(f64::from(ray.dir[a].abs()));
        }
        // Rounding allowance for stopping a closest-hit search, in units of t: a small
        // fraction of the time the ray needs to cross the domain (sum of the extents over
        // the largest direction component bounds the diagonal over the length from above).
        walk.slack = (1e-5 * extent_sum / dir_max) as f32;
        walk.t_enter = f64::from(t0);
        walk.t_end = f64::from(t1);
        for a in 0..D {
            let d = f64::from(ray.dir[a]);
            let x = walk.origin[a] + walk.t_enter * d;
            walk.cell[a] = grid.slice_of(a, x as f32);
            if ray.dir[a] > 0.0 {
                walk.step[a] = 1;
            } else if ray.dir[a] < 0.0 {
                walk.step[a] = -1;
            }
            if walk.step[a] != 0 {
                walk.inv_dir[a] = 1.0 / d;
                walk.t_next[a] = walk.boundary(a);
            }
        }
        walk.done = false;
        walk
    }

    /// Distance of the next boundary on `axis` from the current cell (axis moving).
    #[inline(always)]
    fn boundary(&self, axis: usize) -> f64 {
        let s = self.cell[axis] + u32::from(self.step[axis] > 0);
        let x = self.lo[axis] + self.width[axis] * f64::from(s);
        (x - self.origin[axis]) * self.inv_dir[axis]
    }

    /// A distance allowance for rounding: a closest-hit search that has a hit at `t` may
    /// stop before a cell entered after `t + slack()`.
    #[inline]
    pub fn slack(&self) -> f32 {
        self.slack
    }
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
        for a in 1..D {
            let (ta, tb) = (self.t_next[a], self.t_next[axis]);
            if ta < tb || (ta == tb && self.step[a] > 0 && self.step[axis] < 0) {
                axis = a;
            }
        }
        // Plain comparisons: no NaN can arise here, and f64::min/max cost more.
        let next = self.t_next[axis];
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
        if self.t_next[axis] > self.t_end {
            self.done = true;
            return Some(out);
        }
        let c = self.cell[axis];
        if self.step[axis] > 0 {
            if c + 1 >= self.slices[axis] {
                self.done = true;
                return Some(out);
            }
            self.cell[axis] = c + 1;
        } else {
            if c == 0 {
                self.done = true;
                return Some(out);
            }
            self.cell[axis] = c - 1;
        }
        self.t_enter = t_exit;
        let b = self.boundary(axis);
        self.t_next[axis] = if b > t_exit { b } else { t_exit };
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
        // Missing the domain, and pointing away.
        assert_eq!(cells([-1.0, 5.0], [1.0, 0.0]).1, 0);
        assert_eq!(cells([-1.0, 1.0], [-1.0, 0.0]).1, 0);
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
