//! The indexes users would otherwise pick, behind [`Contender`]:
//!
//! | contender | crate | build | box query | pairs | move |
//! |---|---|---|---|---|---|
//! | `rstar` | rstar (R*-tree), 2D and 3D | `bulk_load` | `locate_in_envelope_intersecting` | `intersection_candidates_with_other_tree` (self join) | `remove` + `insert` |
//! | `parry Bvh` | parry3d | `Bvh::from_leaves` (binned) | `intersect_aabb` | `traverse_bvtt_single_tree` (leaf pairs) | `insert_or_update_partially` + `refit` |
//! | `bvh` | bvh (SAH BVH) | `Bvh::build` | `traverse_iterator` with an AABB | — | `update_shapes` |
//! | `flat_spatial` | flat_spatial `AABBGrid`, 2D | `insert` | `query_broad_visitor` | — | `set_aabb` |
//! | `broccoli` | broccoli, 2D | `Tree::new` | — | `find_colliding_pairs` | — |
//! | `static_aabb2d` | static_aabb2d_index, 2D | builder `add` + `build` | `visit_query_with_stack` | — | — |
//!
//! Every candidate a peer returns goes through the same exact box test as BM's (on the
//! caller's boxes), so the answers are equal sets; the set-up checks that they are.

use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{RTree, AABB};
use slicemask::Aabb;

use crate::contender::{Contender, Garbage, Kind, PairSink, Question, Sink};
use crate::scene::Scene;

// ---------------------------------------------------------------------------------------
// rstar

type RItem<const D: usize> = GeomWithData<Rectangle<[f32; D]>, u32>;

fn r_item<const D: usize>(b: &Aabb<D>, id: u32) -> RItem<D> {
    GeomWithData::new(Rectangle::from_corners(b.lo, b.hi), id)
}

/// rstar's R*-tree (default parameters), in any dimension.
#[derive(Default)]
pub struct RStar<const D: usize> {
    tree: Option<RTree<RItem<D>>>,
}

/// The rstar contender.
pub fn rstar<const D: usize>() -> Box<dyn Contender<D>> {
    Box::new(RStar::<D>::default())
}

impl<const D: usize> RStar<D> {
    fn tree(&self) -> &RTree<RItem<D>> {
        self.tree.as_ref().expect("built")
    }
}

impl<const D: usize> Contender<D> for RStar<D> {
    fn name(&self) -> &'static str {
        "rstar"
    }
    fn kind(&self) -> Kind {
        Kind::Peer
    }
    fn offers(&self, q: Question, _scene: &Scene<D>) -> bool {
        matches!(
            q,
            Question::Build | Question::Box(_) | Question::Pairs | Question::Move(_)
        )
    }
    fn build(&mut self, scene: &Scene<D>) -> Garbage {
        let items = scene
            .boxes
            .iter()
            .enumerate()
            .map(|(i, b)| r_item(b, i as u32))
            .collect();
        Box::new(self.tree.replace(RTree::bulk_load(items)))
    }
    fn box_queries(&mut self, queries: &[Aabb<D>], boxes: &[Aabb<D>], sink: &mut Sink) {
        let tree = self.tree();
        for q in queries {
            for item in tree.locate_in_envelope_intersecting(AABB::from_corners(q.lo, q.hi)) {
                let id = item.data;
                if boxes[id as usize].intersects(q) {
                    sink.hit(id);
                }
            }
            sink.end_group();
        }
    }
    fn pairs(&mut self, boxes: &[Aabb<D>], sink: &mut PairSink) {
        let tree = self.tree();
        // The self join reports (a, b), (b, a) and (a, a): keep a < b.
        for (a, b) in tree.intersection_candidates_with_other_tree(tree) {
            let (a, b) = (a.data, b.data);
            if a < b && boxes[a as usize].intersects(&boxes[b as usize]) {
                sink.hit(a, b);
            }
        }
    }
    fn move_objects(&mut self, ids: &[u32], from: &[Aabb<D>], to: &[Aabb<D>]) {
        let tree = self.tree.as_mut().expect("built");
        for &id in ids {
            let old = tree.remove(&r_item(&from[id as usize], id));
            debug_assert!(old.is_some(), "rstar lost object {id}");
            tree.insert(r_item(&to[id as usize], id));
        }
    }
}

// ---------------------------------------------------------------------------------------
// parry3d

mod parry {
    use parry3d::bounding_volume::Aabb as PAabb;
    use parry3d::math::Vector;
    use parry3d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

    use super::*;

    fn p_aabb(b: &Aabb<3>) -> PAabb {
        PAabb::new(Vector::from(b.lo), Vector::from(b.hi))
    }

    /// parry3d's `Bvh` (binned SAH build), with its workspace.
    #[derive(Default)]
    pub struct ParryBvh {
        bvh: Option<Bvh>,
        workspace: BvhWorkspace,
    }

    impl Contender<3> for ParryBvh {
        fn name(&self) -> &'static str {
            "parry Bvh"
        }
        fn kind(&self) -> Kind {
            Kind::Peer
        }
        fn offers(&self, q: Question, _scene: &Scene<3>) -> bool {
            matches!(
                q,
                Question::Build | Question::Box(_) | Question::Pairs | Question::Move(_)
            )
        }
        fn build(&mut self, scene: &Scene<3>) -> Garbage {
            let leaves: Vec<PAabb> = scene.boxes.iter().map(p_aabb).collect();
            let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
            Box::new(self.bvh.replace(bvh))
        }
        fn box_queries(&mut self, queries: &[Aabb<3>], boxes: &[Aabb<3>], sink: &mut Sink) {
            let bvh = self.bvh.as_ref().expect("built");
            for q in queries {
                let pq = p_aabb(q);
                for id in bvh.intersect_aabb(&pq) {
                    if boxes[id as usize].intersects(q) {
                        sink.hit(id);
                    }
                }
                sink.end_group();
            }
        }
        fn pairs(&mut self, boxes: &[Aabb<3>], sink: &mut PairSink) {
            let bvh = self.bvh.as_ref().expect("built");
            bvh.traverse_bvtt_single_tree::<false>(&mut self.workspace, &mut |a, b| {
                if boxes[a as usize].intersects(&boxes[b as usize]) {
                    sink.hit(a, b);
                }
            });
        }
        fn move_objects(&mut self, ids: &[u32], _from: &[Aabb<3>], to: &[Aabb<3>]) {
            let bvh = self.bvh.as_mut().expect("built");
            for &id in ids {
                bvh.insert_or_update_partially(p_aabb(&to[id as usize]), id, 0.0);
            }
            bvh.refit(&mut self.workspace);
        }
        fn self_reported_bytes(&self) -> Option<usize> {
            self.bvh.as_ref().map(|b| b.heap_memory_size())
        }
    }
}

/// The parry3d contender.
pub fn parry_bvh() -> Box<dyn Contender<3>> {
    Box::new(parry::ParryBvh::default())
}

// ---------------------------------------------------------------------------------------
// bvh

pub use svenstaro::Shape as BvhShape;

mod svenstaro {
    use bvh::aabb::{Aabb as BAabb, Bounded};
    use bvh::bounding_hierarchy::BHShape;
    use bvh::bvh::Bvh;
    use nalgebra::Point3;

    use super::*;

    /// One object as the bvh crate wants it: its box, its node, its id (also the ray
    /// bench's bvh contender's shape).
    #[derive(Clone, Copy, Debug)]
    pub struct Shape {
        aabb: BAabb<f32, 3>,
        node: usize,
        /// The object's id.
        pub id: u32,
    }

    impl Shape {
        /// The bvh crate's SAH tree over `boxes` (ids `0..n`) and the shapes it indexes.
        pub fn tree(boxes: &[Aabb<3>]) -> (Bvh<f32, 3>, Vec<Shape>) {
            let mut shapes: Vec<Shape> = boxes
                .iter()
                .enumerate()
                .map(|(i, b)| Shape {
                    aabb: b_aabb(b),
                    node: 0,
                    id: i as u32,
                })
                .collect();
            (Bvh::build(&mut shapes), shapes)
        }
    }

    fn b_aabb(b: &Aabb<3>) -> BAabb<f32, 3> {
        BAabb::with_bounds(Point3::from(b.lo), Point3::from(b.hi))
    }

    impl Bounded<f32, 3> for Shape {
        fn aabb(&self) -> BAabb<f32, 3> {
            self.aabb
        }
    }

    impl BHShape<f32, 3> for Shape {
        fn set_bh_node_index(&mut self, index: usize) {
            self.node = index;
        }
        fn bh_node_index(&self) -> usize {
            self.node
        }
    }

    /// The bvh crate's SAH BVH over the shapes it needs kept beside it.
    #[derive(Default)]
    pub struct SahBvh {
        bvh: Option<Bvh<f32, 3>>,
        shapes: Vec<Shape>,
        changed: Vec<usize>,
    }

    impl Contender<3> for SahBvh {
        fn name(&self) -> &'static str {
            "bvh"
        }
        fn kind(&self) -> Kind {
            Kind::Peer
        }
        fn offers(&self, q: Question, _scene: &Scene<3>) -> bool {
            matches!(q, Question::Build | Question::Box(_) | Question::Move(_))
        }
        fn build(&mut self, scene: &Scene<3>) -> Garbage {
            let (bvh, shapes) = Shape::tree(&scene.boxes);
            let old_shapes = std::mem::replace(&mut self.shapes, shapes);
            Box::new((self.bvh.replace(bvh), old_shapes))
        }
        fn box_queries(&mut self, queries: &[Aabb<3>], boxes: &[Aabb<3>], sink: &mut Sink) {
            let bvh = self.bvh.as_ref().expect("built");
            for q in queries {
                let bq = b_aabb(q);
                for shape in bvh.traverse_iterator(&bq, &self.shapes) {
                    if boxes[shape.id as usize].intersects(q) {
                        sink.hit(shape.id);
                    }
                }
                sink.end_group();
            }
        }
        fn move_objects(&mut self, ids: &[u32], _from: &[Aabb<3>], to: &[Aabb<3>]) {
            let bvh = self.bvh.as_mut().expect("built");
            self.changed.clear();
            // `Bvh::build` keeps shape `i` at index `i`, and `update_shapes` does not swap.
            for &id in ids {
                let i = id as usize;
                debug_assert_eq!(self.shapes[i].id, id);
                self.shapes[i].aabb = b_aabb(&to[i]);
                self.changed.push(i);
            }
            bvh.update_shapes(self.changed.as_slice(), &mut self.shapes);
        }
    }
}

/// The bvh-crate contender.
pub fn sah_bvh() -> Box<dyn Contender<3>> {
    Box::new(svenstaro::SahBvh::default())
}

// ---------------------------------------------------------------------------------------
// flat_spatial

mod flat {
    use flat_spatial::aabbgrid::AABBGridHandle;
    use flat_spatial::AABBGrid;

    use super::*;

    /// A box as flat_spatial wants it.
    #[derive(Clone, Copy, Debug)]
    pub struct FsBox {
        ll: [f32; 2],
        ur: [f32; 2],
    }

    impl flat_spatial::AABB for FsBox {
        type V2 = [f32; 2];
        fn ll(&self) -> [f32; 2] {
            self.ll
        }
        fn ur(&self) -> [f32; 2] {
            self.ur
        }
    }

    fn fs_box(b: &Aabb<2>) -> FsBox {
        FsBox { ll: b.lo, ur: b.hi }
    }

    /// flat_spatial's `AABBGrid` with cells of the BM grid's size (rounded to an integer,
    /// as the crate wants).
    #[derive(Default)]
    pub struct FlatGrid {
        grid: Option<AABBGrid<u32, FsBox>>,
        handles: Vec<AABBGridHandle>,
    }

    /// The integer cell size flat_spatial gets: the BM cell's mean edge, at least 1.
    pub fn cell_size(scene: &Scene<2>) -> i32 {
        let d = scene.grid.domain();
        let edge = ((d.hi[0] - d.lo[0]) + (d.hi[1] - d.lo[1])) / 2.0 / scene.m as f32;
        (edge.round() as i32).max(1)
    }

    impl Contender<2> for FlatGrid {
        fn name(&self) -> &'static str {
            "flat_spatial"
        }
        fn kind(&self) -> Kind {
            Kind::Peer
        }
        fn offers(&self, q: Question, _scene: &Scene<2>) -> bool {
            matches!(q, Question::Build | Question::Box(_) | Question::Move(_))
        }
        fn build(&mut self, scene: &Scene<2>) -> Garbage {
            let mut grid = AABBGrid::new(cell_size(scene));
            let handles = scene
                .boxes
                .iter()
                .enumerate()
                .map(|(i, b)| grid.insert(fs_box(b), i as u32))
                .collect();
            let old_handles = std::mem::replace(&mut self.handles, handles);
            Box::new((self.grid.replace(grid), old_handles))
        }
        fn box_queries(&mut self, queries: &[Aabb<2>], boxes: &[Aabb<2>], sink: &mut Sink) {
            let grid = self.grid.as_ref().expect("built");
            for q in queries {
                grid.query_broad_visitor(fs_box(q), |h| {
                    let id = grid.get(h).expect("live handle").obj;
                    if boxes[id as usize].intersects(q) {
                        sink.hit(id);
                    }
                });
                sink.end_group();
            }
        }
        fn move_objects(&mut self, ids: &[u32], _from: &[Aabb<2>], to: &[Aabb<2>]) {
            let grid = self.grid.as_mut().expect("built");
            for &id in ids {
                grid.set_aabb(self.handles[id as usize], fs_box(&to[id as usize]));
            }
        }
    }
}

/// The flat_spatial contender.
pub fn flat_spatial() -> Box<dyn Contender<2>> {
    Box::new(flat::FlatGrid::default())
}

// ---------------------------------------------------------------------------------------
// broccoli

mod broc {
    use broccoli::axgeom::Rect;
    use broccoli::{Tree, TreeData};

    use super::*;

    /// broccoli's tree, kept as its elements (in tree order) and its `TreeData`, so a
    /// query re-forms the tree without sorting (the crate's way to keep one).
    #[derive(Default)]
    pub struct Broccoli {
        elems: Vec<(Rect<f32>, u32)>,
        data: Option<TreeData<f32>>,
    }

    impl Contender<2> for Broccoli {
        fn name(&self) -> &'static str {
            "broccoli"
        }
        fn kind(&self) -> Kind {
            Kind::Peer
        }
        fn offers(&self, q: Question, _scene: &Scene<2>) -> bool {
            matches!(q, Question::Build | Question::Pairs)
        }
        fn build(&mut self, scene: &Scene<2>) -> Garbage {
            let mut elems: Vec<(Rect<f32>, u32)> = scene
                .boxes
                .iter()
                .enumerate()
                .map(|(i, b)| (broccoli::rect(b.lo[0], b.hi[0], b.lo[1], b.hi[1]), i as u32))
                .collect();
            let data = Tree::new(&mut elems).get_tree_data();
            let old = std::mem::replace(&mut self.elems, elems);
            Box::new((self.data.replace(data), old))
        }
        fn box_queries(&mut self, _q: &[Aabb<2>], _b: &[Aabb<2>], _sink: &mut Sink) {
            unreachable!("broccoli is measured on pairs")
        }
        fn pairs(&mut self, boxes: &[Aabb<2>], sink: &mut PairSink) {
            let data = self.data.as_ref().expect("built");
            let mut tree = Tree::from_tree_data(&mut self.elems, data);
            tree.find_colliding_pairs(|a, b| {
                let (a, b) = (*a.unpack_inner(), *b.unpack_inner());
                if boxes[a as usize].intersects(&boxes[b as usize]) {
                    sink.hit(a, b);
                }
            });
        }
    }
}

/// The broccoli contender.
pub fn broccoli() -> Box<dyn Contender<2>> {
    Box::new(broc::Broccoli::default())
}

// ---------------------------------------------------------------------------------------
// static_aabb2d_index

mod static2d {
    use static_aabb2d_index::{StaticAABB2DIndex, StaticAABB2DIndexBuilder};

    use super::*;

    /// static_aabb2d_index's packed Hilbert R-tree, with a reused traversal stack.
    #[derive(Default)]
    pub struct Static2d {
        index: Option<StaticAABB2DIndex<f32>>,
        stack: Vec<usize>,
    }

    impl Contender<2> for Static2d {
        fn name(&self) -> &'static str {
            "static_aabb2d"
        }
        fn kind(&self) -> Kind {
            Kind::Peer
        }
        fn offers(&self, q: Question, _scene: &Scene<2>) -> bool {
            matches!(q, Question::Build | Question::Box(_))
        }
        fn build(&mut self, scene: &Scene<2>) -> Garbage {
            let mut builder = StaticAABB2DIndexBuilder::new(scene.len());
            for b in &scene.boxes {
                builder.add(b.lo[0], b.lo[1], b.hi[0], b.hi[1]);
            }
            let index = builder.build().expect("as many boxes as announced");
            Box::new(self.index.replace(index))
        }
        fn box_queries(&mut self, queries: &[Aabb<2>], boxes: &[Aabb<2>], sink: &mut Sink) {
            let index = self.index.as_ref().expect("built");
            for q in queries {
                let mut visit = |i: usize| {
                    if boxes[i].intersects(q) {
                        sink.hit(i as u32);
                    }
                };
                index.visit_query_with_stack::<_, ()>(
                    q.lo[0],
                    q.lo[1],
                    q.hi[0],
                    q.hi[1],
                    &mut visit,
                    &mut self.stack,
                );
                sink.end_group();
            }
        }
    }
}

/// The static_aabb2d_index contender.
pub fn static_aabb2d() -> Box<dyn Contender<2>> {
    Box::new(static2d::Static2d::default())
}
