//! Ray queries: BM ([`RayMasks`]) and SS ([`GridRays`]) against brute force over every
//! object, on random scenes (proptest), on degenerate rays, and on the real meshes.
//!
//! The oracle's answer: the closest hit is the lowest `t`, then the lowest id, over every
//! object whose exact test accepts the ray; any-hit must find a hit iff there is one; the
//! all-hits set equals the set of objects that hit. Every search must test each object at
//! most once per ray.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{Hit, Ray, RayError, RayTest, Sphere, Triangle, WatertightRay};
use slicemask::{Aabb, Error, Grid, Layout, ObjectId, Options};
use slicemask_cli::render::RayScene;
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::scene::read_path;
use slicemask_std::GrowableMasks;
use slicemask_tests::{with_ray_searches, BmRays};

/// A test object: a sphere (circle), a triangle (3D only) or a box.
#[derive(Clone, Copy, Debug)]
enum Shape<const D: usize> {
    Sphere(Sphere<D>),
    Box(Aabb<D>),
    Tri([[f32; D]; 3]),
}

impl<const D: usize> Shape<D> {
    fn aabb(&self) -> Aabb<D> {
        match self {
            Shape::Sphere(s) => Aabb::new(
                s.center.map(|c| c - s.radius),
                s.center.map(|c| c + s.radius),
            ),
            Shape::Box(b) => *b,
            Shape::Tri(p) => Aabb::from_points(p[0], p[1]).union(&Aabb::from_points(p[2], p[2])),
        }
    }

    fn hit(&self, ray: &Ray<D>) -> Option<f32> {
        match self {
            Shape::Sphere(s) => s.ray_hit(ray),
            Shape::Box(b) => b.ray_hit(ray),
            Shape::Tri(p) => {
                // Only built for D = 3.
                let c = |v: [f32; D]| -> [f32; 3] { std::array::from_fn(|a| v[a]) };
                let o = ray.origin();
                let d = ray.direction();
                let r3 = Ray::new(c(o), c(d))
                    .unwrap()
                    .with_range(ray.t_min(), ray.t_max())
                    .unwrap();
                Triangle {
                    corners: [c(p[0]), c(p[1]), c(p[2])],
                }
                .ray_hit(&r3)
            }
        }
    }
}

/// The oracle over all objects.
fn brute<const D: usize>(shapes: &[Shape<D>], ray: &Ray<D>) -> (Option<Hit>, Vec<Hit>) {
    let mut best = None;
    let mut all = Vec::new();
    for (id, s) in shapes.iter().enumerate() {
        if let Some(t) = s.hit(ray).filter(|&t| ray.accepts(t)) {
            let h = Hit {
                id: id as ObjectId,
                t,
            };
            h.keep_closer(&mut best);
            all.push(h);
        }
    }
    (best, all)
}

/// An exact-test closure that also counts the tests per object.
fn counting<'a, const D: usize>(
    shapes: &'a [Shape<D>],
    counts: &'a mut BTreeMap<ObjectId, u32>,
) -> impl FnMut(ObjectId, &Ray<D>) -> Option<f32> + 'a {
    move |id, ray| {
        *counts.entry(id).or_default() += 1;
        shapes[id as usize].hit(ray)
    }
}

fn assert_once(counts: &BTreeMap<ObjectId, u32>, what: &str) {
    if let Some((id, n)) = counts.iter().find(|(_, &n)| n > 1) {
        panic!("{what}: object {id} tested {n} times on one ray");
    }
}

fn sorted(mut hits: Vec<Hit>) -> Vec<(ObjectId, u32)> {
    hits.sort_by_key(|h| h.id);
    hits.into_iter().map(|h| (h.id, h.t.to_bits())).collect()
}

/// Every query of BM and SS on `ray` against the oracle.
fn check_ray<const D: usize>(
    shapes: &[Shape<D>],
    bm: &BmRays<'_, '_, D>,
    scratch: &mut RayScratch<'_>,
    ss: &GridRays<'_, D>,
    ss_scratch: &mut GridScratch,
    ray: &Ray<D>,
) {
    let (want, all) = brute(shapes, ray);
    let mut counts = BTreeMap::new();
    let got = bm
        .closest_hit(ray, scratch, counting(shapes, &mut counts))
        .unwrap();
    assert_eq!(got, want, "BM closest hit of {ray:?}");
    assert_once(&counts, "BM closest");
    counts.clear();
    let got = ss
        .closest_hit(ray, ss_scratch, counting(shapes, &mut counts))
        .unwrap();
    assert_eq!(got, want, "SS closest hit of {ray:?}");
    assert_once(&counts, "SS closest");

    counts.clear();
    let any = bm
        .any_hit(ray, scratch, counting(shapes, &mut counts))
        .unwrap();
    assert_eq!(any.is_some(), want.is_some(), "BM any-hit of {ray:?}");
    if let Some(h) = any {
        assert_eq!(shapes[h.id as usize].hit(ray), Some(h.t));
    }
    assert_once(&counts, "BM any");
    let any = ss
        .any_hit(ray, ss_scratch, |id, r| shapes[id as usize].hit(r))
        .unwrap();
    assert_eq!(any.is_some(), want.is_some(), "SS any-hit of {ray:?}");

    let want_all = sorted(all);
    assert_eq!(
        sorted(bm_all(bm, scratch, shapes, ray)),
        want_all,
        "BM all hits of {ray:?}"
    );
    assert_eq!(
        sorted(ss_all(ss, ss_scratch, shapes, ray)),
        want_all,
        "SS all hits of {ray:?}"
    );
}

fn bm_all<const D: usize>(
    bm: &BmRays<'_, '_, D>,
    scratch: &mut RayScratch<'_>,
    shapes: &[Shape<D>],
    ray: &Ray<D>,
) -> Vec<Hit> {
    let mut out = Vec::new();
    let mut counts = BTreeMap::new();
    let _ = bm
        .for_each_hit(ray, scratch, counting(shapes, &mut counts), |h| {
            out.push(h);
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_once(&counts, "BM all");
    out
}

fn ss_all<const D: usize>(
    ss: &GridRays<'_, D>,
    scratch: &mut GridScratch,
    shapes: &[Shape<D>],
    ray: &Ray<D>,
) -> Vec<Hit> {
    let mut out = Vec::new();
    let mut counts = BTreeMap::new();
    let _ = ss
        .for_each_hit(ray, scratch, counting(shapes, &mut counts), |h| {
            out.push(h);
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_once(&counts, "SS all");
    out
}

/// Every index option the ray queries must handle: plain, prefix/suffix, summaries, and
/// curve ids (mask bits are then slots, not ids).
fn all_options() -> [Options; 4] {
    [
        Options::PLAIN,
        Options::PLAIN.with_layout(Layout::PrefixSuffix),
        Options::PLAIN.with_summaries(true).with_curve_ids(true),
        Options::PLAIN
            .with_layout(Layout::PrefixSuffix)
            .with_curve_ids(true),
    ]
}

/// Builds BM (with `capacity` slots) in every layout and SS over `shapes` and checks every
/// ray.
fn check_scene<const D: usize>(
    grid: Grid<D>,
    shapes: &[Shape<D>],
    rays: &[Ray<D>],
    capacity: usize,
) -> (u64, u64) {
    let mut out = (0, 0);
    for options in all_options() {
        out = check_scene_with(grid, shapes, rays, capacity, options);
    }
    out
}

fn check_scene_with<const D: usize>(
    grid: Grid<D>,
    shapes: &[Shape<D>],
    rays: &[Ray<D>],
    capacity: usize,
    options: Options,
) -> (u64, u64) {
    let boxes: Vec<Aabb<D>> = shapes.iter().map(Shape::aabb).collect();
    let capacity = capacity.max(boxes.len());
    with_ray_searches(
        grid,
        &boxes,
        capacity,
        options,
        |bm_rays, scratch, ss_rays, ss_scratch| {
            for ray in rays {
                check_ray(shapes, bm_rays, scratch, ss_rays, ss_scratch, ray);
            }
            let s = scratch.stats();
            (s.cells, s.candidates)
        },
    )
}

// ---- strategies ------------------------------------------------------------------------

/// A coordinate in `[0, 8]`, often on the integer lattice (grid boundaries for M = 8).
fn coord() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        2 => 0.0f32..8.0,
        1 => (0u32..=8).prop_map(|i| i as f32),
    ]
}

fn point<const D: usize>() -> impl Strategy<Value = [f32; D]> + Clone {
    proptest::array::uniform(coord()).prop_map(|a: [f32; D]| a)
}

fn shape3() -> impl Strategy<Value = Shape<3>> {
    prop_oneof![
        (point::<3>(), 0.05f32..1.5)
            .prop_map(|(center, radius)| Shape::Sphere(Sphere { center, radius })),
        (point::<3>(), point::<3>()).prop_map(|(a, b)| Shape::Box(Aabb::from_points(a, b))),
        (point::<3>(), -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0).prop_map(|(a, x, y, z)| {
            Shape::Tri([
                a,
                [a[0] + 2.0 * x, a[1] + y, a[2]],
                [a[0], a[1] + 2.0 * y, a[2] + 3.0 * z],
            ])
        }),
    ]
}

fn shape2() -> impl Strategy<Value = Shape<2>> {
    prop_oneof![
        (point::<2>(), 0.05f32..1.5)
            .prop_map(|(center, radius)| Shape::Sphere(Sphere { center, radius })),
        (point::<2>(), point::<2>()).prop_map(|(a, b)| Shape::Box(Aabb::from_points(a, b))),
    ]
}

/// A direction component: often exactly zero or ±1 (axis-parallel and diagonal rays).
fn component() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        1 => Just(0.0f32),
        1 => prop_oneof![Just(1.0f32), Just(-1.0f32)],
        3 => -1.0f32..1.0,
    ]
}

fn ray<const D: usize>() -> impl Strategy<Value = Ray<D>> {
    (
        proptest::array::uniform(prop_oneof![coord(), -4.0f32..12.0]),
        proptest::array::uniform(component()),
    )
        .prop_filter_map("zero direction", |(o, d): ([f32; D], [f32; D])| {
            Ray::new(o, d).ok()
        })
}

fn domain_grid<const D: usize>(slices: [usize; D]) -> Grid<D> {
    Grid::new(Aabb::new([-3.5; D], [11.5; D]), slices).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_3d_scenes(
        slices in proptest::array::uniform3(1usize..14),
        shapes in proptest::collection::vec(shape3(), 0..160),
        rays in proptest::collection::vec(ray::<3>(), 1..24),
    ) {
        check_scene(domain_grid(slices), &shapes, &rays, 0);
    }

    #[test]
    fn random_2d_scenes(
        slices in proptest::array::uniform2(1usize..20),
        shapes in proptest::collection::vec(shape2(), 0..200),
        rays in proptest::collection::vec(ray::<2>(), 1..24),
    ) {
        check_scene(domain_grid(slices), &shapes, &rays, 0);
    }

    /// The domain covers only the middle of the scene: objects stick out of it or lie
    /// wholly outside, rays start and run outside it. Answers must still be exact.
    #[test]
    fn objects_outside_a_small_domain(
        slices in proptest::array::uniform3(1usize..10),
        shapes in proptest::collection::vec(shape3(), 0..120),
        rays in proptest::collection::vec(ray::<3>(), 1..24),
    ) {
        let grid = Grid::new(Aabb::new([2.0; 3], [6.0; 3]), slices).unwrap();
        check_scene(grid, &shapes, &rays, 0);
    }

    #[test]
    fn ranges_and_lattice_grids(
        shapes in proptest::collection::vec(shape3(), 1..80),
        rays in proptest::collection::vec(ray::<3>(), 1..16),
        t_min in 0.0f32..3.0,
        len in 0.0f32..6.0,
    ) {
        // M = 8 over [0, 8]: every integer coordinate is a grid boundary.
        let grid = Grid::uniform(Aabb::new([0.0; 3], [8.0; 3]), 8).unwrap();
        let shapes: Vec<Shape<3>> = shapes
            .into_iter()
            .filter(|s| grid.cover(&s.aabb()).is_ok())
            .collect();
        let rays: Vec<Ray<3>> = rays
            .into_iter()
            .map(|r| r.with_range(t_min, t_min + len).unwrap())
            .collect();
        // Objects partly outside the domain are clipped to it: keep only what lies inside.
        let inside: Vec<Shape<3>> = shapes
            .into_iter()
            .filter(|s| {
                let b = s.aabb();
                (0..3).all(|a| b.lo[a] >= 0.0 && b.hi[a] <= 8.0)
            })
            .collect();
        check_scene(grid, &inside, &rays, 0);
    }
}

/// Unit cells as boxes on an exact lattice, and rays along grid lines, through edges and
/// corners, from inside and outside, with zero components.
#[test]
fn degenerate_rays_on_a_lattice() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [4.0; 3]), 4).unwrap();
    let mut shapes = Vec::new();
    for (i, j, k) in [
        (0, 0, 0),
        (1, 1, 1),
        (2, 2, 2),
        (3, 3, 3),
        (3, 0, 2),
        (1, 3, 0),
    ] {
        let lo = [i as f32, j as f32, k as f32];
        shapes.push(Shape::Box(Aabb::new(lo, lo.map(|x| x + 1.0))));
    }
    // A box that is a single lattice point, a flat square on a grid plane, a segment on
    // a grid edge.
    shapes.push(Shape::Box(Aabb::new([2.0; 3], [2.0; 3])));
    shapes.push(Shape::Box(Aabb::new([1.0, 2.0, 1.0], [3.0, 2.0, 3.0])));
    shapes.push(Shape::Box(Aabb::new([0.0, 1.0, 3.0], [4.0, 1.0, 3.0])));
    shapes.push(Shape::Sphere(Sphere {
        center: [2.0, 2.0, 0.0],
        radius: 0.5,
    }));
    let r = |o: [f32; 3], d: [f32; 3]| Ray::new(o, d).unwrap();
    let mut rays = vec![
        // the main diagonal, up and down, from outside and from inside
        r([-1.0; 3], [1.0; 3]),
        r([5.0; 3], [-1.0; 3]),
        r([2.0; 3], [1.0; 3]),
        r([2.0; 3], [-1.0; 3]),
        // through edges and corners with mixed signs
        r([0.0, 4.0, 2.0], [1.0, -1.0, 0.0]),
        r([4.0, 0.0, 0.0], [-1.0, 1.0, 1.0]),
        r([-1.0, 5.0, -1.0], [1.0, -1.0, 1.0]),
        // along grid lines and planes
        r([-3.0, 1.0, 1.0], [1.0, 0.0, 0.0]),
        r([2.0, -3.0, 2.0], [0.0, 1.0, 0.0]),
        r([1.0, 2.0, 9.0], [0.0, 0.0, -1.0]),
        r([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        r([4.0, 4.0, 4.0], [-1.0, 0.0, 0.0]),
        // on the domain's faces, and missing it
        r([0.0, 2.0, -1.0], [0.0, 0.0, 1.0]),
        r([-1.0, 4.0, 4.0], [1.0, 0.0, 0.0]),
        r([-1.0, 4.5, 2.0], [1.0, 0.0, 0.0]),
        r([-1.0, -1.0, -1.0], [-1.0, 0.5, 0.0]),
        r([5.0, 2.0, 2.0], [1.0, 0.0, 0.0]),
        // tiny components
        r([-1.0, 2.0, 2.0], [1.0, 1e-30, -1e-30]),
        r([2.5, 2.5, 2.5], [0.0, 1e-7, 0.0]),
    ];
    // every lattice-to-lattice ray through the domain's corner points
    for o in [[0.0f32, 0.0, 0.0], [4.0, 0.0, 4.0], [2.0, 4.0, 1.0]] {
        for d in [
            [1.0f32, 1.0, 0.0],
            [1.0, -1.0, 1.0],
            [0.0, 1.0, -1.0],
            [-1.0, 2.0, 1.0],
        ] {
            rays.push(r(o, d));
        }
    }
    check_scene(grid, &shapes, &rays, 0);
    // the same with the ids moved past the first word and the first level-2 word
    let mut padded: Vec<Shape<3>> = (0..270_000)
        .map(|i| {
            let x = (i % 97) as f32 * 0.001;
            Shape::Box(Aabb::new([3.9 + x, 0.0, 3.9], [3.9 + x, 0.0, 3.9]))
        })
        .collect();
    padded.extend(shapes.iter().copied());
    let (cells, _) = check_scene_with(grid, &padded, &rays[..8], 0, Options::PLAIN);
    assert!(cells > 0);
}

#[test]
fn bad_rays_and_buffers_are_errors() {
    assert_eq!(
        Ray::new([0.0; 3], [0.0, f32::NAN, 0.0]),
        Err(RayError::NonFiniteDirection { axis: 1 })
    );
    assert_eq!(Ray::new([0.0; 3], [0.0; 3]), Err(RayError::ZeroDirection));
    assert_eq!(
        Ray::new([f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0]),
        Err(RayError::NonFiniteOrigin { axis: 0 })
    );
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 4).unwrap();
    let mut bm = GrowableMasks::with_capacity(grid, 200).unwrap();
    bm.build(&[Aabb::new([0.1; 3], [0.2; 3])]).unwrap();
    let need = RayMasks::words_needed(bm.as_inner());
    let mut small = vec![0u64; need - 1];
    assert!(matches!(
        RayMasks::new(bm.as_inner(), &mut small),
        Err(Error::BufferSize { .. })
    ));
    let mut summary = vec![0u64; need];
    let rays = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
    let mut words = vec![0u64; rays.scratch_words() + 1];
    assert!(matches!(
        RayScratch::new(&mut words, &rays),
        Err(Error::BufferSize { .. })
    ));
    // a scratch shaped for another index is refused at query time
    let mut other = vec![0u64; RayScratch::words_needed(3, 1)];
    let mut wrong = RayScratch::with_shape(&mut other, 3, 1).unwrap();
    let ray = Ray::new([0.0; 3], [1.0; 3]).unwrap();
    assert!(matches!(
        rays.closest_hit(&ray, &mut wrong, |_, _| Some(0.0)),
        Err(Error::BufferSize { .. })
    ));
}

#[test]
fn ties_go_to_the_lowest_id() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [4.0; 3]), 4).unwrap();
    let tri = Shape::Tri([[0.5, 0.5, 2.0], [3.5, 0.5, 2.0], [0.5, 3.5, 2.0]]);
    let far = Shape::Box(Aabb::new([0.0; 3], [4.0, 4.0, 0.5]));
    // ids 0 and 2 are the same triangle; 1 is a box behind it
    let shapes = [tri, far, tri];
    let rays = [
        Ray::new([1.0, 1.0, 4.0], [0.0, 0.0, -1.0]).unwrap(),
        Ray::new([1.0, 1.0, -1.0], [0.0, 0.1, 1.0]).unwrap(),
    ];
    check_scene(grid, &shapes, &rays, 0);
    let (best, _) = brute(&shapes, &rays[0]);
    assert_eq!(best.map(|h| h.id), Some(0));
}

// ---- the real meshes --------------------------------------------------------------------

/// A mesh of the shared data folder, which CI always has: a missing file fails the test
/// (naming the path) rather than letting it pass without checking anything.
fn mesh(rel: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/meshes")
        .join(rel);
    assert!(
        path.is_file(),
        "required test data missing: {} (put the shared data folder at ../shared/data)",
        path.display()
    );
    path
}

#[test]
fn real_meshes_match_brute_force() {
    for (rel, size) in [("dragon_vrip_res4.ply.gz", 24), ("bunny-3674.obj", 32)] {
        let path = mesh(rel);
        let scene = read_path(&path).unwrap();
        let rs = RayScene::new(&scene.primitives, None).unwrap();
        let bm = rs.build_bm().unwrap();
        let ss = rs.build_ss().unwrap();
        let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
        let rays = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
        let mut words = vec![0u64; rays.scratch_words()];
        let mut scratch = RayScratch::new(&mut words, &rays).unwrap();
        let ss_rays = GridRays::new(&ss);
        let mut ss_scratch = GridScratch::new();
        let cam = rs.framing_camera([size, size]);
        let view = slicemask_cli::render::View::new(&cam, size, size).unwrap();
        // Camera rays, and rays from the centre of the model outwards (starting inside).
        let mut all_rays: Vec<Ray<3>> = (0..size * size)
            .map(|i| view.ray(i % size, i / size))
            .collect();
        let c = rs.grid.domain().center();
        for i in 0..200u32 {
            let a = i as f32 * 0.61803;
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / 200.0;
            let r = (1.0 - z * z).sqrt();
            all_rays.push(
                Ray::new(
                    c,
                    [
                        r * (a * std::f32::consts::TAU).cos(),
                        z,
                        r * (a * std::f32::consts::TAU).sin(),
                    ],
                )
                .unwrap(),
            );
        }
        let mut hits = 0;
        for ray in &all_rays {
            let wt = WatertightRay::new(ray);
            let test = |id: ObjectId, r: &Ray<3>| rs.hit(id, r, &wt);
            let mut want = None;
            for id in 0..rs.len() as ObjectId {
                if let Some(t) = test(id, ray) {
                    Hit { id, t }.keep_closer(&mut want);
                }
            }
            let mut counts: BTreeMap<ObjectId, u32> = BTreeMap::new();
            let got = rays
                .closest_hit(ray, &mut scratch, |id, r| {
                    *counts.entry(id).or_default() += 1;
                    test(id, r)
                })
                .unwrap();
            assert_eq!(got, want, "{rel}: BM closest hit of {ray:?}");
            assert_once(&counts, rel);
            let got = ss_rays.closest_hit(ray, &mut ss_scratch, test).unwrap();
            assert_eq!(got, want, "{rel}: SS closest hit of {ray:?}");
            let any = rays.any_hit(ray, &mut scratch, test).unwrap();
            assert_eq!(any.is_some(), want.is_some(), "{rel}: any-hit of {ray:?}");
            hits += usize::from(want.is_some());
        }
        let s = scratch.stats();
        println!(
            "{rel}: {} rays, {hits} hit; BM {:.1} cells and {:.1} candidates per query",
            all_rays.len(),
            s.cells as f64 / s.rays as f64,
            s.candidates as f64 / s.rays as f64
        );
        assert!(
            hits > all_rays.len() / 10,
            "{rel}: the camera should see the model"
        );
    }
}
