//! An index whose objects all lie inside its domain walks rays only inside the domain (the
//! edge cells past it hold nothing); an object sticking out of the domain, by build,
//! insert, move or reorder, makes the walk go on past it again, so the object is still hit.

use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{Hit, Ray, RayTest};
use slicemask::{Aabb, Grid, ObjectId, Options};
use slicemask_std::GrowableMasks;

fn unit(lo: [f32; 3], hi: [f32; 3]) -> Aabb<3> {
    Aabb::new(lo, hi)
}

/// The closest hit of `ray` and the cells its walk visited.
fn closest(bm: &GrowableMasks<3>, boxes: &[Aabb<3>], ray: &Ray<3>) -> (Option<Hit>, u64) {
    let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
    let rays = RayMasks::new(bm.as_inner(), &mut summary).unwrap();
    let mut words = vec![0u64; rays.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &rays).unwrap();
    let test = |id: ObjectId, r: &Ray<3>| boxes.get(id as usize).and_then(|b| b.ray_hit(r));
    let hit = rays.closest_hit(ray, &mut scratch, test).unwrap();
    (hit, scratch.stats().cells)
}

fn grid() -> Grid<3> {
    Grid::uniform(unit([0.0; 3], [1.0; 3]), 16).unwrap()
}

/// A ray from the middle of the domain along +x, missing the boxes inside it.
fn along_x() -> Ray<3> {
    Ray::new([0.5, 0.9, 0.9], [1.0, 0.0, 0.0]).unwrap()
}

#[test]
fn inside_objects_bound_the_walk_and_outside_ones_are_still_hit() {
    let options = [
        Options::PLAIN,
        Options::PLAIN.with_summaries(true).with_curve_ids(true),
    ];
    for options in options {
        let mut boxes = vec![
            unit([0.1, 0.1, 0.1], [0.2, 0.2, 0.2]),
            unit([0.6, 0.1, 0.1], [0.7, 0.2, 0.2]),
        ];
        let mut bm = GrowableMasks::with_options(grid(), 64, options).unwrap();
        bm.build(&boxes).unwrap();
        assert!(bm.objects_in_domain(), "{options:?}: built inside");
        let (hit, inside_cells) = closest(&bm, &boxes, &along_x());
        assert_eq!(hit, None, "{options:?}");
        // From x = 0.5 to the domain's edge: the 8 slices it crosses, not more.
        assert!(inside_cells <= 9, "{options:?}: {inside_cells} cells");

        // A box past the domain's edge on the ray, inserted: found.
        let out = unit([3.0, 0.85, 0.85], [3.5, 0.95, 0.95]);
        boxes.push(out);
        let id = bm.insert(&out).unwrap();
        assert!(!bm.objects_in_domain(), "{options:?}: inserted outside");
        let (hit, _) = closest(&bm, &boxes, &along_x());
        assert_eq!(hit.map(|h| h.id), Some(id), "{options:?}: insert");

        // Moved inside again: the index cannot know nothing else sticks out (removals and
        // moves do not tell), so it keeps walking the whole ray; still the right answer.
        bm.move_to(id, &unit([0.8, 0.85, 0.85], [0.9, 0.95, 0.95]))
            .unwrap();
        boxes[id as usize] = unit([0.8, 0.85, 0.85], [0.9, 0.95, 0.95]);
        assert!(
            !bm.objects_in_domain(),
            "{options:?}: a move does not prove it"
        );
        let (hit, _) = closest(&bm, &boxes, &along_x());
        assert_eq!(hit.map(|h| h.id), Some(id), "{options:?}: moved inside");
        // Rebuilding from boxes that are all inside proves it again.
        bm.build(&boxes).unwrap();
        assert!(bm.objects_in_domain(), "{options:?}: rebuilt inside");

        // Moved out: found past the edge.
        let far = unit([5.0, 0.85, 0.85], [6.0, 0.95, 0.95]);
        bm.move_to(id, &far).unwrap();
        boxes[id as usize] = far;
        let (hit, outside_cells) = closest(&bm, &boxes, &along_x());
        assert_eq!(hit.map(|h| h.id), Some(id), "{options:?}: move");
        assert!(outside_cells >= inside_cells, "{options:?}");

        // Built with it outside: found; reordered (curve ids) with it outside: found.
        bm.build(&boxes).unwrap();
        assert!(!bm.objects_in_domain(), "{options:?}: built outside");
        assert_eq!(closest(&bm, &boxes, &along_x()).0.map(|h| h.id), Some(id));
        bm.reorder(&boxes).unwrap();
        assert_eq!(closest(&bm, &boxes, &along_x()).0.map(|h| h.id), Some(id));
        bm.clear();
        assert!(bm.objects_in_domain(), "{options:?}: empty");
    }
}
