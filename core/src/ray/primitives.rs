//! The exact tests a ray search calls on its candidates (box, sphere, triangle), the
//! vector helpers they share, and a `no_std` square root.

use super::{Ray, Real};
use crate::index::ObjectId;
use crate::Aabb;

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
/// discriminant accurate for far-away and tiny spheres alike (in `f32` without the `f64`
/// feature: the same formula, with `f32`'s precision).
pub fn ray_sphere<const D: usize>(ray: &Ray<D>, center: [f32; D], radius: f32) -> Option<f32> {
    let (origin, dir) = (ray.origin(), ray.direction());
    // `l`: centre minus origin, per axis.
    let axes = || {
        center
            .iter()
            .zip(&origin)
            .zip(&dir)
            .map(|((&c, &o), &d)| (Real::from(c) - Real::from(o), Real::from(d)))
    };
    let (dd, ld) = axes().fold((0.0, 0.0), |(dd, ld): (Real, Real), (l, d)| {
        (dd + d * d, ld + l * d)
    });
    let tc = ld / dd;
    let dist2: Real = axes().map(|(l, d)| (l - tc * d) * (l - tc * d)).sum();
    let r = Real::from(radius);
    let h2 = r * r - dist2;
    if h2 < 0.0 || !h2.is_finite() {
        return None;
    }
    let h = sqrt(h2 / dd);
    [tc - h, tc + h]
        .into_iter()
        .map(super::to_f32)
        .find(|&t| ray.accepts(t))
}

/// Ray-triangle by Möller–Trumbore (1997): `t` if the ray meets triangle `abc` in range.
/// Fast, but a ray through a shared edge may slip between the two triangles; see
/// [`WatertightRay`] for the test without gaps.
pub fn moller_trumbore(ray: &Ray<3>, a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Option<f32> {
    let e1 = sub(b, a);
    let e2 = sub(c, a);
    let p = cross(ray.direction(), e2);
    let det = dot(e1, p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(ray.origin(), a);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(ray.direction(), q) * inv;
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
    /// The origin, permuted.
    origin: [f32; 3],
    /// Axis permutation: the last axis is the largest direction component.
    perm: Permutation,
    shear: [f32; 3],
    t_min: f32,
    t_max: f32,
    /// The ray itself, for the bounding-box check of a hit.
    ray: Ray<3>,
}

/// The axis order of a [`WatertightRay`]: `z` is the axis of the largest direction
/// component, `x` and `y` follow it cyclically, swapped when that component is negative
/// (to keep the triangles' winding). Constant indices per case: no bounds checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Permutation {
    Z0,
    Z0Swapped,
    Z1,
    Z1Swapped,
    Z2,
    Z2Swapped,
}

impl Permutation {
    #[inline(always)]
    fn apply(self, p: [f32; 3]) -> [f32; 3] {
        let [a, b, c] = p;
        match self {
            Permutation::Z0 => [b, c, a],
            Permutation::Z0Swapped => [c, b, a],
            Permutation::Z1 => [c, a, b],
            Permutation::Z1Swapped => [a, c, b],
            Permutation::Z2 => [a, b, c],
            Permutation::Z2Swapped => [b, a, c],
        }
    }
}

impl WatertightRay {
    /// Prepares `ray` (a few operations; do it once per ray).
    pub fn new(ray: &Ray<3>) -> Self {
        let [dx, dy, dz] = ray.direction().map(f32::abs);
        let negative = |d: f32| d < 0.0;
        let d = ray.direction();
        // Ties go to the lower axis.
        let perm = if dx >= dy && dx >= dz {
            if negative(d[0]) {
                Permutation::Z0Swapped
            } else {
                Permutation::Z0
            }
        } else if dy >= dz {
            if negative(d[1]) {
                Permutation::Z1Swapped
            } else {
                Permutation::Z1
            }
        } else if negative(d[2]) {
            Permutation::Z2Swapped
        } else {
            Permutation::Z2
        };
        let [px, py, pz] = perm.apply(d);
        Self {
            origin: perm.apply(ray.origin()),
            perm,
            shear: [px / pz, py / pz, 1.0 / pz],
            t_min: ray.t_min(),
            t_max: ray.t_max(),
            ray: *ray,
        }
    }

    /// `t` if the ray meets triangle `abc` within its range.
    #[inline]
    pub fn hit(&self, a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Option<f32> {
        let t = self.sheared_hit(a, b, c)?;
        // With coordinates of very different magnitudes (a far origin, a vertex at 1e22)
        // the sheared `f32` arithmetic can report a hit that the triangle's bounding box
        // rules out, which a search that skips the cells outside that box would never
        // report (found by the rays fuzzer). A hit lies in the box: the slab test (in
        // `f64`) must pass, and `t` is kept within its interval. Only hits pay for this.
        let lo = core::array::from_fn(|i| a[i].min(b[i]).min(c[i]));
        let hi = core::array::from_fn(|i| a[i].max(b[i]).max(c[i]));
        let (t0, t1) = self.ray.clip(&Aabb::new(lo, hi))?;
        Some(t.max(t0).min(t1))
    }

    /// The watertight test proper: `t` if the edge functions accept triangle `abc` and `t`
    /// lies in the ray's range.
    #[inline]
    fn sheared_hit(&self, a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Option<f32> {
        let [sx, sy, sz] = self.shear;
        let [ox, oy, oz] = self.origin;
        let rel = |p: [f32; 3]| {
            let [x, y, z] = self.perm.apply(p);
            [x - ox, y - oy, z - oz]
        };
        let (a, b, c) = (rel(a), rel(b), rel(c));
        let (ax, ay) = (a[0] - sx * a[2], a[1] - sy * a[2]);
        let (bx, by) = (b[0] - sx * b[2], b[1] - sy * b[2]);
        let (cx, cy) = (c[0] - sx * c[2], c[1] - sy * c[2]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            u = exact_difference(cx, by, cy, bx);
            v = exact_difference(ax, cy, ay, cx);
            w = exact_difference(bx, ay, by, ax);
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

/// `a - b`.
#[inline(always)]
pub fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The dot product.
#[inline(always)]
pub fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a × b`.
#[inline(always)]
pub fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a·b - c·d`, rounded once from the exact value, so its sign is exact (zero only when
/// the products are equal): the watertight test's fallback when an edge function is zero.
/// The `f32` products are exact in `f64`.
#[cfg(feature = "f64")]
#[inline]
fn exact_difference(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let f = f64::from;
    (f(a) * f(b) - f(c) * f(d)) as f32
}

/// See the `f64` feature's version: the same sign, in integers.
#[cfg(not(feature = "f64"))]
#[inline]
fn exact_difference(a: f32, b: f32, c: f32, d: f32) -> f32 {
    integer_difference(a, b, c, d)
}

/// `a·b - c·d` with its exact sign (zero only when the products are equal), within two
/// `f32` roundings of the exact value, with no `f64`: each finite `f32` is `m·2^e` with
/// `|m| < 2^24`, so a product is a 48-bit integer times a power of two.
#[cfg(any(test, not(feature = "f64")))]
fn integer_difference(a: f32, b: f32, c: f32, d: f32) -> f32 {
    if !(a.is_finite() && b.is_finite() && c.is_finite() && d.is_finite()) {
        return a * b - c * d;
    }
    let (p, ep) = exact_product(a, b);
    let (q, eq) = exact_product(c, d);
    // Both scaled to the smaller exponent; a gap past 78 bits is capped there: a 48-bit
    // product shifted 78 bits still fits an `i128`, and the smaller term then changes the
    // result by less than 2^-30 of it (never its sign).
    let (p, q, e) = if p == 0 {
        (0, q, eq)
    } else if q == 0 {
        (p, 0, ep)
    } else if ep >= eq {
        let k = (ep - eq).min(78);
        (p << k, q, ep - k)
    } else {
        let k = (eq - ep).min(78);
        (p, q << k, eq - k)
    };
    scale_by_power_of_two((p - q) as f32, e)
}

/// Finite `x·y` as `(m, e)` with `x·y = m·2^e` exactly.
#[cfg(any(test, not(feature = "f64")))]
fn exact_product(x: f32, y: f32) -> (i128, i32) {
    let split = |v: f32| {
        let bits = v.to_bits();
        let exponent = ((bits >> 23) & 0xff) as i32;
        let fraction = i64::from(bits & 0x7f_ffff);
        let (m, e) = if exponent == 0 {
            (fraction, -149)
        } else {
            (fraction | 0x80_0000, exponent - 150)
        };
        (if bits >> 31 == 1 { -m } else { m }, e)
    };
    let ((mx, ex), (my, ey)) = (split(x), split(y));
    (i128::from(mx * my), ex + ey)
}

/// `x·2^e` by exact power-of-two steps (rounded only where the result leaves the normal
/// range).
#[cfg(any(test, not(feature = "f64")))]
fn scale_by_power_of_two(mut x: f32, mut e: i32) -> f32 {
    const UP: f32 = 1.267_650_6e30; // 2^100
    const DOWN: f32 = 7.888_609e-31; // 2^-100
    while e > 100 && x.is_finite() {
        x *= UP;
        e -= 100;
    }
    while e < -100 && x != 0.0 {
        x *= DOWN;
        e += 100;
    }
    let e = e.clamp(-100, 100);
    x * f32::from_bits(((127 + e) as u32) << 23)
}

/// Square root without `std` (core has none): Newton's method from a bit-level guess,
/// accurate to the last bits of an `f64` for the finite, non-negative inputs used here.
#[cfg(feature = "f64")]
pub(crate) fn sqrt(x: f64) -> f64 {
    if x <= 0.0 || !x.is_finite() {
        return if x == 0.0 { 0.0 } else { x.max(0.0) };
    }
    let mut y = f64::from_bits((x.to_bits() >> 1) + (1023u64 << 51));
    for _ in 0..6 {
        y = 0.5 * (y + x / y);
    }
    y
}

/// See the `f64` feature's version.
#[cfg(not(feature = "f64"))]
#[inline]
pub(crate) fn sqrt(x: f32) -> f32 {
    sqrt_f32(x)
}

/// Square root without `std` in `f32`: Newton's method from a bit-level guess, subnormal
/// inputs scaled up first.
#[cfg(any(test, not(feature = "f64")))]
fn sqrt_f32(x: f32) -> f32 {
    if x <= 0.0 || !x.is_finite() {
        return if x == 0.0 { 0.0 } else { x.max(0.0) };
    }
    if x < f32::MIN_POSITIVE {
        // 2^24 in, 2^12 out: both exact.
        return sqrt_f32(x * 16_777_216.0) / 4096.0;
    }
    let mut y = f32::from_bits((x.to_bits() >> 1) + (127u32 << 22));
    for _ in 0..5 {
        y = 0.5 * (y + x / y);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_sqrt_is_accurate() {
        for x in [
            1e-40f32, 1e-38, 1e-30, 1e-7, 0.25, 1.0, 2.0, 3.0, 1e7, 1e30, 123456.79, 3e38,
        ] {
            let got = f64::from(sqrt_f32(x));
            let want = f64::from(x).sqrt();
            assert!((got / want - 1.0).abs() < 4e-7, "{x}: {got} vs {want}");
        }
        assert_eq!(sqrt_f32(0.0), 0.0);
        assert_eq!(sqrt_f32(-1.0), 0.0);
    }

    #[test]
    fn integer_difference_has_the_exact_sign() {
        let f = f64::from;
        let special = [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            3.0,
            0.1,
            1e-45,
            -1e-45,
            1e-40,
            1e-20,
            1e20,
            3e38,
            -3e38,
            16_777_215.0,
            16_777_216.0,
            1.000_000_1,
            0.999_999_94,
        ];
        let mut values = [0.0f32; 217];
        values[..special.len()].copy_from_slice(&special);
        let mut x = 0x2545_f491u32;
        for v in &mut values[special.len()..] {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            *v = f32::from_bits(x & 0xbfff_ffff); // finite, both signs
        }
        let n = values.len();
        for i in 0..n * 20 {
            let pick = |k: usize| values[(i * (2 * k + 1) + k * 7 + i / n) % n];
            let (a, b, c, d) = (pick(0), pick(1), pick(2), pick(3));
            // With `c·d` equal to `a·b` now and then.
            let (c, d) = if i % 5 == 0 { (b, a) } else { (c, d) };
            let want = f(a) * f(b) - f(c) * f(d); // one rounding of the exact value
            let got = integer_difference(a, b, c, d);
            // Zero exactly when the products are equal, else the exact sign (or zero
            // where `f32` underflows, as the `f64` version's rounding does too).
            if want == 0.0 {
                assert_eq!(got, 0.0, "{a} {b} {c} {d}");
            } else if got == 0.0 {
                assert!(want.abs() < 1e-44, "{a} {b} {c} {d}: 0 vs {want}");
            } else {
                assert_eq!(got > 0.0, want > 0.0, "{a} {b} {c} {d}: {got} vs {want}");
            }
            // Antisymmetric, as the watertight test needs on a shared edge.
            assert_eq!(integer_difference(c, d, a, b), -got, "{a} {b} {c} {d}");
            let w = want as f32;
            if w.is_finite() && w.abs() >= f32::MIN_POSITIVE {
                assert!(
                    ((f(got) - f(w)) / f(w)).abs() < 3e-7,
                    "{a} {b} {c} {d}: {got} vs {w}"
                );
            }
        }
    }

    #[cfg(feature = "f64")]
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
    fn watertight_agrees_with_moller_trumbore_on_every_axis_order() {
        // A triangle around the point (0.3, 0.2, 0.1) + 2·axis, hit by a ray from the
        // origin side along each signed axis (each permutation case) and a skewed one.
        let mut cases = 0;
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                for skew in [0.0f32, 0.05] {
                    let mut d = [skew, 2.0 * skew, -skew];
                    d[axis] = sign;
                    let mut c = [0.3f32, 0.2, 0.1];
                    c[axis] += 2.0 * sign;
                    let (mut a, mut b, mut e) = (c, c, c);
                    a[(axis + 1) % 3] -= 1.0;
                    b[(axis + 1) % 3] += 1.0;
                    b[(axis + 2) % 3] -= 1.0;
                    e[(axis + 2) % 3] += 1.0;
                    let ray = Ray::new([0.3, 0.2, 0.1], d).unwrap();
                    let want = moller_trumbore(&ray, a, b, e).expect("a hit by construction");
                    let got = WatertightRay::new(&ray)
                        .hit(a, b, e)
                        .expect("watertight hit");
                    assert!(
                        (got - want).abs() < 1e-5,
                        "axis {axis} {sign}: {got} vs {want}"
                    );
                    // And the reversed ray misses.
                    let back = Ray::new([0.3, 0.2, 0.1], d.map(|x| -x)).unwrap();
                    assert_eq!(WatertightRay::new(&back).hit(a, b, e), None);
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 12);
    }
}
