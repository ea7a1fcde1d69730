//! Hostile and edge-case input, one test per finding of issue 15 (1–9), each written from
//! the reproducer before the fix: wrong answers at the domain's edges, NaN boxes,
//! subnormal rays, and sizes that overflowed or aborted. Every answer is compared with the
//! exact test over every object (brute force); every bad size must be a typed error.

use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{CellWalk, Hit, Ray, RayTest, WatertightRay};
use slicemask::storage::BufferStorage;
use slicemask::{Aabb, BinaryMasks, Error, Grid, Layout, ObjectId, Options};
use slicemask_std::baseline::{ResidencyMasks, UniformGrid};
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::GrowableMasks;
use slicemask_std::SpatialIndex;
use slicemask_tests::with_ray_searches;

/// The nearest hit over every box by the exact slab test (lowest `t`, then lowest id).
fn brute_closest<const D: usize>(boxes: &[Aabb<D>], ray: &Ray<D>) -> Option<Hit> {
    let mut best = None;
    for (id, b) in boxes.iter().enumerate() {
        if let Some(t) = b.ray_hit(ray).filter(|&t| ray.accepts(t)) {
            Hit {
                id: id as ObjectId,
                t,
            }
            .keep_closer(&mut best);
        }
    }
    best
}

/// BM's and SS's closest hit and any-hit on `ray` over `boxes`, against brute force.
fn check_box_ray<const D: usize>(grid: Grid<D>, boxes: &[Aabb<D>], ray: &Ray<D>) {
    let want = brute_closest(boxes, ray);
    let test = |id: ObjectId, r: &Ray<D>| boxes.get(id as usize).and_then(|b| b.ray_hit(r));
    for layout in [Layout::Slices, Layout::PrefixSuffix] {
        let options = Options::PLAIN.with_layout(layout);
        let mut bm = GrowableMasks::with_options(grid, boxes.len().max(1), options).unwrap();
        bm.build(boxes).unwrap();
        let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
        let rays = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
        let mut words = vec![0u64; rays.scratch_words()];
        let mut scratch = RayScratch::new(&mut words, &rays).unwrap();
        let got = rays.closest_hit(ray, &mut scratch, test).unwrap();
        assert_eq!(got, want, "BM {layout:?} closest hit of {ray:?}");
        let any = rays.any_hit(ray, &mut scratch, test).unwrap();
        assert_eq!(
            any.is_some(),
            want.is_some(),
            "BM {layout:?} any hit of {ray:?}"
        );
    }
    let mut ss = UniformGrid::new(grid).unwrap();
    ss.build(boxes).unwrap();
    let ss_rays = GridRays::new(&ss);
    let mut ss_scratch = GridScratch::new();
    let got = ss_rays.closest_hit(ray, &mut ss_scratch, test).unwrap();
    assert_eq!(got, want, "SS closest hit of {ray:?}");
    let any = ss_rays.any_hit(ray, &mut ss_scratch, test).unwrap();
    assert_eq!(any.is_some(), want.is_some(), "SS any hit of {ray:?}");
}

// ---- 1. the walk and ties at the last slice ------------------------------------------

#[test]
fn walk_keeps_the_exit_cell_when_two_axes_tie_at_the_last_slice_3d() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).unwrap();
    let boxes = [Aabb::new([0.9, 0.9, 0.5], [1.0, 1.0, 0.75])];
    let ray = Ray::new([0.875, 0.875, 0.0], [0.5, 0.5, 2.0]).unwrap();
    assert_eq!(boxes[0].ray_hit(&ray), Some(0.25), "the exact answer");
    // The point at t = 0.25 is (1, 1, 0.5): cell (7, 7, 4) by the boundary rule.
    assert!(
        CellWalk::new(&grid, &ray).any(|c| c.cell == [7, 7, 4]),
        "the walk skips the cell of the exit point"
    );
    check_box_ray(grid, &boxes, &ray);
}

#[test]
fn walk_keeps_the_exit_cell_when_two_axes_tie_at_the_last_slice_2d() {
    let grid = Grid::uniform(Aabb::new([0.0; 2], [1.0; 2]), 4).unwrap();
    let boxes = [Aabb::new([0.9, 0.5], [1.0, 0.7])];
    let ray = Ray::new([0.75, 0.25], [1.0, 1.0]).unwrap();
    assert_eq!(boxes[0].ray_hit(&ray), Some(0.25), "the exact answer");
    check_box_ray(grid, &boxes, &ray);
}

// ---- 2. rays touching the domain along an edge ---------------------------------------

/// The twelve triangles of the unit cube.
fn cube_triangles() -> Vec<[[f32; 3]; 3]> {
    let corner = |i: usize| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32];
    let faces = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    faces
        .iter()
        .flat_map(|f| {
            [
                [corner(f[0]), corner(f[1]), corner(f[2])],
                [corner(f[0]), corner(f[2]), corner(f[3])],
            ]
        })
        .collect()
}

/// Direction components for the edge-touching rays: `a` with an inexact reciprocal, `b`
/// an odd multiple of 1/1024 (so `1 - b` is exact).
fn edge_ray_parameters(i: u32) -> (f32, f32) {
    (0.01 + i as f32 * 0.0137, (1 + 2 * (i % 37)) as f32 / 1024.0)
}

#[test]
fn clip_keeps_rays_touching_a_box_along_an_edge() {
    let cube = Aabb::new([0.0; 3], [1.0; 3]);
    // Rays touching the edge x = 0, z = 1 at y = 0.5 from outside, at t = 1 exactly:
    // they come from x < 0 and leave to z > 1. 1 - b is exact in f32 and a / a = 1, so the
    // touching interval has width zero in exact arithmetic.
    let mut misses = Vec::new();
    for i in 1..400 {
        let (a, b) = edge_ray_parameters(i);
        let ray = Ray::new([-a, 0.5, 1.0 - b], [a, 0.0, b]).unwrap();
        if ray.clip(&cube).is_none() {
            misses.push((a, b));
        }
    }
    assert!(
        misses.is_empty(),
        "clip lost edge-touching rays: {misses:?}"
    );
}

#[test]
fn rays_touching_the_scene_bounds_along_an_edge_find_the_watertight_hit() {
    let tris = cube_triangles();
    let boxes: Vec<Aabb<3>> = tris
        .iter()
        .map(|t| Aabb::from_points(t[0], t[1]).union(&Aabb::from_points(t[2], t[2])))
        .collect();
    // The scene bounds are the domain.
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 4).unwrap();
    let capacity = tris.len();
    let hits = with_ray_searches(
        grid,
        &boxes,
        capacity,
        Options::PLAIN,
        |rays, scratch, ss_rays, ss_scratch| {
            let mut hits = 0;
            for i in 1..400 {
                let (a, b) = edge_ray_parameters(i);
                let ray = Ray::new([-a, 0.5, 1.0 - b], [a, 0.0, b]).unwrap();
                let w = WatertightRay::new(&ray);
                let test = |id: ObjectId, _: &Ray<3>| {
                    let [p, q, r] = tris[id as usize];
                    w.hit(p, q, r)
                };
                let mut want = None;
                for id in 0..tris.len() as ObjectId {
                    if let Some(t) = test(id, &ray) {
                        Hit { id, t }.keep_closer(&mut want);
                    }
                }
                hits += usize::from(want.is_some());
                let got = rays.closest_hit(&ray, scratch, test).unwrap();
                assert_eq!(got, want, "BM on {ray:?}");
                let got = ss_rays.closest_hit(&ray, ss_scratch, test).unwrap();
                assert_eq!(got, want, "SS on {ray:?}");
            }
            hits
        },
    );
    assert!(
        hits > 0,
        "the watertight test hits the edge on some of these rays"
    );
}

// ---- 3. objects and queries partly or wholly outside the domain -----------------------

#[test]
fn boxes_outside_the_domain_get_exact_answers() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).unwrap();
    let boxes = [
        Aabb::new([0.9; 3], [1.5; 3]),
        Aabb::new([2.0; 3], [3.0; 3]),
        Aabb::new([-2.0, 0.2, 0.2], [-1.0, 0.3, 0.3]),
        Aabb::new([0.1; 3], [0.2; 3]),
    ];
    let mut bm = GrowableMasks::with_capacity(grid, boxes.len()).unwrap();
    bm.build(&boxes).unwrap();
    let queries = [
        Aabb::new([1.2; 3], [1.3; 3]),
        Aabb::new([2.5; 3], [4.0; 3]),
        Aabb::new([1.6; 3], [1.9; 3]),
        Aabb::new([-5.0; 3], [5.0; 3]),
        Aabb::new([-1.5, 0.25, 0.25], [-1.2, 0.26, 0.26]),
        Aabb::new([-9.0; 3], [-8.0; 3]),
    ];
    for q in &queries {
        let want: Vec<ObjectId> = (0..boxes.len() as ObjectId)
            .filter(|&id| boxes[id as usize].intersects(q))
            .collect();
        let candidates = bm.overlapping(q).expect("queries outside the domain clamp");
        let n = candidates.count();
        let mut got: Vec<ObjectId> = candidates.exact(&boxes[..]).iter().collect();
        got.sort_unstable();
        assert_eq!(got, want, "exact answer of {q:?}");
        // Candidates are a superset of the exact answer.
        assert!(n >= want.len(), "{q:?}: {n} candidates");
    }
}

#[test]
fn rays_find_objects_sticking_out_of_the_domain() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).unwrap();
    let boxes = [Aabb::new([0.9; 3], [1.5; 3]), Aabb::new([2.0; 3], [3.0; 3])];
    // Down the z axis from above the object: the hit at t = 1.5 is outside the domain.
    let ray = Ray::new([1.2, 1.2, 3.0], [0.0, 0.0, -1.0])
        .unwrap()
        .with_range(0.0, 1.8)
        .unwrap();
    assert_eq!(boxes[0].ray_hit(&ray), Some(1.5));
    check_box_ray(grid, &boxes, &ray);
    // From very far away (found by the rays fuzz target): the walk's first cell at the
    // clipped start must come from the boundary distances, not from `o + t·d`.
    let far = Ray::new([0.75, 2.5e30], [0.0, -0.75]).unwrap();
    let grid2 = Grid::uniform(Aabb::new([0.0; 2], [16.0; 2]), 8).unwrap();
    let boxes2 = [
        Aabb::new([0.5, 9.0], [1.0, 10.0]),
        Aabb::new([0.5, 1.0], [1.0, 2.0]),
    ];
    check_box_ray(grid2, &boxes2, &far);
    let walk = CellWalk::within(&grid2, &far, &grid2.domain().union(&boxes2[0]));
    assert_eq!(walk.map(|c| c.cell).next(), Some([0, 7]));
    // Wholly outside, and from inside the domain outwards.
    let ray = Ray::new([0.5; 3], [1.0; 3]).unwrap();
    check_box_ray(grid, &boxes[1..], &ray);
    let ray = Ray::new([2.5, 2.5, -7.0], [0.0, 0.0, 1.0]).unwrap();
    check_box_ray(grid, &boxes, &ray);
}

// ---- 4. NaN in box constructors --------------------------------------------------------

#[test]
fn nan_survives_from_points_and_union_so_insert_rejects_it() {
    let grid = Grid::uniform(Aabb::new([0.0; 2], [1.0; 2]), 4).unwrap();
    let mut bm = GrowableMasks::with_capacity(grid, 64).unwrap();
    let finite = Aabb::new([0.1; 2], [0.2; 2]);
    for nan_box in [
        Aabb::from_points([f32::NAN, 0.1], [0.5, 0.5]),
        Aabb::from_points([0.1, 0.1], [0.5, f32::NAN]),
        finite.union(&Aabb::new([0.3, f32::NAN], [0.4, 0.4])),
        Aabb::new([f32::NAN, 0.3], [0.4, 0.4]).union(&finite),
    ] {
        assert!(
            nan_box.lo.iter().chain(&nan_box.hi).any(|c| c.is_nan()),
            "NaN dropped: {nan_box:?}"
        );
        assert!(matches!(bm.insert(&nan_box), Err(Error::NonFinite { .. })));
    }
    assert!(bm.is_empty());
}

// ---- 5. subnormal directions -----------------------------------------------------------

#[test]
fn subnormal_directions_walk_from_the_right_cell() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).unwrap();
    let tiny = 5e-39f32;
    assert!(tiny.is_subnormal());
    let ray = Ray::new([0.45, 0.55, 0.55], [tiny, 0.0, 0.0]).unwrap();
    let first = CellWalk::new(&grid, &ray)
        .next()
        .expect("the origin is inside");
    assert_eq!(first.cell, [3, 4, 4]);
    let boxes = [
        Aabb::new([0.5, 0.5, 0.5], [0.6, 0.6, 0.6]),
        Aabb::new([0.0; 3], [0.1; 3]),
    ];
    check_box_ray(grid, &boxes, &ray);
    // A reciprocal past f32's range, from outside the domain: the walk used to start at
    // t = ∞, where the axes without motion became NaN and so slice 0.
    let tinier = 1e-40f32;
    assert!((1.0 / tinier).is_infinite());
    let ray = Ray::new([-1e-38, 0.55, 0.55], [tinier, 0.0, 0.0]).unwrap();
    let boxes_x0 = [
        Aabb::new([0.0, 0.5, 0.5], [0.1, 0.6, 0.6]),
        Aabb::new([0.0, 0.0, 0.0], [0.1, 0.1, 0.1]),
    ];
    let want = boxes_x0[0]
        .ray_hit(&ray)
        .expect("the ray meets the first box");
    assert!((want - 100.0).abs() < 1e-3, "t = {want}");
    check_box_ray(grid, &boxes_x0, &ray);
    // Subnormal on one axis, normal on the others.
    let ray = Ray::new([0.45, 0.05, 0.55], [-tiny, 1.0, 0.0]).unwrap();
    check_box_ray(grid, &boxes, &ray);
}

// ---- 6. cell counts of 2^64 and more ---------------------------------------------------

#[test]
fn cell_counts_do_not_overflow() {
    let grid = Grid::uniform(Aabb::new([0.0; 8], [1.0; 8]), 256).unwrap();
    assert_eq!(grid.checked_cell_count(), None, "256^8 = 2^64");
    assert_eq!(grid.cell_count(), u64::MAX, "saturates");
    let small = Grid::uniform(Aabb::new([0.0; 8], [1.0; 8]), 255).unwrap();
    assert_eq!(small.checked_cell_count(), Some(255u64.pow(8)));
    let all = grid.cover(&Aabb::new([0.0; 8], [1.0; 8])).unwrap();
    assert_eq!(all.checked_cell_count(), None);
    assert_eq!(all.cell_count(), u64::MAX);
    // An inverted public range holds no cell.
    let inverted = slicemask::CellRange {
        lo: [3, 0],
        hi: [1, 0],
    };
    assert_eq!(inverted.cell_count(), 0);
    assert_eq!(inverted.checked_cell_count(), Some(0));
    assert_eq!(inverted.cells().count(), 0);
}

#[test]
fn memory_report_on_a_huge_grid_is_finite() {
    let grid = Grid::uniform(Aabb::new([0.0; 8], [1.0; 8]), 256).unwrap();
    let mut bm = GrowableMasks::with_capacity(grid, 64).unwrap();
    bm.insert(&Aabb::new([0.1; 8], [0.2; 8])).unwrap();
    let r = bm.memory_report();
    assert_eq!(r.cells, u64::MAX);
    assert!(r.objects_per_cell().is_finite(), "{r:?}");
}

/// Found by hostile_input (30-minute run): two objects that each cover every one of 2^64
/// cells overflowed the sum of covered cells (a panic in debug, a wrong ratio in release).
#[test]
fn memory_report_sums_saturated_cell_counts_without_overflow() {
    let grid = Grid::uniform(Aabb::new([0.0; 8], [1.0; 8]), 256).unwrap();
    let mut bm = GrowableMasks::with_capacity(grid, 64).unwrap();
    for _ in 0..2 {
        bm.insert(&Aabb::new([0.0; 8], [1.0; 8])).unwrap();
    }
    let r = bm.memory_report();
    assert_eq!(r.objects, 2);
    // Every covered cell count saturates at u64::MAX, and so does their sum.
    assert_eq!(r.objects_per_cell(), 1.0, "{r:?}");
}

#[test]
fn ss_and_rm_refuse_grids_memory_cannot_hold() {
    let huge = Grid::uniform(Aabb::new([0.0; 8], [1.0; 8]), 256).unwrap();
    assert!(matches!(UniformGrid::new(huge), Err(Error::TooManyCells)));
    assert!(matches!(
        ResidencyMasks::new(huge),
        Err(Error::TooManyCells)
    ));
    // 65536^3 = 2^48 cells: counted, but SS cannot allocate a list per cell.
    let big = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 65536).unwrap();
    assert!(matches!(
        UniformGrid::new(big),
        Err(Error::AllocationFailed { .. })
    ));
    // RM allocates a 2^42-word row per object on insert: refused, index unchanged.
    let mut rm = ResidencyMasks::new(big).unwrap();
    assert!(matches!(
        rm.insert(&Aabb::new([0.1; 3], [0.2; 3])),
        Err(Error::AllocationFailed { .. })
    ));
    assert_eq!(rm.len(), 0);
}

// ---- 7. garbage prefix/suffix storage --------------------------------------------------

#[test]
fn garbage_prefix_suffix_storage_never_gives_inverted_ranges() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 8).unwrap();
    let options = Options::PLAIN.with_layout(Layout::PrefixSuffix);
    let shape = options.shape(&grid, 64);
    for pattern in [0u64, !0, 0x5555_5555_5555_5555, 0x0f0f_0f0f_0f0f_0f0f] {
        let mut buf = vec![pattern; shape.words()];
        buf[0] = !0; // every slot live
        let storage = BufferStorage::with_shape(&mut buf, shape).unwrap();
        let Ok(bm) = BinaryMasks::open(grid, storage, options) else {
            continue;
        };
        let _ = bm.validate();
        for id in bm.ids().collect::<Vec<_>>() {
            if let Ok(r) = bm.cells_of(id) {
                assert!((0..3).all(|a| r.lo[a] <= r.hi[a]), "{pattern:#x}: {r:?}");
            }
        }
        let report = bm.memory_report();
        assert!(report.objects_per_cell().is_finite());
    }
}

// ---- 8. scratch sizes ------------------------------------------------------------------

#[test]
fn scratch_sizes_saturate_and_are_refused() {
    assert_eq!(RayScratch::words_needed(usize::MAX, 1), usize::MAX);
    assert_eq!(RayScratch::words_needed(3, usize::MAX), usize::MAX);
    let mut buf = vec![0u64; 8];
    assert!(matches!(
        RayScratch::with_shape(&mut buf, usize::MAX, 1),
        Err(Error::BufferSize { .. })
    ));
    assert!(matches!(
        RayScratch::with_shape(&mut buf, 1, usize::MAX),
        Err(Error::BufferSize { .. })
    ));
}

// ---- 9. allocations of user-given sizes ------------------------------------------------

#[test]
fn huge_capacities_are_typed_errors_not_aborts() {
    let grid = Grid::uniform(Aabb::new([0.0; 3], [1.0; 3]), 64).unwrap();
    let max = 64 * slicemask::storage::MAX_WORDS;
    // 192 masks of 2^26 words: 100 GB.
    assert!(matches!(
        GrowableMasks::with_capacity(grid, max),
        Err(Error::AllocationFailed { .. })
    ));
    assert!(matches!(
        GrowableMasks::with_capacity(grid, max + 1),
        Err(Error::CapacityExhausted { .. })
    ));
    let mut bm = GrowableMasks::with_capacity(grid, 64).unwrap();
    let id = bm.insert(&Aabb::new([0.1; 3], [0.2; 3])).unwrap();
    assert!(matches!(
        bm.reserve(max),
        Err(Error::AllocationFailed { .. })
    ));
    assert_eq!(bm.capacity(), 64, "unchanged after the failed reserve");
    assert!(bm.contains(id));
}

/// Fuzz finding (`rays`): the hit distance of a ray from -3.8e23 with a 3.2e-20 direction
/// overflows `f32` to infinity. A hit at infinite distance is no hit, so the exact test's
/// answer (through `Ray::accepts`) and BM's and SS's walks agree that the ray misses.
#[test]
fn a_hit_at_infinite_distance_is_no_hit() {
    let grid = Grid::new(Aabb::new([0.0], [3.0]), [4]).unwrap();
    let boxes = [Aabb::new([0.0], [0.0])];
    let ray = Ray::new([-3.82e23], [3.2e-20]).unwrap();
    assert_eq!(boxes[0].ray_hit(&ray), Some(f32::INFINITY));
    assert!(!ray.accepts(f32::INFINITY));
    assert_eq!(brute_closest(&boxes, &ray), None);
    check_box_ray(grid, &boxes, &ray);
}
