//! Rays in `D` dimensions, the walk of the grid cells a ray crosses, and the exact tests
//! (ray-box, ray-triangle, ray-sphere) a search calls on its candidates.
//!
//! A [`Ray`] is an origin, a direction (any non-zero length; `t` is measured in units of
//! it) and a range `[t_min, t_max]` of accepted distances. Bad input is a [`RayError`].
//!
//! [`CellWalk`] is the Amanatides–Woo walk: it visits the cells in order of distance, one
//! axis changing per step, each with the distances where the ray enters and leaves it.
//! Cells follow the grid's boundary rule, clamping included: for every `t` of the ray's
//! range, the cell [`Grid::slice_of`](crate::Grid::slice_of) gives for the point at `t` is
//! visited, so outside the domain the walk runs along the edge cells, where objects that
//! stick out are (see [`CellWalk`]).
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
use crate::Aabb;

/// The arithmetic of the slab test ([`Ray::clip`]), the cell walk and the sphere test:
/// `f64` with the `f64` feature (a default feature), `f32` without it, so that firmware on
/// a single-precision FPU links no soft-float `f64` for rays. The walk and the slab test
/// compute distances by the same formula in the same type either way, so the walk finds
/// every box the slab test hits; `f64` keeps more of the guarantees documented for far
/// origins, subnormal directions and the sphere's discriminant (see the crate README).
#[cfg(feature = "f64")]
pub(crate) type Real = f64;
/// See the `f64` feature's definition.
#[cfg(not(feature = "f64"))]
pub(crate) type Real = f32;

/// A [`Real`] distance as the `f32` the public API hands out.
#[inline(always)]
#[allow(clippy::unnecessary_cast)] // `f32` to `f32` without the `f64` feature
pub(crate) fn to_f32(x: Real) -> f32 {
    x as f32
}

mod masks;
mod primitives;
mod walk;

pub use masks::{RayMasks, RayScratch};
pub use primitives::{
    cross, dot, moller_trumbore, ray_sphere, sub, test_slice, RayTest, Sphere, Triangle,
    WatertightRay,
};
pub use walk::{CellWalk, RayCell};

/// What is wrong with a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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
    t_min: f32,
    t_max: f32,
}

impl<const D: usize> Ray<D> {
    /// A ray for `t` in `[0, ∞)`. The origin must be finite; the direction finite and not
    /// zero (it need not be unit length: `t` counts multiples of it).
    pub fn new(origin: [f32; D], direction: [f32; D]) -> Result<Self, RayError> {
        if let Some(axis) = origin.iter().position(|x| !x.is_finite()) {
            return Err(RayError::NonFiniteOrigin { axis });
        }
        if let Some(axis) = direction.iter().position(|x| !x.is_finite()) {
            return Err(RayError::NonFiniteDirection { axis });
        }
        if direction.iter().all(|&d| d == 0.0) {
            return Err(RayError::ZeroDirection);
        }
        Ok(Self {
            origin,
            dir: direction,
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

    /// Whether `t` lies in the accepted range: finite (a distance that overflowed `f32` to
    /// infinity is no hit, even when `t_max` is infinite) and within `t_min..=t_max`.
    #[inline]
    pub fn accepts(&self, t: f32) -> bool {
        t.is_finite() && t >= self.t_min && t <= self.t_max
    }

    /// The point at distance `t`.
    #[inline]
    pub fn at(&self, t: f32) -> [f32; D] {
        let mut p = self.origin;
        for (p, &d) in p.iter_mut().zip(&self.dir) {
            *p += t * d;
        }
        p
    }

    /// The part `[t0, t1]` of the accepted range inside the closed box `b`, or `None`.
    /// The slab test: an axis with zero direction constrains nothing when the origin lies
    /// within the box's extent on it, and misses otherwise. Computed in `f64` by division
    /// (no rounded reciprocal), so a ray that touches the box along an edge or at a corner
    /// keeps its zero-width interval, and subnormal directions stay finite (without the
    /// `f64` feature the test runs in `f32`: a distance past `f32::MAX` is then infinite).
    #[inline]
    pub fn clip(&self, b: &Aabb<D>) -> Option<(f32, f32)> {
        self.clip_real(b).map(|(t0, t1)| (to_f32(t0), to_f32(t1)))
    }

    /// [`Ray::clip`] in [`Real`].
    pub(crate) fn clip_real(&self, b: &Aabb<D>) -> Option<(Real, Real)> {
        let (mut t0, mut t1) = (Real::from(self.t_min), Real::from(self.t_max));
        let boxes = b.lo.iter().zip(&b.hi);
        for ((&o, &d), (&lo, &hi)) in self.origin.iter().zip(&self.dir).zip(boxes) {
            let (o, d, lo, hi) = (Real::from(o), Real::from(d), Real::from(lo), Real::from(hi));
            if d == 0.0 {
                // NaN bounds miss too.
                if !(lo..=hi).contains(&o) {
                    return None;
                }
                continue;
            }
            let (mut near, mut far) = ((lo - o) / d, (hi - o) / d);
            if near > far {
                core::mem::swap(&mut near, &mut far);
            }
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
            // Also false for NaN (a NaN box): a miss.
            if t0.partial_cmp(&t1).is_none_or(|o| o.is_gt()) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
