//! Rays whose boundary distances tie: the open `rays` fuzz finding of issue 15 (an origin so
//! far away that every slice boundary of the grid rounds to one distance) and the exact
//! corner crossings that are the same case at normal scale. Every search (BM's closest hit,
//! any hit and all hits in both layouts, SS's closest hit) is compared with the exact slab
//! test over every box, and the walk must visit every cell whose distance ranges hold the
//! distance of each hit.

use std::ops::ControlFlow;

use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{CellWalk, Hit, Ray, RayTest};
use slicemask::{Aabb, Grid, Layout, ObjectId, Options};
use slicemask_std::baseline::UniformGrid;
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::{GrowableMasks, SpatialIndex};

/// Every box the exact slab test hits in the ray's range, by id, and the nearest of them.
fn brute<const D: usize>(boxes: &[Aabb<D>], ray: &Ray<D>) -> (Option<Hit>, Vec<ObjectId>) {
    let mut best = None;
    let mut all = Vec::new();
    for (id, b) in boxes.iter().enumerate() {
        if let Some(t) = b.ray_hit(ray).filter(|&t| ray.accepts(t)) {
            let id = id as ObjectId;
            Hit { id, t }.keep_closer(&mut best);
            all.push(id);
        }
    }
    (best, all)
}

/// BM (both layouts, with and without object bounds) and SS against brute force.
fn check<const D: usize>(grid: Grid<D>, boxes: &[Aabb<D>], ray: &Ray<D>) {
    let (want, want_all) = brute(boxes, ray);
    let test = |id: ObjectId, r: &Ray<D>| boxes.get(id as usize).and_then(|b| b.ray_hit(r));
    let bounds = boxes.iter().copied().reduce(|a, b| a.union(&b)).unwrap();
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        let options = Options::PLAIN.with_layout(layout);
        let mut bm = GrowableMasks::with_options(grid, boxes.len(), options).unwrap();
        bm.build(boxes).unwrap();
        let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
        let plain = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
        for rays in [plain.clone(), plain.with_object_bounds(bounds).unwrap()] {
            let mut words = vec![0u64; rays.scratch_words()];
            let mut scratch = RayScratch::new(&mut words, &rays).unwrap();
            let got = rays.closest_hit(ray, &mut scratch, test).unwrap();
            assert_eq!(got, want, "BM {layout:?} closest hit of {ray:?}");
            let any = rays.any_hit(ray, &mut scratch, test).unwrap();
            assert_eq!(any.is_some(), want.is_some(), "BM {layout:?} any hit");
            let mut all = Vec::new();
            let _ = rays
                .for_each_hit(ray, &mut scratch, test, |h| {
                    all.push(h.id);
                    ControlFlow::Continue(())
                })
                .unwrap();
            all.sort_unstable();
            assert_eq!(all, want_all, "BM {layout:?} all hits of {ray:?}");
        }
    }
    let mut ss = UniformGrid::new(grid).unwrap();
    ss.build(boxes).unwrap();
    let mut scratch = GridScratch::new();
    for rays in [
        GridRays::new(&ss),
        GridRays::new(&ss).with_object_bounds(bounds).unwrap(),
    ] {
        let got = rays.closest_hit(ray, &mut scratch, test).unwrap();
        assert_eq!(got, want, "SS closest hit of {ray:?}");
    }
}

/// The walk's cells as a list, and its shape: consecutive cells one slice apart on one
/// axis, distances in order, at most `1 + Σ (M - 1)` cells of non-zero width and
/// `Π M + Σ (M - 1)` in all.
fn walk_cells<const D: usize>(grid: &Grid<D>, walk: CellWalk<D>) -> Vec<[u32; D]> {
    let slices = grid.slices();
    let steps: usize = slices.iter().map(|&m| m as usize - 1).sum();
    let cells: usize = slices.iter().map(|&m| m as usize).product();
    let mut out: Vec<[u32; D]> = Vec::new();
    let (mut wide, mut t_prev) = (0usize, None);
    for c in walk {
        assert!(c.t_enter <= c.t_exit, "{c:?}");
        if let (Some(p), Some(t)) = (out.last(), t_prev) {
            assert_eq!(t, c.t_enter, "distances follow each other");
            let moved: u32 = (0..D).map(|a| p[a].abs_diff(c.cell[a])).sum();
            assert_eq!(moved, 1, "{p:?} -> {:?}", c.cell);
            assert_eq!(p[c.changed].abs_diff(c.cell[c.changed]), 1);
        }
        wide += usize::from(c.t_exit > c.t_enter);
        t_prev = Some(c.t_exit);
        out.push(c.cell);
        assert!(
            out.len() <= cells + steps,
            "walk longer than Π M + Σ (M - 1)"
        );
    }
    assert!(wide <= 1 + steps, "{wide} cells of non-zero width");
    out
}

/// The shape of the fuzz finding: an origin near -4.1e25 on both axes of a 2-D grid, so
/// every boundary distance of both axes rounds to one `t`. The walk stepped one axis to its
/// end before the other (an L through the grid's edge cells) and `for_each_hit` missed the
/// boxes the exact test hits in the cells it skipped.
#[test]
fn far_origin_with_every_boundary_at_one_distance() {
    let grid = Grid::new(Aabb::new([0.0; 2], [16.0, 12.0]), [8, 6]).unwrap();
    let origin = [-4.1e25f32, -4.1e25];
    let ray = Ray::new(origin, [1.0, 1.0]).unwrap();
    // The premise: the distances of the first and the last interior boundary are one value
    // on each axis (computed as the walk and the slab test compute them).
    for (axis, &m) in grid.slices().iter().enumerate() {
        let (lo, hi) = (grid.domain().lo[axis], grid.domain().hi[axis]);
        let w = (f64::from(hi) - f64::from(lo)) / f64::from(m);
        let t = |s: u32| (f64::from(lo) + w * f64::from(s) - f64::from(origin[axis])) / 1.0;
        assert_eq!(t(1), t(m - 1), "axis {axis}: the boundaries tie");
    }
    // Boxes all over the grid, off its diagonal and its edges.
    let mut boxes = Vec::new();
    for i in 0..8 {
        for j in 0..6 {
            let (x, y) = (2.0 * i as f32 + 0.5, 2.0 * j as f32 + 0.5);
            boxes.push(Aabb::new([x, y], [x + 1.0, y + 1.0]));
        }
    }
    let (_, all) = brute(&boxes, &ray);
    assert!(
        all.len() > 2,
        "the exact test hits boxes off the walk's old L"
    );
    check(grid, &boxes, &ray);
    // Every cell holds `t`: the walk visits all 48.
    let mut cells = walk_cells(&grid, CellWalk::new(&grid, &ray));
    cells.sort_unstable();
    cells.dedup();
    assert_eq!(cells.len(), 48);
}

/// The same with the origin far away on one axis only, in 3-D, rays along every diagonal
/// direction, and the walk clipped to the object bounds (its first cell then comes from
/// the tied distances themselves).
#[test]
fn far_origin_on_some_axes_in_3d() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [8.0; 3]), 4).unwrap();
    let mut boxes = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                let p = [i, j, k].map(|c| 2.0 * c as f32 + 0.25);
                boxes.push(Aabb::new(p, p.map(|c| c + 1.5)));
            }
        }
    }
    for far in [3.3e25f32, -4.1e25, 7.9e28] {
        for sign in [[1.0f32, 1.0], [1.0, -1.0], [-1.0, 0.5]] {
            // Towards the domain on x and y; z creeps to about 3.3 on the way.
            let origin = [far * sign[0], far * sign[1], 3.0];
            let dir = [
                -origin[0].signum(),
                -origin[1].signum() * sign[1].abs(),
                1e-26,
            ];
            let ray = Ray::new(origin, dir).unwrap();
            check(grid, &boxes, &ray);
            let bounds = boxes.iter().copied().reduce(|a, b| a.union(&b)).unwrap();
            walk_cells(&grid, CellWalk::within(&grid, &ray, &bounds));
            walk_cells(&grid, CellWalk::new(&grid, &ray));
        }
    }
}

/// At normal scale a ray through a grid corner ties two axes exactly: the walk visits all
/// four cells around the corner point, and boxes touching the corner from any side are
/// found.
#[test]
fn exact_corner_crossings_visit_every_cell_around_the_corner() {
    let grid = Grid::uniform(Aabb::new([0.0; 2], [4.0; 2]), 4).unwrap();
    let ray = Ray::new([0.0, 0.0], [1.0, 1.0]).unwrap();
    let cells = walk_cells(&grid, CellWalk::new(&grid, &ray));
    for corner in 1..4u32 {
        for cell in [
            [corner - 1, corner - 1],
            [corner, corner - 1],
            [corner - 1, corner],
            [corner, corner],
        ] {
            assert!(cells.contains(&cell), "{cell:?} around corner {corner}");
        }
    }
    // Boxes in the off-diagonal cells, each touching the diagonal at a corner only.
    let boxes = [
        Aabb::new([0.5, 1.0], [1.0, 1.5]),
        Aabb::new([2.0, 1.5], [2.5, 2.0]),
        Aabb::new([2.5, 3.0], [3.0, 3.5]),
    ];
    check(grid, &boxes, &ray);
    // And the other diagonal, downwards.
    let ray = Ray::new([0.0, 4.0], [1.0, -1.0]).unwrap();
    let boxes = [
        Aabb::new([0.5, 3.0], [1.0, 3.5]),
        Aabb::new([2.0, 1.5], [2.5, 2.0]),
    ];
    check(grid, &boxes, &ray);
}

/// The fuzz finding's own ray (`fuzz/seeds/rays/far-origin-misses-hits`, 1-D): from
/// -4.1268115e25 every boundary rounds to the distance where the ray meets the object
/// bounds, so the walk clipped to them started in the last slice (the first slice "at or
/// above" every boundary) and never saw the boxes in the others.
#[test]
fn far_origin_fuzz_ray_in_one_dimension() {
    let ray = Ray::new([-4.126_811_5e25], [1.020_328_9]).unwrap();
    for m in [2usize, 5, 16] {
        let grid = Grid::uniform(Aabb::new([0.0], [9.0]), m).unwrap();
        let boxes: Vec<Aabb<1>> = (0..9)
            .map(|i| Aabb::new([i as f32 + 0.25], [i as f32 + 0.5]))
            .chain([Aabb::new([-3.0], [-2.0]), Aabb::new([10.0], [11.0])])
            .collect();
        let (_, all) = brute(&boxes, &ray);
        assert_eq!(all.len(), boxes.len(), "the slab test hits every box");
        check(grid, &boxes, &ray);
        let bounds = boxes.iter().copied().reduce(|a, b| a.union(&b)).unwrap();
        let cells = walk_cells(&grid, CellWalk::within(&grid, &ray, &bounds));
        assert_eq!(cells.len(), m, "every slice once: {cells:?}");
    }
}

/// Found by the rays fuzzer (30-minute run): a far origin and a triangle vertex at 1.5e22
/// made the sheared `f32` arithmetic of the watertight test report a hit at t = 0 for a ray
/// that never enters the triangle's bounding box (the ray's y stays at or below -29.25, the
/// triangle's y at or above -5.33), while BM, skipping cells outside the objects' bounds,
/// reported none. A triangle hit must lie in the triangle's bounding box.
#[test]
fn a_triangle_hit_lies_in_the_triangle_bounding_box() {
    use slicemask::ray::{Triangle, WatertightRay};
    let ray = Ray::new(
        [32109214000.0, -29.25, -1.8413183e-27],
        [-7.2148438, -0.75, 0.0],
    )
    .unwrap();
    let corners = [
        [-3.1957145e-10, -3.1957145e-10, -3.1957145e-10],
        [-3.1957145e-10, -5.3291016, 12.75],
        [1.5489589e22, -4.942383, -0.016161116],
    ];
    let bounds =
        Aabb::from_points(corners[0], corners[1]).union(&Aabb::from_points(corners[2], corners[2]));
    assert_eq!(
        ray.clip(&bounds),
        None,
        "the ray misses the triangle's bounding box"
    );
    assert_eq!(Triangle { corners }.ray_hit(&ray), None);
    let [a, b, c] = corners;
    assert_eq!(WatertightRay::new(&ray).hit(a, b, c), None);
    // A hit of an ordinary triangle is unchanged and inside its box.
    let ray = Ray::new([0.25, 0.25, -1.0], [0.0, 0.0, 1.0]).unwrap();
    let t = WatertightRay::new(&ray)
        .hit([0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5])
        .unwrap();
    assert_eq!(t, 1.5);
}
