//! Polygon triangulation by ear clipping in the polygon's dominant plane.
//!
//! Mesh files store faces with any number of corners, often concave, and sometimes a face that
//! is a ring around a hole joined by a "bridge" edge walked twice (a keyhole polygon). A fan
//! from the first corner fills such holes and covers area outside concave faces; ear clipping
//! cuts off only triangles that lie inside the polygon, so the hole stays open.

use super::Triangle;

/// Splits `poly` into `poly.len() - 2` triangles (none for fewer than three corners), keeping
/// the polygon's winding, and hands each to `emit`.
///
/// The polygon is projected onto the coordinate plane most nearly parallel to it (the largest
/// component of its Newell normal). Convex polygons are fanned; others are ear-clipped, an ear
/// being a convex corner whose triangle holds no other corner (corners at the same position as
/// one of the ear's are allowed, which is what keeps keyhole bridges working). Degenerate
/// polygons (zero area in every plane) and self-intersecting ones where no ear is left fall
/// back to cutting off the current corner, so the result always has `len - 2` triangles and
/// the work is bounded by about `16 n²` point tests.
pub(crate) fn triangulate(poly: &[[f32; 3]], mut emit: impl FnMut(Triangle)) {
    let n = poly.len();
    let corner = |i: usize| poly.get(i).copied().unwrap_or_default();
    let triangle = |a: usize, b: usize, c: usize| Triangle {
        a: corner(a),
        b: corner(b),
        c: corner(c),
    };
    if n < 3 {
        return;
    }
    if n == 3 {
        emit(triangle(0, 1, 2));
        return;
    }
    let Some(flat) = project(poly) else {
        fan(n, |a, b, c| emit(triangle(a, b, c)));
        return;
    };
    if is_convex(&flat) {
        fan(n, |a, b, c| emit(triangle(a, b, c)));
        return;
    }
    clip_ears(&flat, |a, b, c| emit(triangle(a, b, c)));
}

/// Corner indices of a fan around corner 0.
fn fan(n: usize, mut emit: impl FnMut(usize, usize, usize)) {
    for i in 1..n.saturating_sub(1) {
        emit(0, i, i + 1);
    }
}

/// The polygon in its dominant coordinate plane, oriented counter-clockwise; `None` when its
/// area is zero (or not finite) in every plane.
fn project(poly: &[[f32; 3]]) -> Option<Vec<[f64; 2]>> {
    let mut normal = [0.0f64; 3];
    for (i, p) in poly.iter().enumerate() {
        let q = poly.get(i + 1).or(poly.first())?;
        let p = p.map(f64::from);
        let q = q.map(f64::from);
        normal[0] += (p[1] - q[1]) * (p[2] + q[2]);
        normal[1] += (p[2] - q[2]) * (p[0] + q[0]);
        normal[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    let mut axis = 0;
    for a in 1..3 {
        if normal[a].abs() > normal[axis].abs() {
            axis = a;
        }
    }
    let dominant = normal[axis];
    if !(dominant.abs() > 0.0 && dominant.is_finite()) {
        return None;
    }
    // cyclic (u, v) after the dropped axis, so the projected area has the normal's sign
    let (u, v) = match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let sign = if dominant < 0.0 { -1.0 } else { 1.0 };
    Some(
        poly.iter()
            .map(|p| [f64::from(p[u]), sign * f64::from(p[v])])
            .collect(),
    )
}

/// Twice the signed area of the triangle `a b c` (positive when counter-clockwise).
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// A counter-clockwise polygon is convex when it never turns right and its edges' x direction
/// changes sign at most twice around it (which rules out stars that wind twice).
fn is_convex(pts: &[[f64; 2]]) -> bool {
    let n = pts.len();
    let at = |i: usize| pts.get(i % n).copied().unwrap_or_default();
    let mut changes = 0;
    let mut last_sign = 0.0f64;
    for i in 0..n {
        if cross(at(i), at(i + 1), at(i + 2)) < 0.0 {
            return false;
        }
        let dx = at(i + 1)[0] - at(i)[0];
        if dx != 0.0 {
            let sign = dx.signum();
            if last_sign != 0.0 && sign != last_sign {
                changes += 1;
            }
            last_sign = sign;
        }
    }
    // the wrap-around from the last edge to the first
    let first = pts
        .windows(2)
        .map(|w| w[1][0] - w[0][0])
        .chain(std::iter::once(at(0)[0] - at(n - 1)[0]))
        .find(|dx| *dx != 0.0)
        .map_or(0.0, f64::signum);
    if first != 0.0 && last_sign != 0.0 && first != last_sign {
        changes += 1;
    }
    changes <= 2
}

/// `p` inside or on the counter-clockwise triangle `a b c`.
fn in_triangle(a: [f64; 2], b: [f64; 2], c: [f64; 2], p: [f64; 2]) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

/// Ear clipping over a ring of corner indices.
fn clip_ears(pts: &[[f64; 2]], mut emit: impl FnMut(usize, usize, usize)) {
    let n = pts.len();
    let pt = |i: usize| pts.get(i).copied().unwrap_or_default();
    let mut next: Vec<usize> = (1..=n).map(|i| i % n).collect();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let link = |v: &[usize], i: usize| v.get(i).copied().unwrap_or(0);
    let mut budget: u64 = 16u64.saturating_mul((n as u64).saturating_mul(n as u64));
    let mut remaining = n;
    let mut i = 0;
    let mut failures = 0;
    while remaining > 3 {
        let (p, q) = (link(&prev, i), link(&next, i));
        let (a, b, c) = (pt(p), pt(i), pt(q));
        let mut ear = cross(a, b, c) > 0.0;
        if ear && budget > 0 {
            // every other corner of the remaining ring must be outside the ear
            let mut j = link(&next, q);
            while j != p {
                budget = budget.saturating_sub(1);
                let s = pt(j);
                if s != a && s != b && s != c && in_triangle(a, b, c, s) {
                    ear = false;
                    break;
                }
                j = link(&next, j);
            }
        }
        // no ear in a whole round (self-intersecting or degenerate input), or out of work:
        // cut the corner anyway so the walk always ends
        if ear || failures >= remaining || budget == 0 {
            emit(p, i, q);
            if let Some(slot) = next.get_mut(p) {
                *slot = q;
            }
            if let Some(slot) = prev.get_mut(q) {
                *slot = p;
            }
            remaining -= 1;
            failures = 0;
            i = q;
        } else {
            failures += 1;
            i = q;
        }
    }
    emit(link(&prev, i), i, link(&next, i));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(poly: &[[f32; 3]]) -> Vec<Triangle> {
        let mut out = Vec::new();
        triangulate(poly, |t| out.push(t));
        out
    }

    fn area_xy(t: &Triangle) -> f64 {
        let c = cross(
            [t.a[0].into(), t.a[1].into()],
            [t.b[0].into(), t.b[1].into()],
            [t.c[0].into(), t.c[1].into()],
        );
        c / 2.0
    }

    fn flat(points: &[(f32, f32)]) -> Vec<[f32; 3]> {
        points.iter().map(|&(x, y)| [x, y, 0.0]).collect()
    }

    /// A square ring [0,4]² minus (1,3)², as one keyhole polygon: the outer boundary
    /// counter-clockwise, a bridge to the inner boundary, the inner boundary clockwise and back.
    fn square_ring() -> Vec<[f32; 3]> {
        flat(&[
            (0.0, 0.0),
            (4.0, 0.0),
            (4.0, 4.0),
            (0.0, 4.0),
            (0.0, 0.0),
            (1.0, 1.0),
            (1.0, 3.0),
            (3.0, 3.0),
            (3.0, 1.0),
            (1.0, 1.0),
        ])
    }

    /// An L: a fan from corner 0 would cover the notch (2,2)-(4,4).
    const L_SHAPE: [(f32, f32); 6] = [
        (0.0, 0.0),
        (4.0, 0.0),
        (4.0, 2.0),
        (2.0, 2.0),
        (2.0, 4.0),
        (0.0, 4.0),
    ];

    fn centroid_xy(t: &Triangle) -> [f32; 2] {
        [0, 1].map(|axis| (t.a[axis] + t.b[axis] + t.c[axis]) / 3.0)
    }

    #[test]
    fn concave_l_shape_stays_inside() {
        // an L: a fan from corner 0 would cover the notch (2,2)-(4,4)
        let poly = flat(&L_SHAPE);
        let tris = run(&poly);
        assert_eq!(tris.len(), 4);
        let total: f64 = tris.iter().map(area_xy).sum();
        assert_eq!(total, 12.0);
        for t in &tris {
            assert!(area_xy(t) >= 0.0, "winding kept: {t:?}");
            let [cx, cy] = centroid_xy(t);
            assert!(!(cx > 2.0 && cy > 2.0), "triangle in the notch: {t:?}");
        }
    }

    #[test]
    fn ring_with_hole_is_not_filled() {
        let poly = square_ring();
        let tris = run(&poly);
        assert_eq!(tris.len(), poly.len() - 2);
        let total: f64 = tris.iter().map(|t| area_xy(t).abs()).sum();
        assert_eq!(total, 16.0 - 4.0, "the hole's area must stay uncovered");
        for t in &tris {
            let [cx, cy] = centroid_xy(t);
            assert!(
                !(cx > 1.0 && cx < 3.0 && cy > 1.0 && cy < 3.0),
                "triangle in the hole: {t:?}"
            );
        }
    }

    #[test]
    fn clockwise_and_tilted_polygons() {
        // the L reversed (clockwise) and rotated into the yz plane: same area, winding kept
        let mut poly: Vec<[f32; 3]> = flat(&L_SHAPE)
            .into_iter()
            .map(|p| [0.5, p[0], p[1]])
            .collect();
        poly.reverse();
        let tris = run(&poly);
        assert_eq!(tris.len(), 4);
        let area_yz = |t: &Triangle| {
            cross(
                [t.a[1].into(), t.a[2].into()],
                [t.b[1].into(), t.b[2].into()],
                [t.c[1].into(), t.c[2].into()],
            ) / 2.0
        };
        assert_eq!(tris.iter().map(area_yz).sum::<f64>(), -12.0);
        assert!(tris.iter().all(|t| area_yz(t) <= 0.0));
        for t in &tris {
            let cy = (t.a[1] + t.b[1] + t.c[1]) / 3.0;
            let cz = (t.a[2] + t.b[2] + t.c[2]) / 3.0;
            assert!(!(cy > 2.0 && cz > 2.0), "{t:?}");
        }
    }

    #[test]
    fn convex_is_a_fan_and_degenerate_inputs_still_give_n_minus_2() {
        let square = flat(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
        let tris = run(&square);
        assert_eq!(tris.len(), 2);
        assert!(tris.iter().all(|t| t.a == [0.0; 3]));
        // all corners on one point, on a line, and a pentagram that winds twice
        let same = vec![[1.0f32, 2.0, 3.0]; 7];
        assert_eq!(run(&same).len(), 5);
        let line = flat(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.5, 0.0)]);
        assert_eq!(run(&line).len(), 3);
        let star: Vec<[f32; 3]> = (0..5)
            .map(|k| {
                let a = f64::from(k * 144) * std::f64::consts::PI / 180.0;
                [a.cos() as f32, a.sin() as f32, 0.0]
            })
            .collect();
        assert!(!is_convex(&project(&star).unwrap()));
        assert_eq!(run(&star).len(), 3);
        assert!(run(&square[..2]).is_empty());
        // huge coordinates whose normal overflows f64 fall back to a fan
        let huge = flat(&[
            (f32::MAX, 0.0),
            (0.0, f32::MAX),
            (-f32::MAX, 0.0),
            (0.0, -1.0),
        ]);
        assert_eq!(run(&huge).len(), 2);
    }

    #[test]
    fn keyhole_ring_of_66_corners() {
        // the reproducer shape: a circle of 32 around a circle of 32, bridged
        let circle = |r: f64, k: usize| {
            let a = k as f64 / 32.0 * std::f64::consts::TAU;
            [(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0]
        };
        let mut poly: Vec<[f32; 3]> = (0..=32).map(|k| circle(2.0, k % 32)).collect();
        poly.extend((0..=32).map(|k| circle(1.0, (32 - k) % 32)));
        assert_eq!(poly.len(), 66);
        let tris = run(&poly);
        assert_eq!(tris.len(), 64);
        for t in &tris {
            let cx = f64::from(t.a[0] + t.b[0] + t.c[0]) / 3.0;
            let cy = f64::from(t.a[1] + t.b[1] + t.c[1]) / 3.0;
            assert!(cx.hypot(cy) > 0.9, "triangle in the hole: {t:?}");
        }
        let outer: f64 = 16.0 * 4.0 * (std::f64::consts::TAU / 32.0).sin();
        let inner: f64 = 16.0 * (std::f64::consts::TAU / 32.0).sin();
        let total: f64 = tris.iter().map(|t| area_xy(t).abs()).sum();
        assert!((total - (outer - inner)).abs() < 1e-4, "{total}");
    }
}
