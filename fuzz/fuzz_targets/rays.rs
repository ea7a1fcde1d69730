//! Differential fuzzing of ray queries: an arbitrary grid (1-D to 4-D, 1 to 16 slices per
//! axis), boxes, spheres and (in 3-D) triangles placed anywhere, inside the domain, on its
//! faces or sticking out of it, and arbitrary rays (origins in and outside the domain,
//! directions with zero, subnormal and huge components, ranges), searched by
//!
//! - BM's `RayMasks` in every layout, with and without summaries and curve ids, with and
//!   without object bounds, each with a kernel picked from the backends this CPU runs,
//! - SS's `GridRays`, with and without object bounds,
//!
//! against brute force over every object with the same exact test: the closest hit (lowest
//! `t`, then lowest id), any-hit (found iff one exists, and a real one), the set of all
//! hits, and each object tested at most once per ray. Every walk must also be a staircase
//! in `t` order whose cells hold the points of their spans (the boundary rule).

#![no_main]

use std::collections::BTreeMap;
use std::ops::ControlFlow;

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{CellWalk, Hit, Ray, RayTest, Sphere, WatertightRay};
use slicemask::{Aabb, Grid, Layout, ObjectId, Options};
use slicemask_simd::{AnyKernel, Backend};
use slicemask_std::baseline::UniformGrid;
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::{GrowableMasks, SpatialIndex};

/// A coordinate in quarter-slices of an 8-unit domain (so often on a boundary), or raw
/// bits for hostile values.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Coord {
    Quarter(i8),
    Fine(i16),
    Raw(u32),
}

impl Coord {
    fn value(self) -> f32 {
        match self {
            Coord::Quarter(q) => f32::from(q) * 0.25,
            Coord::Fine(f) => f32::from(f) / 1024.0,
            Coord::Raw(bits) => f32::from_bits(bits),
        }
    }
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum ShapeSpec<const D: usize> {
    Box([Coord; D], [Coord; D]),
    Sphere([Coord; D], u8),
    Tri([[Coord; D]; 3]),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
struct RaySpec<const D: usize> {
    origin: [Coord; D],
    dir: [Coord; D],
    range: Option<(Coord, Coord)>,
}

#[derive(Arbitrary, Debug)]
struct Input<const D: usize> {
    slices: [u8; D],
    domain_hi: [u8; D],
    shapes: Vec<ShapeSpec<D>>,
    rays: Vec<RaySpec<D>>,
    layout: bool,
    summaries: bool,
    curve_ids: bool,
    bounds: bool,
    backend: u8,
}

#[derive(Clone, Copy, Debug)]
enum Shape<const D: usize> {
    Box(Aabb<D>),
    Sphere(Sphere<D>),
    Tri([[f32; 3]; 3]),
}

impl<const D: usize> Shape<D> {
    fn aabb(&self) -> Aabb<D> {
        match self {
            Shape::Box(b) => *b,
            Shape::Sphere(s) => Aabb::new(
                s.center.map(|c| c - s.radius),
                s.center.map(|c| c + s.radius),
            ),
            Shape::Tri(p) => {
                let pick = |v: [f32; 3]| -> [f32; D] { std::array::from_fn(|a| v[a]) };
                Aabb::from_points(pick(p[0]), pick(p[1]))
                    .union(&Aabb::from_points(pick(p[2]), pick(p[2])))
            }
        }
    }

    fn hit(&self, ray: &Ray<D>) -> Option<f32> {
        match self {
            Shape::Box(b) => b.ray_hit(ray),
            Shape::Sphere(s) => s.ray_hit(ray),
            Shape::Tri(p) => {
                let pick = |v: [f32; D]| -> [f32; 3] { std::array::from_fn(|a| v[a]) };
                let r3 = Ray::new(pick(ray.origin()), pick(ray.direction()))
                    .ok()?
                    .with_range(ray.t_min(), ray.t_max())
                    .ok()?;
                let [a, b, c] = *p;
                WatertightRay::new(&r3).hit(a, b, c)
            }
        }
    }
}

fn shape<const D: usize>(spec: &ShapeSpec<D>) -> Option<Shape<D>> {
    let s = match *spec {
        ShapeSpec::Box(a, b) => {
            Shape::Box(Aabb::from_points(a.map(Coord::value), b.map(Coord::value)))
        }
        ShapeSpec::Sphere(c, r) => Shape::Sphere(Sphere {
            center: c.map(Coord::value),
            radius: f32::from(r) / 16.0,
        }),
        ShapeSpec::Tri(p) if D == 3 => {
            let v = |c: [Coord; D]| -> [f32; 3] { std::array::from_fn(|a| c[a].value()) };
            Shape::Tri([v(p[0]), v(p[1]), v(p[2])])
        }
        ShapeSpec::Tri(_) => return None,
    };
    // Boxes that are not finite are insert errors, tested elsewhere; keep the scene valid,
    // but far-away and huge ones are in.
    s.aabb().check().ok().map(|()| s)
}

fn ray<const D: usize>(spec: &RaySpec<D>) -> Option<Ray<D>> {
    let r = Ray::new(spec.origin.map(Coord::value), spec.dir.map(Coord::value)).ok()?;
    match spec.range {
        None => Some(r),
        Some((a, b)) => {
            let (a, b) = (a.value().abs(), b.value().abs());
            r.with_range(a.min(b), a.max(b)).ok()
        }
    }
}

fn brute<const D: usize>(shapes: &[Shape<D>], ray: &Ray<D>) -> (Option<Hit>, Vec<ObjectId>) {
    let mut best = None;
    let mut all = Vec::new();
    for (id, s) in shapes.iter().enumerate() {
        if let Some(t) = s.hit(ray).filter(|&t| ray.accepts(t)) {
            let id = id as ObjectId;
            Hit { id, t }.keep_closer(&mut best);
            all.push(id);
        }
    }
    (best, all)
}

/// The walk's own invariants: cells in `t` order, one axis and one slice per step, each
/// cell of non-zero width holds the midpoint of its span by the boundary rule, at most
/// `1 + Σ (M - 1)` cells of non-zero width and `Π M + Σ (M - 1)` cells in all (where
/// boundaries tie, the walk visits the whole box of tied slices as zero-width cells).
fn check_walk<const D: usize>(grid: &Grid<D>, walk: CellWalk<D>, ray: &Ray<D>) {
    let mut prev: Option<slicemask::ray::RayCell<D>> = None;
    let steps: u64 = grid.slices().iter().map(|&m| u64::from(m) - 1).sum();
    let cells: u64 = grid.slices().iter().map(|&m| u64::from(m)).product();
    let (mut n, mut wide) = (0u64, 0u64);
    for c in walk {
        n += 1;
        assert!(n <= cells + steps, "walk longer than Π M + Σ (M - 1)");
        assert!(c.t_enter <= c.t_exit, "{c:?}");
        if c.t_exit > c.t_enter {
            wide += 1;
            assert!(
                wide <= 1 + steps,
                "more than 1 + Σ (M - 1) cells of non-zero width"
            );
        }
        if let Some(p) = prev {
            assert_eq!(p.t_exit, c.t_enter);
            let diff: u32 = (0..D).map(|a| p.cell[a].abs_diff(c.cell[a])).sum();
            assert_eq!(diff, 1, "{p:?} -> {c:?}");
            assert_eq!(p.cell[c.changed].abs_diff(c.cell[c.changed]), 1, "{c:?}");
        }
        if c.t_exit.is_finite() && c.t_exit - c.t_enter > 1e-3 * (1.0 + c.t_enter.abs()) {
            let mid = ray.at(0.5 * (c.t_enter + c.t_exit));
            if mid.iter().all(|x| x.is_finite()) {
                for a in 0..D {
                    let s = grid.slice_of(a, mid[a]);
                    assert!(s.abs_diff(c.cell[a]) <= 1, "{c:?} mid {mid:?}");
                }
            }
        }
        prev = Some(c);
    }
}

fn run<const D: usize>(input: Input<D>) {
    let slices: [usize; D] = input.slices.map(|m| 1 + usize::from(m % 16));
    let domain = Aabb::new([0.0; D], input.domain_hi.map(|h| 1.0 + f32::from(h % 16)));
    let Ok(grid) = Grid::new(domain, slices) else {
        return;
    };
    let shapes: Vec<Shape<D>> = input.shapes.iter().take(70).filter_map(shape).collect();
    let rays: Vec<Ray<D>> = input.rays.iter().take(16).filter_map(ray).collect();
    if rays.is_empty() {
        return;
    }
    let boxes: Vec<Aabb<D>> = shapes.iter().map(Shape::aabb).collect();
    let layout = if input.layout {
        Layout::PrefixSuffix
    } else {
        Layout::Slices
    };
    let options = Options::PLAIN
        .with_layout(layout)
        .with_summaries(input.summaries)
        .with_curve_ids(input.curve_ids);
    let backends: Vec<Backend> = Backend::available().collect();
    let backend = backends[usize::from(input.backend) % backends.len()];
    let kernel = AnyKernel::new(backend).expect("an available backend");
    let Ok(mut bm) = GrowableMasks::build_empty(grid, boxes.len().max(1), options, kernel) else {
        return;
    };
    bm.build(&boxes).expect("finite boxes build");
    if input.curve_ids {
        bm.reorder(&boxes).expect("reorder of the built boxes");
    }
    let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
    let mut bm_rays = RayMasks::new(bm.as_inner(), &mut summary).expect("sized buffer");
    let scene_bounds = boxes.iter().copied().reduce(|a, b| a.union(&b));
    if input.bounds {
        if let Some(b) = scene_bounds {
            bm_rays = bm_rays.with_object_bounds(b).expect("finite bounds");
        }
    }
    let mut words = vec![0u64; bm_rays.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &bm_rays).expect("sized scratch");
    let mut ss = UniformGrid::new(grid).expect("small grid");
    ss.build(&boxes).expect("finite boxes build");
    let mut ss_rays = GridRays::new(&ss);
    if input.bounds {
        if let Some(b) = scene_bounds {
            ss_rays = ss_rays.with_object_bounds(b).expect("finite bounds");
        }
    }
    let mut ss_scratch = GridScratch::new();
    let test = |id: ObjectId, r: &Ray<D>| shapes.get(id as usize).and_then(|s| s.hit(r));
    for r in &rays {
        check_walk(&grid, CellWalk::new(&grid, r), r);
        if let Some(b) = scene_bounds {
            check_walk(&grid, CellWalk::within(&grid, r, &b), r);
        }
        let (want, mut all) = brute(&shapes, r);
        let mut counts = BTreeMap::<ObjectId, u32>::new();
        let got = bm_rays
            .closest_hit(r, &mut scratch, |id, ray| {
                *counts.entry(id).or_default() += 1;
                test(id, ray)
            })
            .expect("matching scratch");
        assert_eq!(got, want, "BM closest hit of {r:?} on {grid:?}, {shapes:?}");
        assert!(
            counts.values().all(|&n| n == 1),
            "BM tested an object twice"
        );
        let any = bm_rays
            .any_hit(r, &mut scratch, test)
            .expect("matching scratch");
        assert_eq!(any.is_some(), want.is_some(), "BM any hit of {r:?}");
        if let Some(h) = any {
            assert_eq!(test(h.id, r), Some(h.t), "BM any hit is a real hit");
        }
        let mut found = Vec::new();
        let _ = bm_rays
            .for_each_hit(r, &mut scratch, test, |h| {
                found.push(h.id);
                ControlFlow::Continue(())
            })
            .expect("matching scratch");
        found.sort_unstable();
        all.sort_unstable();
        assert_eq!(found, all, "BM all hits of {r:?}");
        let got = ss_rays.closest_hit(r, &mut ss_scratch, test).expect("SS");
        assert_eq!(got, want, "SS closest hit of {r:?}");
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(dims) = u.int_in_range(1u8..=4) else {
        return;
    };
    match dims {
        1 => drop(Input::<1>::arbitrary(&mut u).map(run)),
        2 => drop(Input::<2>::arbitrary(&mut u).map(run)),
        3 => drop(Input::<3>::arbitrary(&mut u).map(run)),
        _ => drop(Input::<4>::arbitrary(&mut u).map(run)),
    }
});
