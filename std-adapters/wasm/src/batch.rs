//! The batch layer: flat `f32` / `u32` arrays in, flat arrays out, every input checked
//! before anything changes. Plain Rust (no wasm-bindgen types), so it is tested natively;
//! `lib.rs` only wraps it for JS.
//!
//! A box of dimension `D` is `2·D` numbers: the `D` low corners, then the `D` high ones
//! (`[x0, y0, x1, y1]` in 2D). Many boxes are these runs back to back.

use std::fmt;
use std::ops::ControlFlow;

use slicemask::config::Workload;
use slicemask::{Aabb, Error, Grid, IdOrder, ObjectId, Options};
use slicemask_std::broad_phase::{BroadPhase, PairEvents};
use slicemask_std::GrowableMasks;

/// Why a batch call failed: the core's message, with the box, id or argument it is about.
/// The index is unchanged after every failure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Failure(pub String);

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Failure {}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure(e.to_string())
    }
}

/// Result of a batch call.
pub type Outcome<T> = Result<T, Failure>;

fn fail<T>(message: String) -> Outcome<T> {
    Err(Failure(message))
}

/// The boxes in `flat` (`2·D` numbers each), each checked (finite, `lo <= hi`); `what`
/// names the argument in messages.
pub fn boxes_from<const D: usize>(flat: &[f32], what: &str) -> Outcome<Vec<Aabb<D>>> {
    if !flat.len().is_multiple_of(2 * D) {
        return fail(format!(
            "{what}: {} numbers is not a whole number of {D}D boxes ({} numbers each)",
            flat.len(),
            2 * D
        ));
    }
    flat.chunks_exact(2 * D)
        .enumerate()
        .map(|(i, run)| {
            let (lo, hi) = run.split_at(D);
            let mut b = Aabb::new([0.0; D], [0.0; D]);
            b.lo.copy_from_slice(lo);
            b.hi.copy_from_slice(hi);
            b.check()
                .map_err(|e| Failure(format!("{what}: box {i}: {e}")))?;
            Ok(b)
        })
        .collect()
}

/// The one box in `flat`.
fn one_box<const D: usize>(flat: &[f32], what: &str) -> Outcome<Aabb<D>> {
    if flat.len() != 2 * D {
        return fail(format!(
            "{what}: a {D}D box is {} numbers, got {}",
            2 * D,
            flat.len()
        ));
    }
    Ok(boxes_from::<D>(flat, what)?.remove(0))
}

/// The grid over `domain` (`2·D` numbers) with `slices` per axis (`D` counts).
pub fn grid_from<const D: usize>(domain: &[f32], slices: &[u32]) -> Outcome<Grid<D>> {
    if domain.len() != 2 * D {
        return fail(format!(
            "domain: a {D}D box is {} numbers, got {}",
            2 * D,
            domain.len()
        ));
    }
    if slices.len() != D {
        return fail(format!(
            "slices: one count per axis ({D}), got {}",
            slices.len()
        ));
    }
    let mut lo = [0.0; D];
    let mut hi = [0.0; D];
    lo.copy_from_slice(&domain[..D]);
    hi.copy_from_slice(&domain[D..]);
    let domain = Aabb::new(lo, hi);
    domain
        .check()
        .map_err(|e| Failure(format!("domain: {e}")))?;
    let mut counts = [0usize; D];
    for (c, &s) in counts.iter_mut().zip(slices) {
        *c = s as usize;
    }
    Ok(Grid::new(domain, counts)?)
}

/// The workload named by `name` (`"boxes"`, `"pairs"`, `"cells"`).
pub fn workload_named(name: &str) -> Outcome<Workload> {
    match name {
        "boxes" => Ok(Workload::BOXES),
        "pairs" => Ok(Workload::PAIRS),
        "cells" => Ok(Workload::CELLS),
        other => fail(format!(
            "workload: unknown \"{other}\" (known: boxes, pairs, cells)"
        )),
    }
}

/// A box as `2·D` numbers: low corner, then high corner.
pub fn flat_box<const D: usize>(b: &Aabb<D>) -> Vec<f32> {
    b.lo.iter().chain(&b.hi).copied().collect()
}

/// What the chooser picked, in words. Written here rather than through `Config`'s
/// `Display`, which prints the modelled nanoseconds: float formatting would add about
/// 15 KB to the `.wasm` for one number.
fn describe<const D: usize>(config: &slicemask::config::Config<D>) -> String {
    let options = config.options;
    let layout = match options.layout {
        slicemask::Layout::PrefixSuffix => "prefix/suffix",
        _ => "slices",
    };
    let on = |b: bool| if b { "on" } else { "off" };
    format!(
        "M = {:?}, layout {layout}, summaries {}, curve ids {} (for {} objects: {} bytes)",
        config.slices,
        on(options.summaries),
        on(options.curve_ids),
        config.objects,
        config.estimated_bytes
    )
}

fn flat_pairs(pairs: &[(ObjectId, ObjectId)]) -> Vec<u32> {
    pairs.iter().flat_map(|&(a, b)| [a, b]).collect()
}

/// Every live object's mask range agrees with its stored box, and the core's own check.
fn check_agrees<const D: usize>(index: &GrowableMasks<D>, boxes: &[Aabb<D>]) -> Outcome<()> {
    index
        .validate()
        .map_err(|e| Failure(format!("inconsistent index: {e}")))?;
    for id in index.ids() {
        let Some(b) = boxes.get(id as usize) else {
            return fail(format!("inconsistent index: live object {id} has no box"));
        };
        if index.cells_of(id)? != index.grid().cover(b)? {
            return fail(format!(
                "inconsistent index: object {id}'s masks do not match its box"
            ));
        }
    }
    Ok(())
}

/// A growable index and the box of every object, by id.
#[derive(Clone, Debug)]
pub struct Masks<const D: usize> {
    index: GrowableMasks<D>,
    boxes: Vec<Aabb<D>>,
    /// What [`Masks::auto`] chose, printable.
    config: Option<String>,
}

impl<const D: usize> Masks<D> {
    /// An empty index over `grid`.
    pub fn new(grid: Grid<D>, options: Options) -> Outcome<Self> {
        Ok(Self {
            index: GrowableMasks::with_options(grid, 64, options)?,
            boxes: Vec::new(),
            config: None,
        })
    }

    /// An index over `flat` boxes (ids `0..n`) configured by the core's chooser.
    pub fn auto(flat: &[f32], workload: &Workload) -> Outcome<Self> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        // For pairs the chooser picks sweep order (see `slicemask::query::broad_phase`) or,
        // on large scenes where the sweep's runs grow long, curve order with summaries.
        let config = slicemask_std::auto::choose_for(&boxes, workload);
        let mut index = GrowableMasks::from_config(&config, boxes.len())?;
        index.build(&boxes)?;
        Ok(Self {
            index,
            boxes,
            config: Some(describe(&config)),
        })
    }

    /// The configuration the chooser picked, for an automatic index.
    pub fn config(&self) -> Option<&str> {
        self.config.as_deref()
    }

    /// The index.
    pub fn index(&self) -> &GrowableMasks<D> {
        &self.index
    }

    /// Adds every box; returns their ids (the lowest free ones, in order).
    pub fn insert(&mut self, flat: &[f32]) -> Outcome<Vec<u32>> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        // Ids fill the lowest free slots, so `len + n` slots always suffice.
        self.index
            .reserve(self.index.len().saturating_add(boxes.len()))?;
        let mut ids = Vec::with_capacity(boxes.len());
        for b in &boxes {
            // Checked above and room reserved: this cannot fail half-way.
            let id = self.index.insert(b)?;
            let slot = id as usize;
            if self.boxes.len() <= slot {
                self.boxes.resize(slot + 1, *b);
            }
            self.boxes[slot] = *b;
            ids.push(id);
        }
        Ok(ids)
    }

    /// Replaces the contents with the `flat` boxes, object `i` getting id `i` (with curve
    /// ids the slots follow the curve, and in sweep order self pairs sweep).
    pub fn build(&mut self, flat: &[f32]) -> Outcome<()> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        self.index.build(&boxes)?;
        self.boxes = boxes;
        Ok(())
    }

    /// Gives object `ids[i]` box `i` of `flat` (a later entry for the same id wins).
    pub fn move_to(&mut self, ids: &[u32], flat: &[f32]) -> Outcome<()> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        if boxes.len() != ids.len() {
            return fail(format!("move: {} ids but {} boxes", ids.len(), boxes.len()));
        }
        self.check_live(ids, "move")?;
        for (&id, b) in ids.iter().zip(&boxes) {
            self.index.move_to(id, b)?;
            self.boxes[id as usize] = *b;
        }
        Ok(())
    }

    /// Removes every object in `ids` (each once).
    pub fn remove(&mut self, ids: &[u32]) -> Outcome<()> {
        self.check_live(ids, "remove")?;
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return fail(format!("remove: id {} is given twice", w[0]));
        }
        for &id in ids {
            self.index.remove(id)?;
        }
        Ok(())
    }

    fn check_live(&self, ids: &[u32], what: &str) -> Outcome<()> {
        match ids.iter().position(|&id| !self.index.contains(id)) {
            Some(i) => fail(format!(
                "{what}: ids[{i}]: {}",
                Error::UnknownId { id: ids[i] }
            )),
            None => Ok(()),
        }
    }

    /// With curve ids, gives the objects new slots along their curve (Hilbert, Morton or sweep
    /// order) from their current boxes; ids do not change. Restores fast pairs after
    /// many moves ([`Masks::sweep_axis`] is back).
    pub fn reorder(&mut self) -> Outcome<()> {
        Ok(self.index.reorder(&self.boxes)?)
    }

    /// The axis the slots are in sweep order along, if they are (then self pairs read
    /// only each object's run of slots).
    pub fn sweep_axis(&self) -> Option<usize> {
        self.index.sweep_axis()
    }

    /// The objects whose boxes overlap the query box (closed boxes) when `exact`, else
    /// the mask candidates (a superset at slice granularity).
    pub fn query_box(&self, flat: &[f32], exact: bool) -> Outcome<Vec<u32>> {
        let query = one_box::<D>(flat, "query")?;
        let mut out = Vec::new();
        self.visit_box(&query, exact, &mut |id| out.push(id))?;
        Ok(out)
    }

    /// Calls `visit` with every answer to one box query. One visitor type for every
    /// caller, so the core's query code is compiled once per dimension, not per caller
    /// (the `.wasm` is smaller).
    fn visit_box(&self, query: &Aabb<D>, exact: bool, visit: &mut dyn FnMut(u32)) -> Outcome<()> {
        let candidates = self.index.overlapping(query)?;
        let mut each = |id| {
            visit(id);
            ControlFlow::<()>::Continue(())
        };
        let _ = if exact {
            candidates.exact(self.boxes.as_slice()).for_each(&mut each)
        } else {
            candidates.for_each(&mut each)
        };
        Ok(())
    }

    /// Many box queries at once: `offsets` (`n + 1`, query `q`'s ids are
    /// `ids[offsets[q]..offsets[q + 1]]`) and `ids`.
    pub fn query_boxes(&self, flat: &[f32], exact: bool) -> Outcome<(Vec<u32>, Vec<u32>)> {
        let queries = boxes_from::<D>(flat, "queries")?;
        let mut offsets = Vec::with_capacity(queries.len() + 1);
        let mut ids = Vec::new();
        offsets.push(0);
        for query in &queries {
            self.visit_box(query, exact, &mut |id| ids.push(id))?;
            offsets.push(u32::try_from(ids.len()).unwrap_or(u32::MAX));
        }
        Ok((offsets, ids))
    }

    /// How many objects each query box overlaps (exactly), one count per query.
    pub fn count_boxes(&self, flat: &[f32]) -> Outcome<Vec<u32>> {
        let queries = boxes_from::<D>(flat, "queries")?;
        let mut counts = Vec::with_capacity(queries.len());
        for query in &queries {
            let mut n = 0u32;
            self.visit_box(query, true, &mut |_| n = n.saturating_add(1))?;
            counts.push(n);
        }
        Ok(counts)
    }

    /// The candidates of one cell (`D` slice indices): the AND of its slice masks.
    pub fn query_cell(&self, cell: &[u32]) -> Outcome<Vec<u32>> {
        let Ok(cell) = <[u32; D]>::try_from(cell) else {
            return fail(format!(
                "cell: one slice index per axis ({D}), got {}",
                cell.len()
            ));
        };
        Ok(self.index.cell(cell)?.iter().collect())
    }

    /// The self pairs `a < b` flat (`[a0, b0, a1, b1, ...]`): exactly overlapping boxes
    /// when `exact`, else the mask candidate pairs.
    pub fn pairs(&self, exact: bool) -> Vec<u32> {
        let mut out = Vec::new();
        self.visit_pairs(exact, &mut |a, b| {
            out.push(a);
            out.push(b);
        });
        out
    }

    /// The number of exactly overlapping pairs.
    pub fn count_pairs(&self) -> usize {
        let mut n = 0;
        self.visit_pairs(true, &mut |_, _| n += 1);
        n
    }

    /// Calls `visit` with every pair (one visitor type, as in [`Masks::visit_box`]).
    fn visit_pairs(&self, exact: bool, visit: &mut dyn FnMut(u32, u32)) {
        let mut each = |a, b| {
            visit(a, b);
            ControlFlow::<()>::Continue(())
        };
        let pairs = self.index.pairs();
        let _ = if exact {
            pairs.exact(self.boxes.as_slice()).for_each(&mut each)
        } else {
            pairs.for_each(&mut each)
        };
    }

    /// Object `id`'s box (`2·D` numbers).
    pub fn box_of(&self, id: u32) -> Outcome<Vec<f32>> {
        if !self.index.contains(id) {
            return Err(Error::UnknownId { id }.into());
        }
        Ok(flat_box(&self.boxes[id as usize]))
    }

    /// The live ids, ascending.
    pub fn ids(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = self.index.ids().collect();
        ids.sort_unstable();
        ids
    }

    /// The core's consistency check, and every object's masks against its box.
    pub fn validate(&self) -> Outcome<()> {
        check_agrees(&self.index, &self.boxes)
    }
}

/// Pair events frame by frame over a fixed set of objects `0..n`.
#[derive(Clone, Debug)]
pub struct Events<const D: usize> {
    phase: BroadPhase<D>,
    config: Option<String>,
}

/// The options the broad phase works best with: summaries and sweep-ordered ids.
pub const BROAD_PHASE_OPTIONS: Options = Options::PLAIN
    .with_summaries(true)
    .with_curve_ids(true)
    .with_id_order(IdOrder::Sweep);

impl<const D: usize> Events<D> {
    /// A broad phase over `grid` and the `flat` boxes (ids `0..n`).
    pub fn new(grid: Grid<D>, flat: &[f32]) -> Outcome<Self> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        Ok(Self {
            phase: BroadPhase::new(grid, BROAD_PHASE_OPTIONS, &boxes)?,
            config: None,
        })
    }

    /// A broad phase whose grid the core's chooser picks for moving boxes and pairs.
    pub fn auto(flat: &[f32]) -> Outcome<Self> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        let workload = Workload {
            moves: 1.0,
            ..Workload::PAIRS
        };
        let config = slicemask_std::auto::choose_for(&boxes, &workload);
        let phase = BroadPhase::new(config.grid()?, BROAD_PHASE_OPTIONS, &boxes)?;
        Ok(Self {
            phase,
            config: Some(describe(&config)),
        })
    }

    /// The configuration the chooser picked, for an automatic broad phase.
    pub fn config(&self) -> Option<&str> {
        self.config.as_deref()
    }

    /// The number of objects.
    pub fn len(&self) -> usize {
        self.phase.boxes().len()
    }

    /// Whether there are no objects.
    pub fn is_empty(&self) -> bool {
        self.phase.boxes().is_empty()
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        self.phase.index().grid()
    }

    /// Moves objects and returns the pairs that started and stopped overlapping, flat.
    pub fn step(&mut self, ids: &[u32], flat: &[f32]) -> Outcome<(Vec<u32>, Vec<u32>)> {
        let boxes = boxes_from::<D>(flat, "boxes")?;
        if boxes.len() != ids.len() {
            return fail(format!("step: {} ids but {} boxes", ids.len(), boxes.len()));
        }
        let n = self.len();
        if let Some(i) = ids.iter().position(|&id| id as usize >= n) {
            return fail(format!(
                "step: ids[{i}]: {}",
                Error::UnknownId { id: ids[i] }
            ));
        }
        let moves: Vec<(ObjectId, Aabb<D>)> = ids.iter().copied().zip(boxes).collect();
        let PairEvents { started, stopped } = self.phase.step(&moves)?;
        Ok((flat_pairs(&started), flat_pairs(&stopped)))
    }

    /// Every overlapping pair now, `a < b`, sorted, flat.
    pub fn pairs(&self) -> Vec<u32> {
        flat_pairs(&self.phase.pairs())
    }

    /// The core's consistency check, every object's masks against its box, and the kept
    /// pairs against the index's exact pairs.
    pub fn validate(&self) -> Outcome<()> {
        check_agrees(self.phase.index(), self.phase.boxes())?;
        // The index's exact pairs are the kept ones: as many, and each one kept.
        let mut fresh = 0usize;
        let mut missing = None;
        let _ = self
            .phase
            .index()
            .pairs()
            .exact(self.phase.boxes())
            .for_each(|a, b| {
                fresh += 1;
                if self.phase.partners(a).binary_search(&b).is_err() {
                    missing = Some((a, b));
                }
                ControlFlow::<()>::Continue(())
            });
        let kept: usize = (0..self.len() as u32)
            .map(|a| self.phase.partners(a).iter().filter(|&&b| b > a).count())
            .sum();
        if let Some((a, b)) = missing {
            return fail(format!(
                "inconsistent broad phase: pair ({a}, {b}) is not kept"
            ));
        }
        if fresh != kept {
            return fail(format!(
                "inconsistent broad phase: {kept} pairs kept, the index has {fresh}"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A few boxes by hand: 0 and 1 overlap, 2 is apart, 3 touches 2 at a face.
    const BOXES: [f32; 16] = [
        0.1, 0.1, 0.3, 0.3, //
        0.2, 0.2, 0.4, 0.4, //
        0.6, 0.6, 0.7, 0.7, //
        0.7, 0.1, 0.9, 0.6,
    ];

    fn masks() -> Masks<2> {
        let grid = grid_from::<2>(&[0.0, 0.0, 1.0, 1.0], &[8, 8]).unwrap();
        let mut m = Masks::new(grid, Options::PLAIN).unwrap();
        assert_eq!(m.insert(&BOXES).unwrap(), [0, 1, 2, 3]);
        m
    }

    #[test]
    fn queries_answer_the_hand_scene() {
        let m = masks();
        assert_eq!(
            m.query_box(&[0.25, 0.25, 0.26, 0.26], true).unwrap(),
            [0, 1]
        );
        assert_eq!(
            m.query_box(&[0.5, 0.5, 0.55, 0.55], true).unwrap(),
            Vec::<u32>::new()
        );
        // Faces touch: closed boxes overlap.
        assert_eq!(m.pairs(true), [0, 1, 2, 3]);
        assert_eq!(m.count_pairs(), 2);
        // Cell (1, 1) is [0.125, 0.25)^2: boxes 0 and 1 cover it.
        assert_eq!(m.query_cell(&[1, 1]).unwrap(), [0, 1]);
        let (offsets, ids) = m
            .query_boxes(&[0.0, 0.0, 1.0, 1.0, 0.65, 0.65, 0.66, 0.66], true)
            .unwrap();
        assert_eq!(offsets, [0, 4, 5]);
        assert_eq!(ids[4], 2);
        assert_eq!(m.count_boxes(&[0.0, 0.0, 1.0, 1.0]).unwrap(), [4]);
        m.validate().unwrap();
    }

    #[test]
    fn failed_batches_change_nothing() {
        let mut m = masks();
        let before = (m.ids(), m.pairs(false), m.box_of(3).unwrap());
        let nan = [0.1, 0.1, 0.2, 0.2, 0.1, f32::NAN, 0.2, 0.2];
        let e = m.insert(&nan).unwrap_err();
        assert_eq!(e.0, "boxes: box 1: coordinate on axis 1 is NaN or infinite");
        assert!(m
            .move_to(&[0, 9], &BOXES[..8])
            .unwrap_err()
            .0
            .contains("object id 9 is not live"));
        assert!(m
            .move_to(&[0], &BOXES[..8])
            .unwrap_err()
            .0
            .contains("1 ids but 2 boxes"));
        assert!(m
            .remove(&[1, 1])
            .unwrap_err()
            .0
            .contains("id 1 is given twice"));
        assert!(m
            .remove(&[1, 7])
            .unwrap_err()
            .0
            .contains("object id 7 is not live"));
        assert!(m.query_cell(&[8, 0]).is_err());
        assert_eq!((m.ids(), m.pairs(false), m.box_of(3).unwrap()), before);
        m.validate().unwrap();
        // Removed ids come back first.
        m.remove(&[1, 2]).unwrap();
        assert_eq!(m.insert(&BOXES[..8]).unwrap(), [1, 2]);
        m.validate().unwrap();
    }

    #[test]
    fn broad_phase_events_follow_a_move() {
        let grid = grid_from::<2>(&[0.0, 0.0, 1.0, 1.0], &[8, 8]).unwrap();
        let mut e = Events::new(grid, &BOXES).unwrap();
        assert_eq!(e.pairs(), [0, 1, 2, 3]);
        // Box 2 moves away from 3 and onto 0.
        let (started, stopped) = e.step(&[2], &[0.25, 0.25, 0.35, 0.35]).unwrap();
        assert_eq!(started, [0, 2, 1, 2]);
        assert_eq!(stopped, [2, 3]);
        assert_eq!(e.pairs(), [0, 1, 0, 2, 1, 2]);
        assert!(e
            .step(&[4], &BOXES[..4])
            .unwrap_err()
            .0
            .contains("object id 4 is not live"));
        e.validate().unwrap();
    }

    #[test]
    fn arguments_of_the_wrong_shape_are_named() {
        assert!(grid_from::<3>(&[0.0; 5], &[1, 1, 1])
            .unwrap_err()
            .0
            .starts_with("domain:"));
        assert!(grid_from::<3>(&[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &[1, 1])
            .unwrap_err()
            .0
            .starts_with("slices:"));
        assert!(workload_named("rays").is_err());
        assert_eq!(workload_named("pairs").unwrap(), Workload::PAIRS);
    }
}
