//! The core's optional features, enabled by this crate: `mint` conversions of boxes and rays.

use mint::{Point2, Point3, Vector2, Vector3};
use slicemask::ray::{Ray, RayError};
use slicemask::Aabb;

#[test]
fn mint_boxes_convert_both_ways() {
    let lo = Point3 {
        x: 0.1,
        y: 0.2,
        z: 0.3,
    };
    let hi = Point3 {
        x: 0.4,
        y: 0.5,
        z: 0.6,
    };
    let b: Aabb<3> = (lo, hi).into();
    assert_eq!(b, Aabb::new([0.1, 0.2, 0.3], [0.4, 0.5, 0.6]));
    let (back_lo, back_hi): (Point3<f32>, Point3<f32>) = b.into();
    assert_eq!((back_lo, back_hi), (lo, hi));

    let flat: Aabb<2> = (Point2 { x: -1.0, y: 2.0 }, Point2 { x: 3.0, y: 4.0 }).into();
    assert_eq!(flat, Aabb::new([-1.0, 2.0], [3.0, 4.0]));
    let (flat_lo, flat_hi): (Point2<f32>, Point2<f32>) = flat.into();
    assert_eq!(
        (flat_lo.x, flat_lo.y, flat_hi.x, flat_hi.y),
        (-1.0, 2.0, 3.0, 4.0)
    );
}

#[test]
fn mint_rays_are_checked_like_ray_new() {
    let origin = Point3 {
        x: 0.0,
        y: 0.5,
        z: 1.0,
    };
    let direction = Vector3 {
        x: 1.0,
        y: 0.0,
        z: -2.0,
    };
    let ray = Ray::<3>::try_from((origin, direction)).expect("valid ray");
    assert_eq!(ray.origin(), [0.0, 0.5, 1.0]);
    assert_eq!(ray.direction(), [1.0, 0.0, -2.0]);
    assert_eq!(
        Ray::<3>::try_from((origin, direction)).ok(),
        Ray::new([0.0, 0.5, 1.0], [1.0, 0.0, -2.0]).ok()
    );

    let zero = Vector3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    assert_eq!(
        Ray::<3>::try_from((origin, zero)).err(),
        Ray::<3>::new([0.0, 0.5, 1.0], [0.0; 3]).err(),
        "a zero direction is the same typed error"
    );
    assert!(Ray::<3>::try_from((origin, zero)).is_err());

    let nan_origin = Point2 {
        x: f32::NAN,
        y: 0.0,
    };
    let err = Ray::<2>::try_from((nan_origin, Vector2 { x: 1.0, y: 0.0 })).unwrap_err();
    assert!(
        matches!(err, RayError::NonFiniteOrigin { axis: 0 }),
        "{err:?}"
    );
}
