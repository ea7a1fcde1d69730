//! The broad phase: every overlapping pair of a set of boxes ([`ColumnPairs`], the fastest
//! way here, on one core or all), frame APIs for moving scenes reporting the pairs that
//! started and stopped overlapping ([`GridBroadPhase`], the fastest; [`BroadPhase`] over a
//! mask index), and the mask index's self pairs on all cores (`parallel_pairs`, with the
//! `parallel` feature).
//!
//! [`ColumnPairs`] owns the buffers of the core's
//! [`column_sweep`](slicemask::column_sweep): sweep and prune inside grid columns, each
//! pair reported once by a reference-point rule, sixteen boxes tested per block.
//!
//! [`GridBroadPhase`] keeps every box in the grid cells it overlaps and each object's
//! partners; a frame moves each moved object between cells and reads its cells for
//! partners in the same pass, so it costs the moved objects and their neighbours.
//!
//! [`BroadPhase`] keeps a mask index, the boxes and every object's current partners. After
//! a batch of moves, [`BroadPhase::step`] queries only the moved objects' new boxes and
//! compares each answer with that object's old partners. Build it with summaries and tiled
//! ids ([`IdOrder::Tiled`](slicemask::IdOrder)): near objects then share words, and a box
//! query reads few of them.

use std::ops::ControlFlow;

#[cfg(feature = "parallel")]
use rayon::prelude::*;
use slicemask::column_sweep::{ColumnPlan, ColumnSweep};
use slicemask::{Aabb, Error, Grid, Kernel, ObjectId, Options};
#[cfg(feature = "parallel")]
use slicemask::{BinaryMasks, Storage};

use crate::{DefaultKernel, GrowableMasks};

mod grid;
pub use grid::GridBroadPhase;

/// Every overlapping pair of a set of boxes by sweep and prune inside grid columns (the
/// core's [`ColumnSweep`], over buffers kept here and reused by
/// [`rebuild`](Self::rebuild)). Object `i` is `boxes[i]`; closed boxes (touching faces
/// overlap).
///
/// ```
/// use slicemask_std::broad_phase::ColumnPairs;
/// use slicemask_std::Aabb;
///
/// let boxes = [
///     Aabb::new([0.0, 0.0], [1.0, 1.0]),
///     Aabb::new([1.0, 0.5], [2.0, 2.0]),
///     Aabb::new([5.0, 5.0], [6.0, 6.0]),
/// ];
/// let pairs = ColumnPairs::new(&boxes)?;
/// assert_eq!(pairs.pairs(), [(0, 1)]);
/// # Ok::<(), slicemask_std::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct ColumnPairs<const D: usize> {
    plan: ColumnPlan<D>,
    floats: Vec<f32>,
    words: Vec<u32>,
}

impl<const D: usize> ColumnPairs<D> {
    /// The structure over `boxes`. Errors: a NaN, infinite or inverted box, or more
    /// boxes than ids (see [`ColumnPlan::new`]).
    pub fn new(boxes: &[Aabb<D>]) -> Result<Self, Error> {
        let mut this = Self {
            plan: ColumnPlan::new(&[])?,
            floats: Vec::new(),
            words: Vec::new(),
        };
        this.rebuild(boxes)?;
        Ok(this)
    }

    /// Rebuilds over new boxes (a frame of a moving scene), reusing the buffers. On error
    /// the structure is as it was.
    pub fn rebuild(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        let plan = ColumnPlan::new(boxes)?;
        let (nf, nw) = (plan.floats_len(), plan.words_len());
        // Grown, never shrunk: the old structure stays whole until `fill` succeeds (it
        // checks everything before it writes).
        if self.floats.len() < nf {
            self.floats.resize(nf, 0.0);
        }
        if self.words.len() < nw {
            self.words.resize(nw, 0);
        }
        let (floats, words) = (&mut self.floats[..nf], &mut self.words[..nw]);
        plan.fill(boxes, floats, words)?;
        self.plan = plan;
        Ok(())
    }

    /// The plan: sweep axis, columns, entries.
    pub fn plan(&self) -> &ColumnPlan<D> {
        &self.plan
    }

    /// Bytes of the buffers.
    pub fn heap_bytes(&self) -> usize {
        self.floats.capacity() * 4 + self.words.capacity() * 4
    }

    fn sweep(&self) -> ColumnSweep<'_, D> {
        let (nf, nw) = (self.plan.floats_len(), self.plan.words_len());
        self.plan
            .sweep(&self.floats[..nf], &self.words[..nw])
            .expect("buffers at least as long as the plan needs")
    }

    /// Calls `visit(a, b)`, `a < b`, for every overlapping pair, until it breaks (in
    /// column order, not sorted).
    pub fn for_each_pair<R>(
        &self,
        visit: impl FnMut(ObjectId, ObjectId) -> ControlFlow<R>,
    ) -> ControlFlow<R> {
        self.sweep().for_each_pair(visit)
    }

    /// Every overlapping pair, `a < b`, sorted.
    pub fn pairs(&self) -> Vec<(ObjectId, ObjectId)> {
        let mut out = Vec::new();
        let _ = self.for_each_pair(|a, b| {
            out.push((a, b));
            ControlFlow::<()>::Continue(())
        });
        out.sort_unstable();
        out
    }

    /// Every overlapping pair, `a < b`, found on all cores (columns split between them),
    /// in column order. (Feature `parallel`.)
    #[cfg(feature = "parallel")]
    pub fn par_pairs(&self) -> Vec<(ObjectId, ObjectId)> {
        let sweep = self.sweep();
        let columns = self.plan.columns();
        // Several runs per thread so that a dense part of the scene does not hold one back.
        let runs = (8 * rayon::current_num_threads()).clamp(1, columns.max(1));
        let step = columns.div_ceil(runs).max(1);
        let parts: Vec<Vec<(ObjectId, ObjectId)>> = (0..runs)
            .into_par_iter()
            .map(|run| {
                let mut out = Vec::new();
                let _ = sweep.for_each_pair_in(run * step..(run + 1) * step, |a, b| {
                    out.push((a, b));
                    ControlFlow::<()>::Continue(())
                });
                out
            })
            .collect();
        parts.concat()
    }
}

/// The pairs, `a < b`, whose boxes overlap exactly, found on all cores: the slots are cut
/// into runs and each run's pairs (those whose lower slot lies in it) found on its own.
/// The result is the same set as `index.pairs().exact(boxes)` gives, in run order. (Feature `parallel`.)
#[cfg(feature = "parallel")]
pub fn parallel_pairs<const D: usize, S, K>(
    index: &BinaryMasks<D, S, K>,
    boxes: &[Aabb<D>],
) -> Vec<(ObjectId, ObjectId)>
where
    S: Storage + Sync,
    K: Kernel,
{
    let capacity = index.capacity();
    // Several runs per thread so that a dense part of the scene does not hold one back.
    let runs = (4 * rayon::current_num_threads()).clamp(1, capacity.div_ceil(64).max(1));
    let step = capacity.div_ceil(runs).max(1);
    let parts: Vec<Vec<(ObjectId, ObjectId)>> = (0..runs)
        .into_par_iter()
        .map(|run| {
            let mut out = Vec::new();
            let slots = run * step..(run + 1) * step;
            let _ = index
                .pairs()
                .exact(boxes)
                .for_each_from_slots(slots, |a, b| {
                    out.push((a, b));
                    ControlFlow::<()>::Continue(())
                });
            out
        })
        .collect();
    parts.concat()
}

/// The tiled order of `boxes` over `grid` (see [`IdOrder::Tiled`](slicemask::IdOrder)):
/// `order[slot]` is the box that slot `slot` holds. Building a plain index (no id map) from
/// `order.iter().map(|&i| boxes[i])` gives slots, ids and box order that agree, so the
/// tiled sweep reads the boxes in sequence.
pub fn tiled_order<const D: usize>(
    grid: Grid<D>,
    boxes: &[Aabb<D>],
) -> Result<Vec<ObjectId>, Error> {
    let options = Options::PLAIN.with_id_order(slicemask::IdOrder::Tiled);
    let mut index = GrowableMasks::with_options(grid, boxes.len(), options)?;
    index.build(boxes)?;
    Ok((0..boxes.len())
        .filter_map(|slot| index.id_of_slot(slot))
        .collect())
}

/// What changed in one frame: pairs `(a, b)`, `a < b`, each listed once.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PairEvents {
    /// Pairs overlapping now that did not before the frame.
    pub started: Vec<(ObjectId, ObjectId)>,
    /// Pairs that overlapped before the frame and do not now.
    pub stopped: Vec<(ObjectId, ObjectId)>,
}

/// An index, its boxes and the current overlapping pairs, updated frame by frame.
#[derive(Clone, Debug)]
pub struct BroadPhase<const D: usize, K: Kernel = DefaultKernel> {
    index: GrowableMasks<D, K>,
    boxes: Vec<Aabb<D>>,
    partners: Partners,
}

impl<const D: usize> BroadPhase<D> {
    /// Builds the index over `boxes` (box `i` is object `i`) with `options` and finds
    /// every overlapping pair.
    pub fn new(grid: Grid<D>, options: Options, boxes: &[Aabb<D>]) -> Result<Self, Error> {
        let mut index = GrowableMasks::with_options(grid, boxes.len(), options)?;
        index.build(boxes)?;
        Ok(Self {
            index,
            boxes: boxes.to_vec(),
            // The first pair set by the column sweep (several times faster than the
            // index's own pairs); the frames then query the index.
            partners: Partners::of(&ColumnPairs::new(boxes)?),
        })
    }
}

impl<const D: usize, K: Kernel> BroadPhase<D, K> {
    /// The index.
    pub fn index(&self) -> &GrowableMasks<D, K> {
        &self.index
    }

    /// The current boxes, by id.
    pub fn boxes(&self) -> &[Aabb<D>] {
        &self.boxes
    }

    /// The partners of object `id` now, sorted (empty for an unknown id).
    pub fn partners(&self, id: ObjectId) -> &[ObjectId] {
        self.partners.of_object(id)
    }

    /// Every overlapping pair now, `a < b`, sorted.
    pub fn pairs(&self) -> Vec<(ObjectId, ObjectId)> {
        self.partners.pairs()
    }

    /// Restores the sweep order of the slots after many frames of moves (objects keep
    /// their ids; the partners do not change), so box queries read few words again.
    pub fn reorder(&mut self) -> Result<(), Error> {
        self.index.reorder(&self.boxes)
    }

    /// Moves objects (`(id, new box)`; a later move of the same id wins) and reports the
    /// pairs that started and stopped overlapping. Every move is checked first: an unknown
    /// id or a bad box is an error and nothing changes.
    pub fn step(&mut self, moves: &[(ObjectId, Aabb<D>)]) -> Result<PairEvents, Error> {
        for &(id, b) in moves {
            if id as usize >= self.boxes.len() {
                return Err(Error::UnknownId { id });
            }
            self.index.grid().cover(&b)?;
        }
        for &(id, b) in moves {
            // Checked above: a known id and a box in the domain.
            self.index.move_to(id, &b)?;
            self.boxes[id as usize] = b;
        }
        // New partners of every moved object, found after every move.
        self.partners.begin(moves);
        let (index, boxes) = (&self.index, self.boxes.as_slice());
        for (&m, found) in self.partners.order.iter().zip(&mut self.partners.found) {
            // A box query over a box in the domain cannot fail (checked above); if it
            // did, the frame's marks are cleared so the next frame starts clean.
            let candidates = match index.overlapping(&boxes[m as usize]) {
                Ok(candidates) => candidates,
                Err(e) => {
                    self.partners.abort();
                    return Err(e);
                }
            };
            let _ = candidates.exact(boxes).for_each(|b| {
                if b != m {
                    found.push(b);
                }
                ControlFlow::<()>::Continue(())
            });
        }
        Ok(self.partners.finish())
    }
}

/// Every object's partners, and the scratch of a frame: what both frame APIs share.
#[derive(Clone, Debug, Default)]
struct Partners {
    /// Every object's partners, sorted by id.
    lists: Vec<Vec<ObjectId>>,
    /// Per object: its index in `order` if it moved in the current frame, else
    /// [`Partners::UNMOVED`].
    moved: Vec<u32>,
    /// The moved objects' new partners, by index in `order`.
    found: Vec<Vec<ObjectId>>,
    /// The moved objects, each once, in first-move order.
    order: Vec<ObjectId>,
}

impl Partners {
    const UNMOVED: u32 = u32::MAX;

    /// The partners of the pairs `columns` finds.
    fn of<const D: usize>(columns: &ColumnPairs<D>) -> Self {
        let n = columns.plan().objects();
        let mut lists = vec![Vec::new(); n];
        let _ = columns.for_each_pair(|a, b| {
            lists[a as usize].push(b);
            lists[b as usize].push(a);
            ControlFlow::<()>::Continue(())
        });
        lists.iter_mut().for_each(|p| p.sort_unstable());
        Self {
            lists,
            moved: vec![Self::UNMOVED; n],
            found: Vec::new(),
            order: Vec::new(),
        }
    }

    fn of_object(&self, id: ObjectId) -> &[ObjectId] {
        self.lists.get(id as usize).map_or(&[], Vec::as_slice)
    }

    fn pairs(&self) -> Vec<(ObjectId, ObjectId)> {
        let mut out = Vec::new();
        for (a, partners) in self.lists.iter().enumerate() {
            let a = a as ObjectId;
            out.extend(partners.iter().filter(|&&b| b > a).map(|&b| (a, b)));
        }
        out
    }

    /// Starts a frame: marks the objects that `moves` names (every id known), each once
    /// in first-move order, and empties their `found` lists.
    fn begin<const D: usize>(&mut self, moves: &[(ObjectId, Aabb<D>)]) {
        self.order.clear();
        for &(id, _) in moves {
            let mark = &mut self.moved[id as usize];
            if *mark == Self::UNMOVED {
                *mark = self.order.len() as u32;
                self.order.push(id);
            }
        }
        self.found.resize_with(self.order.len(), Vec::new);
        self.found.iter_mut().for_each(Vec::clear);
    }

    /// Abandons a frame begun by [`begin`](Self::begin): clears its marks.
    fn abort(&mut self) {
        for &m in &self.order {
            self.moved[m as usize] = Self::UNMOVED;
        }
        self.order.clear();
    }

    /// Ends a frame whose `found` lists hold every moved object's partners now (any
    /// order, no duplicates, not itself): updates the lists and reports the difference.
    fn finish(&mut self) -> PairEvents {
        let mut events = PairEvents::default();
        for (&m, found) in self.order.iter().zip(self.found.iter_mut()) {
            found.sort_unstable();
            // A pair of two moved objects is reported from its lower id only.
            let reports = |b: ObjectId| self.moved[b as usize] == Self::UNMOVED || m < b;
            let old = &self.lists[m as usize];
            for_each_difference(found, old, |b| {
                if reports(b) {
                    events.started.push((m.min(b), m.max(b)));
                }
            });
            for_each_difference(old, found, |b| {
                if reports(b) {
                    events.stopped.push((m.min(b), m.max(b)));
                }
            });
        }
        // Unmoved partners learn about the moved objects; moved ones take their new lists.
        let unmoved = |x: ObjectId, moved: &[u32]| moved[x as usize] == Self::UNMOVED;
        for &(a, b) in &events.started {
            for (x, y) in [(a, b), (b, a)] {
                if unmoved(x, &self.moved) {
                    let list = &mut self.lists[x as usize];
                    if let Err(at) = list.binary_search(&y) {
                        list.insert(at, y);
                    }
                }
            }
        }
        for &(a, b) in &events.stopped {
            for (x, y) in [(a, b), (b, a)] {
                if unmoved(x, &self.moved) {
                    let list = &mut self.lists[x as usize];
                    if let Ok(at) = list.binary_search(&y) {
                        list.remove(at);
                    }
                }
            }
        }
        for (&m, found) in self.order.iter().zip(self.found.iter_mut()) {
            std::mem::swap(&mut self.lists[m as usize], found);
            self.moved[m as usize] = Self::UNMOVED;
        }
        events
    }
}

/// Calls `f` with every element of sorted `a` missing from sorted `b`.
fn for_each_difference(a: &[ObjectId], b: &[ObjectId], mut f: impl FnMut(ObjectId)) {
    let mut rest = b;
    for &x in a {
        while let Some((&y, tail)) = rest.split_first() {
            if y < x {
                rest = tail;
            } else {
                break;
            }
        }
        if rest.first() != Some(&x) {
            f(x);
        }
    }
}
