//! Conversions between slicemask's boxes and rays and the `mint` interchange types, so
//! math libraries that speak `mint` (glam, nalgebra, cgmath, ...) hand their vectors over
//! without copying coordinates by hand. Boxes convert both ways; a ray converts from
//! `mint` through `TryFrom`, because an origin or direction can be invalid.

use mint::{Point2, Point3, Vector2, Vector3};

use crate::ray::{Ray, RayError};
use crate::Aabb;

impl From<(Point3<f32>, Point3<f32>)> for Aabb<3> {
    /// `(lower corner, upper corner)`; like [`Aabb::new`], checked when inserted or queried.
    fn from((lo, hi): (Point3<f32>, Point3<f32>)) -> Self {
        Aabb::new(lo.into(), hi.into())
    }
}

impl From<Aabb<3>> for (Point3<f32>, Point3<f32>) {
    /// `(lower corner, upper corner)`.
    fn from(b: Aabb<3>) -> Self {
        (b.lo.into(), b.hi.into())
    }
}

impl From<(Point2<f32>, Point2<f32>)> for Aabb<2> {
    /// `(lower corner, upper corner)`; like [`Aabb::new`], checked when inserted or queried.
    fn from((lo, hi): (Point2<f32>, Point2<f32>)) -> Self {
        Aabb::new(lo.into(), hi.into())
    }
}

impl From<Aabb<2>> for (Point2<f32>, Point2<f32>) {
    /// `(lower corner, upper corner)`.
    fn from(b: Aabb<2>) -> Self {
        (b.lo.into(), b.hi.into())
    }
}

impl TryFrom<(Point3<f32>, Vector3<f32>)> for Ray<3> {
    type Error = RayError;

    /// `(origin, direction)` through [`Ray::new`], with its checks.
    fn try_from((origin, direction): (Point3<f32>, Vector3<f32>)) -> Result<Self, RayError> {
        Ray::new(origin.into(), direction.into())
    }
}

impl TryFrom<(Point2<f32>, Vector2<f32>)> for Ray<2> {
    type Error = RayError;

    /// `(origin, direction)` through [`Ray::new`], with its checks.
    fn try_from((origin, direction): (Point2<f32>, Vector2<f32>)) -> Result<Self, RayError> {
        Ray::new(origin.into(), direction.into())
    }
}
