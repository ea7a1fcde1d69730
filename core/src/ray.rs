//! Rays in `D` dimensions, the walk of the grid cells a ray crosses, and the exact tests
//! (ray-box, ray-triangle, ray-sphere) a search calls on its candidates.
//!
//! A [`Ray`] is an origin, a direction (any non-zero length; `t` is measured in units of
//! it) and a range `[t_min, t_max]` of accepted distances. Bad input is a [`RayError`].
//!
//! [`CellWalk`] is the Amanatides–Woo walk: the ray is first clipped to the grid's domain,
//! then visits the cells in order of distance, one axis changing per step, each with the
//! distances where the ray enters and leaves it. Cells follow the grid's boundary rule: for
//! every `t` of the clipped range, the cell [`Grid::slice_of`] gives for the point at `t` is
//! visited. Where the ray crosses several boundaries at once (an edge or a corner), the
//! axes moving up step before those moving down, so the cell holding the crossing point
//! itself is visited too (the boundary belongs to the slice above it).
//!
//! The exact tests return the nearest `t` in the ray's range at which the ray meets the
//! object, or `None`. [`RayTest`] is the trait the search helpers use; callers with other
//! primitives pass any closure `FnMut(ObjectId, &Ray<D>) -> Option<f32>` instead.
//!
//! ```
//! use slicemask::ray::{Ray, WatertightRay};
//!
//! let ray = Ray::new([0.0, 0.0, -1.0], [0.0, 0.0, 1.0])?;
//! let tri = WatertightRay::new(&ray);
//! let t = tri.hit([-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]);
//! assert_eq!(t, Some(1.0));
//! # Ok::<(), slicemask::ray::RayError>(())
//! ```

use core::fmt;

use crate::index::ObjectId;
use crate::{Aabb, Grid};

/// What is wrong with a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayError {
    /// An origin coordinate is NaN or infinite.
    NonFiniteOrigin {
        /// The axis of the bad coordinate.
        axis: usize,
    },
    /// A direction component is NaN or infinite.
    NonFiniteDirection {
        /// The axis of the bad component.
        axis: usize,
    },
    /// Every direction component is zero.
    ZeroDirection,
    /// The distance range is NaN, negative at its start, or empty (`t_min > t_max`).
    BadRange,
}

impl fmt::Display for RayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RayError::NonFiniteOrigin { axis } => {
                write!(f, "ray origin on axis {axis} is NaN or infinite")
            }
            RayError::NonFiniteDirection { axis } => {
                write!(f, "ray direction on axis {axis} is NaN or infinite")
            }
            RayError::ZeroDirection => write!(f, "ray direction is zero"),
            RayError::BadRange => write!(
                f,
                "ray range must have 0 <= t_min <= t_max (t_max may be infinite), no NaN"
            ),
        }
    }
}

impl core::error::Error for RayError {}

/// A half-line `origin + t·direction` for `t` in `[t_min, t_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray<const D: usize> {
    origin: [f32; D],
    dir: [f32; D],
    inv_dir: [f32; D],
    t_min: f32,
    t_max: f32,
}

impl<const D: usize> Ray<D> {
    /// A ray for `t` in `[0, ∞)`. The origin must be finite; the direction finite and not
    /// zero (it need not be unit length: `t` counts multiples of it).
    pub fn new(origin: [f32; D], direction: [f32; D]) -> Result<Self, RayError> {
        for axis in 0..D {
            if !origin[axis].is_finite() {
                return Err(RayError::NonFiniteOrigin { axis });
            }
        }
        for axis in 0..D {
            if !direction[axis].is_finite() {
                return Err(RayError::NonFiniteDirection { axis });
            }
        }
        if direction.iter().all(|&d| d == 0.0) {
            return Err(RayError::ZeroDirection);
        }
        Ok(Self {
            origin,
            dir: direction,
            inv_dir: direction.map(|d| 1.0 / d),
            t_min: 0.0,
            t_max: f32::INFINITY,
        })
    }

    /// The same ray accepting only `t` in `[t_min, t_max]` (e.g. a shadow ray stopping
    /// short of its light). `0 <= t_min <= t_max`; `t_max` may be infinite.
    pub fn with_range(mut self, t_min: f32, t_max: f32) -> Result<Self, RayError> {
        if !(t_min >= 0.0 && t_min.is_finite() && t_max >= t_min) {
            return Err(RayError::BadRange);
        }
        self.t_min = t_min;
        self.t_max = t_max;
        Ok(self)
    }

    /// The origin.
    #[inline]
    pub fn origin(&self) -> [f32; D] {
        self.origin
    }

    /// The direction, as given.
    #[inline]
    pub fn direction(&self) -> [f32; D] {
        self.dir
    }

    /// `1 / direction` per axis (`±∞` where the direction is zero).
    #[inline]
    pub fn inv_direction(&self) -> [f32; D] {
        self.inv_dir
    }

    /// Start of the accepted range.
    #[inline]
    pub fn t_min(&self) -> f32 {
        self.t_min
    }

    /// End of the accepted range.
    #[inline]
    pub fn t_max(&self) -> f32 {
        self.t_max
    }

    /// Whether `t` lies in the accepted range (false for NaN).
    #[inline]
    pub fn accepts(&self, t: f32) -> bool {
        t >= self.t_min && t <= self.t_max
    }

    /// The point at distance `t`.
    #[inline]
    pub fn at(&self, t: f32) -> [f32; D] {
        core::array::from_fn(|a| self.origin[a] + t * self.dir[a])
    }

    /// The part `[t0, t1]` of the accepted range inside the closed box `b`, or `None`.
    /// The slab test: an axis with zero direction constrains nothing when the origin lies
    /// within the box's extent on it, and misses otherwise.
    #[inline]
    pub fn clip(&self, b: &Aabb<D>) -> Option<(f32, f32)> {
        let (mut t0, mut t1) = (self.t_min, self.t_max);
        for a in 0..D {
            let o = self.origin[a];
            if self.dir[a] == 0.0 {
                if o < b.lo[a] || o > b.hi[a] {
                    return None;
                }
                continue;
            }
            let inv = self.inv_dir[a];
            let (mut near, mut far) = ((b.lo[a] - o) * inv, (b.hi[a] - o) * inv);
            if near > far {
                core::mem::swap(&mut near, &mut far);
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }
}

/// A hit: the object and the distance along the ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The object.
    pub id: ObjectId,
    /// The distance, in units of the ray's direction.
    pub t: f32,
}

impl Hit {
    /// The tie rule of every closest-hit search: lower `t` wins, then the lower id.
    #[inline]
    pub fn is_closer_than(&self, other: &Hit) -> bool {
        self.t < other.t || (self.t == other.t && self.id < other.id)
    }

    /// The closer of `best` and `self` by [`Hit::is_closer_than`].
    #[inline]
    pub fn keep_closer(self, best: &mut Option<Hit>) {
        if best.as_ref().is_none_or(|b| self.is_closer_than(b)) {
            *best = Some(self);
        }
    }
}

/// Work a search did, summed over the queries made with one scratch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Queries (rays) run.
    pub rays: u64,
    /// Grid cells visited.
    pub cells: u64,
    /// Exact tests called (each object at most once per ray).
    pub candidates: u64,
}

impl RayStats {
    /// The sum of two counts.
    pub fn merged(self, other: RayStats) -> RayStats {
        RayStats {
            rays: self.rays + other.rays,
            cells: self.cells + other.cells,
            candidates: self.candidates + other.candidates,
        }
    }
}

// -----------------------------------------------------------------------------------------
// The cell walk.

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

// -----------------------------------------------------------------------------------------
// Exact tests.

/// An object a ray can be tested against exactly.
pub trait RayTest<const D: usize> {
    /// The nearest `t` in the ray's range at which the ray meets the object.
    fn ray_hit(&self, ray: &Ray<D>) -> Option<f32>;
}

impl<const D: usize> RayTest<D> for Aabb<D> {
    /// The ray-box slab test; `t` of the entry point (the range start if it begins inside).
    #[inline]
    fn ray_hit(&self, ray: &Ray<D>) -> Option<f32> {
        ray.clip(self).map(|(t0, _)| t0)
    }
}

/// A sphere (a circle in 2D) of `radius` around `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere<const D: usize> {
    /// Centre.
    pub center: [f32; D],
    /// Radius.
    pub radius: f32,
}

impl<const D: usize> RayTest<D> for Sphere<D> {
    #[inline]
    fn ray_hit(&self, ray: &Ray<D>) -> Option<f32> {
        ray_sphere(ray, self.center, self.radius)
    }
}

/// A triangle in 3D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The corners.
    pub corners: [[f32; 3]; 3],
}

impl RayTest<3> for Triangle {
    /// The watertight test (see [`WatertightRay`]); callers testing many triangles against
    /// one ray should build the [`WatertightRay`] once.
    #[inline]
    fn ray_hit(&self, ray: &Ray<3>) -> Option<f32> {
        let [a, b, c] = self.corners;
        WatertightRay::new(ray).hit(a, b, c)
    }
}

/// The exact test over a slice of objects, as a search's closure: object `id` is
/// `objects[id]`; ids past the slice never hit.
pub fn test_slice<const D: usize, T: RayTest<D>>(
    objects: &[T],
) -> impl FnMut(ObjectId, &Ray<D>) -> Option<f32> + '_ {
    move |id, ray| objects.get(id as usize).and_then(|o| o.ray_hit(ray))
}

/// Ray-sphere: the nearest `t` in range where `|origin + t·dir - center| = radius`.
///
/// Computed in `f64` from the closest approach of the ray to the centre, which keeps the
/// discriminant accurate for far-away and tiny spheres alike.
pub fn ray_sphere<const D: usize>(ray: &Ray<D>, center: [f32; D], radius: f32) -> Option<f32> {
    let mut dd = 0.0f64;
    let mut ld = 0.0f64;
    for a in 0..D {
        let d = f64::from(ray.dir[a]);
        dd += d * d;
        ld += (f64::from(center[a]) - f64::from(ray.origin[a])) * d;
    }
    let tc = ld / dd;
    let mut dist2 = 0.0f64;
    for a in 0..D {
        let l = f64::from(center[a]) - f64::from(ray.origin[a]);
        let v = l - tc * f64::from(ray.dir[a]);
        dist2 += v * v;
    }
    let r = f64::from(radius);
    let h2 = r * r - dist2;
    if h2 < 0.0 || !h2.is_finite() {
        return None;
    }
    let h = sqrt(h2 / dd);
    [tc - h, tc + h]
        .into_iter()
        .map(|t| t as f32)
        .find(|&t| ray.accepts(t))
}

/// Ray-triangle by Möller–Trumbore (1997): `t` if the ray meets triangle `abc` in range.
/// Fast, but a ray through a shared edge may slip between the two triangles; see
/// [`WatertightRay`] for the test without gaps.
pub fn moller_trumbore(ray: &Ray<3>, a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Option<f32> {
    let e1 = sub(b, a);
    let e2 = sub(c, a);
    let p = cross(ray.dir, e2);
    let det = dot(e1, p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(ray.origin, a);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(ray.dir, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) * inv;
    ray.accepts(t).then_some(t)
}

/// A ray prepared for the watertight ray-triangle test of Woop, Benthin and Wald (JCGT
/// 2013): the ray is sheared so it runs along +z, and each triangle is tested by the signs
/// of three 2D edge functions, recomputed in `f64` when one is exactly zero. A ray through
/// an edge or vertex shared by two triangles hits at least one of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WatertightRay {
    origin: [f32; 3],
    /// Axis permutation: `kz` is the largest direction component.
    k: [usize; 3],
    shear: [f32; 3],
    t_min: f32,
    t_max: f32,
}

impl WatertightRay {
    /// Prepares `ray` (a few operations; do it once per ray).
    pub fn new(ray: &Ray<3>) -> Self {
        let d = ray.dir;
        let mut kz = 0;
        for a in 1..3 {
            if d[a].abs() > d[kz].abs() {
                kz = a;
            }
        }
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            core::mem::swap(&mut kx, &mut ky);
        }
        Self {
            origin: ray.origin,
            k: [kx, ky, kz],
            shear: [d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]],
            t_min: ray.t_min,
            t_max: ray.t_max,
        }
    }

    /// `t` if the ray meets triangle `abc` within its range.
    #[inline]
    pub fn hit(&self, a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Option<f32> {
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.shear;
        let o = self.origin;
        let rel = |p: [f32; 3]| [p[kx] - o[kx], p[ky] - o[ky], p[kz] - o[kz]];
        let (a, b, c) = (rel(a), rel(b), rel(c));
        let (ax, ay) = (a[0] - sx * a[2], a[1] - sy * a[2]);
        let (bx, by) = (b[0] - sx * b[2], b[1] - sy * b[2]);
        let (cx, cy) = (c[0] - sx * c[2], c[1] - sy * c[2]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let f = f64::from;
            u = (f(cx) * f(by) - f(cy) * f(bx)) as f32;
            v = (f(ax) * f(cy) - f(ay) * f(cx)) as f32;
            w = (f(bx) * f(ay) - f(by) * f(ax)) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let big_t = u * (sz * a[2]) + v * (sz * b[2]) + w * (sz * c[2]);
        let t = big_t / det;
        (t >= self.t_min && t <= self.t_max).then_some(t)
    }
}

#[inline(always)]
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Square root without `std` (core has none): Newton's method from a bit-level guess,
/// accurate to the last bits of an `f64` for the finite, non-negative inputs used here.
fn sqrt(x: f64) -> f64 {
    if x <= 0.0 || !x.is_finite() {
        return if x == 0.0 { 0.0 } else { x.max(0.0) };
    }
    let mut y = f64::from_bits((x.to_bits() >> 1) + (1023u64 << 51));
    for _ in 0..6 {
        y = 0.5 * (y + x / y);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_is_accurate() {
        for x in [1e-30, 1e-7, 0.25, 1.0, 2.0, 3.0, 1e7, 1e30, 123456.789] {
            let want = 1.0f64;
            let got = sqrt(x);
            assert!((got * got / x - want).abs() < 1e-14, "{x}: {got}");
        }
        assert_eq!(sqrt(0.0), 0.0);
        assert_eq!(sqrt(-1.0), 0.0);
    }

    #[test]
    fn bad_rays_are_errors() {
        assert_eq!(
            Ray::new([f32::NAN, 0.0], [1.0, 0.0]),
            Err(RayError::NonFiniteOrigin { axis: 0 })
        );
        assert_eq!(
            Ray::new([0.0, f32::INFINITY], [1.0, 0.0]),
            Err(RayError::NonFiniteOrigin { axis: 1 })
        );
        assert_eq!(
            Ray::new([0.0, 0.0], [1.0, f32::NAN]),
            Err(RayError::NonFiniteDirection { axis: 1 })
        );
        assert_eq!(
            Ray::new([0.0, 0.0], [0.0, -0.0]),
            Err(RayError::ZeroDirection)
        );
        let r = Ray::new([0.0; 3], [1.0, 0.0, 0.0]).unwrap();
        assert_eq!(r.with_range(-1.0, 2.0), Err(RayError::BadRange));
        assert_eq!(r.with_range(3.0, 2.0), Err(RayError::BadRange));
        assert_eq!(r.with_range(f32::NAN, 2.0), Err(RayError::BadRange));
        assert_eq!(r.with_range(0.0, f32::NAN), Err(RayError::BadRange));
        assert!(r.with_range(1.0, f32::INFINITY).is_ok());
    }

    #[test]
    fn slab_test() {
        let b = Aabb::new([1.0, 1.0], [2.0, 2.0]);
        let r = Ray::new([0.0, 1.5], [1.0, 0.0]).unwrap();
        assert_eq!(r.clip(&b), Some((1.0, 2.0)));
        assert_eq!(b.ray_hit(&r), Some(1.0));
        // along a face: closed box, still a hit
        let r = Ray::new([0.0, 2.0], [1.0, 0.0]).unwrap();
        assert_eq!(r.clip(&b), Some((1.0, 2.0)));
        // zero component outside: miss; starting inside: t_min
        let r = Ray::new([0.0, 2.5], [1.0, 0.0]).unwrap();
        assert_eq!(r.clip(&b), None);
        let r = Ray::new([1.5, 1.5], [-1.0, 0.5]).unwrap();
        assert_eq!(b.ray_hit(&r), Some(0.0));
        // behind the origin
        let r = Ray::new([3.0, 1.5], [1.0, 0.0]).unwrap();
        assert_eq!(r.clip(&b), None);
    }

    #[test]
    fn sphere_test() {
        let s = Sphere {
            center: [0.0, 0.0, 5.0],
            radius: 1.0,
        };
        let r = Ray::new([0.0; 3], [0.0, 0.0, 2.0]).unwrap();
        assert_eq!(s.ray_hit(&r), Some(2.0));
        // from inside: the far root
        let r = Ray::new([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(s.ray_hit(&r), Some(1.0));
        let r = Ray::new([0.0, 1.5, 0.0], [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(s.ray_hit(&r), None);
        let r = Ray::new([0.0; 3], [0.0, 0.0, 1.0])
            .unwrap()
            .with_range(0.0, 3.5)
            .unwrap();
        assert_eq!(s.ray_hit(&r), None);
    }

    #[test]
    fn triangle_tests_agree() {
        let (a, b, c) = ([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]);
        for (o, d, want) in [
            ([0.2, 0.2, 0.0], [0.0, 0.0, 1.0], Some(1.0)),
            ([0.2, 0.2, 2.0], [0.0, 0.0, -1.0], Some(1.0)),
            ([0.8, 0.8, 0.0], [0.0, 0.0, 1.0], None),
            ([0.2, 0.2, 0.0], [1.0, 0.0, 0.0], None),
            ([0.2, 0.2, 2.0], [0.0, 0.0, 1.0], None),
        ] {
            let r = Ray::new(o, d).unwrap();
            assert_eq!(moller_trumbore(&r, a, b, c), want, "{o:?} {d:?}");
            assert_eq!(WatertightRay::new(&r).hit(a, b, c), want, "{o:?} {d:?}");
        }
    }

    #[test]
    fn watertight_on_shared_edge() {
        // Two triangles sharing the diagonal of the unit square; rays exactly on it hit one.
        let (p, q, r, s) = (
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        for i in 0..=20 {
            let x = i as f32 / 20.0;
            let ray = Ray::new([x, x, 1.0], [0.0, 0.0, -1.0]).unwrap();
            let w = WatertightRay::new(&ray);
            assert!(w.hit(p, q, r).is_some() || w.hit(p, r, s).is_some(), "{x}");
        }
    }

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
