//! Boxes of the primitives, scene helpers, messages and format detection.

use std::io;
use std::path::Path;

use crate::scene::types::{round_down, round_up};
use crate::scene::*;
use slicemask::Aabb;

#[test]
fn triangle_and_sphere_boxes() {
    let t = Triangle {
        a: [1.0, -2.0, 3.0],
        b: [-1.0, 5.0, 3.0],
        c: [0.5, 0.0, -4.0],
    };
    assert_eq!(t.aabb(), Aabb::new([-1.0, -2.0, -4.0], [1.0, 5.0, 3.0]));
    let s = Sphere {
        center: [1.0, 2.0, 3.0],
        radius: 0.5,
    };
    assert_eq!(s.aabb(), Aabb::new([0.5, 1.5, 2.5], [1.5, 2.5, 3.5]));
    // 0.1 + 0.2 is not an f32: the box must still contain the exact sum
    let s = Sphere {
        center: [0.1; 3],
        radius: 0.2,
    };
    let b = s.aabb();
    let exact_hi = f64::from(0.1f32) + f64::from(0.2f32);
    let exact_lo = f64::from(0.1f32) - f64::from(0.2f32);
    for axis in 0..3 {
        assert!(f64::from(b.hi[axis]) >= exact_hi);
        assert!(f64::from(b.hi[axis].next_down()) < exact_hi);
        assert!(f64::from(b.lo[axis]) <= exact_lo);
        assert!(f64::from(b.lo[axis].next_up()) > exact_lo);
    }
    assert_eq!(Primitive::Sphere(s).aabb(), b);
}

#[test]
fn cone_boxes_axis_aligned_and_degenerate() {
    let cyl = Cone {
        base: [0.0, 0.0, -1.0],
        base_radius: 2.0,
        apex: [0.0, 0.0, 3.0],
        apex_radius: 2.0,
    };
    assert_eq!(cyl.aabb(), Aabb::new([-2.0, -2.0, -1.0], [2.0, 2.0, 3.0]));
    let cone = Cone {
        base: [1.0, 0.0, 0.0],
        base_radius: 1.0,
        apex: [-3.0, 0.0, 0.0],
        apex_radius: 0.0,
    };
    assert_eq!(cone.aabb(), Aabb::new([-3.0, -1.0, -1.0], [1.0, 1.0, 1.0]));
    let disk = Cone {
        base: [1.0, 1.0, 1.0],
        base_radius: 0.5,
        apex: [1.0, 1.0, 1.0],
        apex_radius: 0.25,
    };
    assert_eq!(disk.aabb(), Aabb::new([0.5; 3], [1.5; 3]));
    // a 45° tilt in the xy plane
    let tilted = Cone {
        base: [0.0; 3],
        base_radius: 1.0,
        apex: [1.0, 1.0, 0.0],
        apex_radius: 0.0,
    };
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let b = tilted.aabb();
    for axis in 0..2 {
        assert!((b.lo[axis] + h).abs() < 1e-6 && b.lo[axis] <= -h + 1e-7);
        assert_eq!(b.hi[axis], 1.0);
    }
    assert_eq!((b.lo[2], b.hi[2]), (-1.0, 1.0));
}

/// Orthonormal vectors perpendicular to the unit vector `d`.
fn basis(d: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if d[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let u = cross(d, helper);
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let u = u.map(|x| x / n);
    (u, cross(d, u))
}

#[test]
fn cone_boxes_are_conservative_and_tight() {
    let mut random = super::support::XorShift(0x2545_f491_4f6c_dd1d);
    let mut rand = move || (random.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
    for _ in 0..200 {
        let cone = Cone {
            base: [rand() * 10.0, rand() * 10.0, rand() * 10.0].map(|x| x as f32),
            base_radius: (rand().abs() * 3.0) as f32,
            apex: [rand() * 10.0, rand() * 10.0, rand() * 10.0].map(|x| x as f32),
            apex_radius: (rand().abs() * 3.0) as f32,
        };
        let b = cone.aabb();
        assert!(b.check().is_ok());
        let c0 = cone.base.map(f64::from);
        let c1 = cone.apex.map(f64::from);
        let d = [c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let (u, v) = basis(d.map(|x| x / len));
        let mut seen_lo = [f64::INFINITY; 3];
        let mut seen_hi = [f64::NEG_INFINITY; 3];
        for (c, r) in [
            (c0, f64::from(cone.base_radius)),
            (c1, f64::from(cone.apex_radius)),
        ] {
            for k in 0..2000 {
                let t = k as f64 / 2000.0 * std::f64::consts::TAU;
                for axis in 0..3 {
                    let p = c[axis] + r * (t.cos() * u[axis] + t.sin() * v[axis]);
                    assert!(p >= f64::from(b.lo[axis]) - 1e-9, "{cone:?} {b:?}");
                    assert!(p <= f64::from(b.hi[axis]) + 1e-9, "{cone:?} {b:?}");
                    seen_lo[axis] = seen_lo[axis].min(p);
                    seen_hi[axis] = seen_hi[axis].max(p);
                }
            }
        }
        for axis in 0..3 {
            assert!(
                seen_lo[axis] - f64::from(b.lo[axis]) < 1e-4,
                "{cone:?} {b:?}"
            );
            assert!(
                f64::from(b.hi[axis]) - seen_hi[axis] < 1e-4,
                "{cone:?} {b:?}"
            );
        }
    }
}

#[test]
fn scene_helpers() {
    let mut s = Scene::default();
    assert!(s.is_empty() && s.bounds().is_none() && s.aabbs().is_empty());
    push_polygon(
        &mut s,
        &[[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        &Limits::default(),
        Position::Line(1),
    )
    .unwrap();
    s.primitives.push(Primitive::Sphere(Sphere {
        center: [5.0, 0.0, 0.0],
        radius: 1.0,
    }));
    s.primitives.push(Primitive::Cone(Cone {
        base: [0.0, 0.0, 0.0],
        base_radius: 0.0,
        apex: [0.0, 0.0, -4.0],
        apex_radius: 0.0,
    }));
    assert_eq!(
        (
            s.len(),
            s.triangle_count(),
            s.sphere_count(),
            s.cone_count()
        ),
        (4, 2, 1, 1)
    );
    assert_eq!(s.aabbs().len(), 4);
    assert_eq!(
        s.bounds(),
        Some(Aabb::new([0.0, -1.0, -4.0], [6.0, 1.0, 1.0]))
    );
    let overflow = Primitive::Sphere(Sphere {
        center: [f32::MAX, 0.0, 0.0],
        radius: f32::MAX,
    });
    assert!(matches!(
        push_checked(&mut s, overflow, 7),
        Err(SceneError::NonFinite { line: 7 })
    ));
    assert_eq!(s.len(), 4);
}

#[test]
fn rounding_is_outward() {
    for x in [0.1f64, -0.1, 1e-40, -1e-40, 3.0, 1e30, -7.25e-3] {
        assert!(f64::from(round_down(x)) <= x && f64::from(round_up(x)) >= x);
        assert!(f64::from(round_down(x).next_up()) > x || f64::from(round_down(x)) == x);
    }
    assert_eq!(round_up(1e39), f32::INFINITY);
    assert_eq!(round_down(-1e39), f32::NEG_INFINITY);
    assert_eq!(round_down(1e39), f32::MAX);
}

#[test]
fn quoting_and_display() {
    assert_eq!(quote("abc"), "'abc'");
    let long = "é".repeat(40);
    let q = quote(&long);
    assert!(q.ends_with("...'") && q.len() < 50);
    let errors = [
        (parse_error(3, "bad thing"), "line 3: bad thing"),
        (
            SceneError::IndexOutOfRange {
                line: 4,
                index: -9,
                vertices: 2,
            },
            "line 4: vertex index -9 out of range (2 vertices available)",
        ),
        (
            SceneError::Unsupported {
                message: "binary PLY".into(),
            },
            "unsupported: binary PLY",
        ),
        (
            SceneError::NonFinite { line: 5 },
            "line 5: non-finite value (NaN, infinity or overflow)",
        ),
    ];
    for (e, want) in errors {
        assert_eq!(e.to_string(), want);
        assert!(std::error::Error::source(&e).is_none());
    }
    let e = SceneError::from(io::Error::other("gone"));
    assert_eq!(e.to_string(), "I/O error: gone");
    assert!(std::error::Error::source(&e).is_some());
}

#[test]
fn formats_from_paths() {
    let f = |p: &str| Format::from_path(Path::new(p));
    assert_eq!(f("a/b/bunny.obj"), Some((Format::Obj, false)));
    assert_eq!(f("BUNNY.OBJ.GZ"), Some((Format::Obj, true)));
    assert_eq!(f("d.ply.gz"), Some((Format::Ply, true)));
    assert_eq!(f("x.tar.nff"), Some((Format::Nff, false)));
    assert_eq!(f("x.nff.gz"), Some((Format::Nff, true)));
    assert_eq!(f("part.STL"), Some((Format::Stl, false)));
    assert_eq!(f("part.stl.gz"), Some((Format::Stl, true)));
    for p in ["x.gz", "x.stla", "obj", "x.obj.zip", "", "/"] {
        assert_eq!(f(p), None, "{p}");
    }
}
