//! Exact ray tests and surface normals for the scene primitives, and the vector helpers
//! the core's ray primitives (`sub`, `dot`, `cross`) leave to the renderer.

use slicemask::ray::{cross, dot, ray_sphere, sub, Ray, WatertightRay};
use slicemask_std::scene::{Cone, Primitive};

/// `a + b`.
#[inline(always)]
pub fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a · s`.
#[inline(always)]
pub fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a / |a|` (`a` itself when it has zero length).
#[inline(always)]
pub fn normalize(a: [f32; 3]) -> [f32; 3] {
    let len = dot(a, a).sqrt();
    if len > 0.0 {
        scale(a, 1.0 / len)
    } else {
        a
    }
}

/// The exact test of one primitive: the nearest `t` in the ray's range, or `None`.
/// Triangles use the watertight test with `wt`, prepared once per ray from `ray`.
#[inline]
pub fn hit_primitive(p: &Primitive, ray: &Ray<3>, wt: &WatertightRay) -> Option<f32> {
    match p {
        Primitive::Triangle(t) => wt.hit(t.a, t.b, t.c),
        Primitive::Sphere(s) => ray_sphere(ray, s.center, s.radius),
        Primitive::Cone(c) => ray_cone(ray, c),
    }
}

/// Ray against the side of a truncated cone or cylinder (NFF cones have no caps): the
/// nearest `t` in range where the ray meets the surface between the two caps.
pub fn ray_cone(ray: &Ray<3>, c: &Cone) -> Option<f32> {
    let f = |v: [f32; 3]| v.map(f64::from);
    let (b, a) = (f(c.base), f(c.apex));
    let axis = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let h = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if h <= 0.0 || !h.is_finite() {
        return None;
    }
    let u = axis.map(|x| x / h);
    let (rb, ra) = (f64::from(c.base_radius), f64::from(c.apex_radius));
    let k = (ra - rb) / h;
    let o = f(ray.origin());
    let d = f(ray.direction());
    let w = [o[0] - b[0], o[1] - b[1], o[2] - b[2]];
    let dot3 = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let (wz, dz) = (dot3(w, u), dot3(d, u));
    let wp = [w[0] - wz * u[0], w[1] - wz * u[1], w[2] - wz * u[2]];
    let dp = [d[0] - dz * u[0], d[1] - dz * u[1], d[2] - dz * u[2]];
    let r0 = rb + k * wz;
    let qa = dot3(dp, dp) - k * k * dz * dz;
    let qb = 2.0 * (dot3(wp, dp) - k * dz * r0);
    let qc = dot3(wp, wp) - r0 * r0;
    let roots = if qa.abs() < 1e-12 * dot3(d, d) {
        if qb == 0.0 {
            return None;
        }
        [-qc / qb, f64::INFINITY]
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        // The stable pair of roots.
        let q = -0.5 * (qb + s.copysign(qb));
        let (t0, t1) = (q / qa, if q != 0.0 { qc / q } else { q / qa });
        if t0 <= t1 {
            [t0, t1]
        } else {
            [t1, t0]
        }
    };
    roots.into_iter().find_map(|t| {
        let z = wz + t * dz;
        let radius = rb + k * z;
        let tf = t as f32;
        ((0.0..=h).contains(&z) && radius >= 0.0 && ray.accepts(tf)).then_some(tf)
    })
}

/// The outward surface normal (unit length) of `p` at point `at` on its surface.
pub fn normal_at(p: &Primitive, at: [f32; 3]) -> [f32; 3] {
    match p {
        Primitive::Triangle(t) => normalize(cross(sub(t.b, t.a), sub(t.c, t.a))),
        Primitive::Sphere(s) => normalize(sub(at, s.center)),
        Primitive::Cone(c) => {
            let axis = sub(c.apex, c.base);
            let h = dot(axis, axis).sqrt();
            if h <= 0.0 {
                return [0.0, 1.0, 0.0];
            }
            let u = scale(axis, 1.0 / h);
            let q = sub(at, c.base);
            let radial = normalize(sub(q, scale(u, dot(q, u))));
            let k = (c.apex_radius - c.base_radius) / h;
            normalize(sub(radial, scale(u, k)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray<3> {
        Ray::new(o, d).unwrap()
    }

    #[test]
    fn cylinder_and_cone() {
        let cyl = Cone {
            base: [0.0, 0.0, 0.0],
            base_radius: 1.0,
            apex: [0.0, 2.0, 0.0],
            apex_radius: 1.0,
        };
        assert_eq!(
            ray_cone(&ray([-3.0, 1.0, 0.0], [1.0, 0.0, 0.0]), &cyl),
            Some(2.0)
        );
        // from inside: the far wall; above the top cap: miss; along the axis: miss (no caps)
        assert_eq!(
            ray_cone(&ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]), &cyl),
            Some(1.0)
        );
        assert_eq!(
            ray_cone(&ray([-3.0, 2.5, 0.0], [1.0, 0.0, 0.0]), &cyl),
            None
        );
        assert_eq!(
            ray_cone(&ray([0.0, -1.0, 0.0], [0.0, 1.0, 0.0]), &cyl),
            None
        );
        let cone = Cone {
            base: [0.0, 0.0, 0.0],
            base_radius: 1.0,
            apex: [0.0, 1.0, 0.0],
            apex_radius: 0.0,
        };
        let t = ray_cone(&ray([-3.0, 0.5, 0.0], [1.0, 0.0, 0.0]), &cone).unwrap();
        assert!((t - 2.5).abs() < 1e-6, "{t}");
        let n = normal_at(&Primitive::Cone(cone), [-0.5, 0.5, 0.0]);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!((n[0] + s).abs() < 1e-6 && (n[1] - s).abs() < 1e-6, "{n:?}");
    }
}
