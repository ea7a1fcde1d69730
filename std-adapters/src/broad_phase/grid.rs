//! [`GridBroadPhase`]: pair events over a grid of cells, each box entered in every cell it
//! overlaps, so a frame costs a few short cell scans per moved object.

use slicemask::tiling::{Extent, Span, Tiling};
use slicemask::{Aabb, Error, ObjectId, MAX_DIMS};
use wide::{f32x8, i32x8, CmpEq, CmpGe, CmpLe};

use super::{ColumnPairs, PairEvents, Partners};

/// Cell edge in mean box widths. Measured at 10^4 uniform boxes, 10% moved per frame
/// (AMD EPYC, one run): 2 and 4 were slower than 3.
const CELL_WIDTHS: f32 = 3.0;

/// Most entries per box on average before the cells are coarsened (a few very large
/// boxes would otherwise be entered in many cells).
const ENTRIES_PER_BOX: usize = 4;

/// The frame API of [`BroadPhase`](super::BroadPhase) over a grid of cells instead of a
/// mask index. The cells (about three mean box widths on each axis, fixed when it is
/// built) hold every box that overlaps them; a moved object leaves the cells it no longer
/// overlaps, enters the new ones and is updated in place in the rest, and its partners
/// are the entries of its cells that overlap it. Each pair is found once, in the cell
/// holding the lower corner of the two boxes' intersection (one flag bit per axis per
/// entry: "this cell holds my lower face on that axis"), so nothing is deduplicated.
/// Boxes outside the first scene's extent go to the edge cells (correct, but those cells
/// fill up): build a new one when the scene has changed shape. Closed boxes: touching
/// faces overlap.
///
/// ```
/// use slicemask_std::broad_phase::GridBroadPhase;
/// use slicemask_std::Aabb;
///
/// let boxes = [Aabb::new([0.0, 0.0], [1.0, 1.0]), Aabb::new([3.0, 0.0], [4.0, 1.0])];
/// let mut world = GridBroadPhase::new(&boxes)?;
/// assert!(world.pairs().is_empty());
/// let events = world.step(&[(1, Aabb::new([0.5, 0.0], [1.5, 1.0]))])?;
/// assert_eq!(events.started, [(0, 1)]);
/// assert!(events.stopped.is_empty());
/// # Ok::<(), slicemask_std::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct GridBroadPhase<const D: usize> {
    cells: Tiling<D>,
    /// Each cell's entries, in no order.
    entries: Vec<Cell<D>>,
    boxes: Vec<Aabb<D>>,
    /// Each box's cells, kept so a move does not recompute its old ones.
    spans: Vec<Span<D>>,
    partners: Partners,
    /// Scratch of a move: the old and the new box's cells with their flags.
    was: Vec<(usize, u32)>,
    is: Vec<(usize, u32)>,
    /// Scratch of a frame: the moved objects' final boxes (by index in the frame's
    /// order) and one object's hits.
    finals: Vec<Aabb<D>>,
    hits: Vec<ObjectId>,
}

/// Entries per block of a cell: tested together into one bit mask.
const LANES: usize = 8;

/// How many moved objects ahead a frame warms the cache for.
const LOOKAHEAD: usize = 2;

/// A cell's entries, [`LANES`] per block as structure-of-arrays (the faces of each axis
/// side by side, so one block's test is a few vector comparisons); the unused lanes of
/// the last block are empty boxes (`lo = +inf`, `hi = -inf`) that overlap nothing.
#[derive(Clone, Debug, Default)]
struct Cell<const D: usize> {
    blocks: Vec<Block<D>>,
    len: usize,
}

#[derive(Clone, Copy, Debug)]
struct Block<const D: usize> {
    lo: [[f32; LANES]; D],
    hi: [[f32; LANES]; D],
    /// `id << D | flags` per lane; bit `a` of the flags says the cell holds the box's
    /// lower face on axis `a`.
    words: [u32; LANES],
}

impl<const D: usize> Block<D> {
    const EMPTY: Self = Self {
        lo: [[f32::INFINITY; LANES]; D],
        hi: [[f32::NEG_INFINITY; LANES]; D],
        words: [0; LANES],
    };

    fn write(&mut self, lane: usize, b: &Aabb<D>, word: u32) {
        for axis in 0..D {
            self.lo[axis][lane] = b.lo[axis];
            self.hi[axis][lane] = b.hi[axis];
        }
        self.words[lane] = word;
    }

    /// Bit `k` set iff lane `k` overlaps `q` and its pair with the entry flagged `flags`
    /// is reported by this cell. Written with `wide` (SSE2 on every x86-64, NEON on
    /// aarch64): the same loop over arrays compiled to a lane-by-lane mask fold.
    #[inline(always)]
    fn hits(&self, q: &Aabb<D>, flags: u32) -> u32 {
        let all = i32x8::splat((1 << D) - 1);
        let words = i32x8::new(self.words.map(|w| w as i32));
        let reported = ((words | i32x8::splat(flags as i32)) & all).cmp_eq(all);
        let mut overlap = f32x8::splat(0.0).cmp_eq(f32x8::splat(0.0));
        for axis in 0..D {
            let lo = f32x8::new(self.lo[axis]);
            let hi = f32x8::new(self.hi[axis]);
            overlap &= lo.cmp_le(f32x8::splat(q.hi[axis])) & hi.cmp_ge(f32x8::splat(q.lo[axis]));
        }
        (overlap.move_mask() & reported.move_mask()) as u32
    }
}

impl<const D: usize> Cell<D> {
    fn push(&mut self, b: &Aabb<D>, word: u32) {
        let (block, lane) = (self.len / LANES, self.len % LANES);
        if block == self.blocks.len() {
            self.blocks.push(Block::EMPTY);
        }
        if let Some(at) = self.blocks.get_mut(block) {
            at.write(lane, b, word);
            self.len += 1;
        }
    }

    /// Where object `id`'s entry is: `(block, lane)`.
    fn find(&self, id: ObjectId) -> Option<(usize, usize)> {
        self.blocks.iter().enumerate().find_map(|(i, block)| {
            let words = i32x8::new(block.words.map(|w| (w >> D) as i32));
            let mask = words.cmp_eq(i32x8::splat(id as i32)).move_mask() as u32;
            // Empty lanes hold word 0, which names object 0 too: only live lanes count.
            let live = self.len.saturating_sub(i * LANES).min(LANES);
            let mask = mask & ((1u32 << live) - 1);
            (mask != 0).then(|| (i, mask.trailing_zeros() as usize))
        })
    }

    fn rewrite(&mut self, id: ObjectId, b: &Aabb<D>, word: u32) {
        if let Some((i, k)) = self.find(id) {
            self.blocks[i].write(k, b, word);
        }
    }

    /// Removes object `id`'s entry: the last entry takes its place.
    fn remove(&mut self, id: ObjectId) {
        let Some((i, k)) = self.find(id) else {
            return;
        };
        let last = self.len - 1;
        let (li, lk) = (last / LANES, last % LANES);
        let moved = self.blocks[li];
        let target = &mut self.blocks[i];
        for axis in 0..D {
            target.lo[axis][k] = moved.lo[axis][lk];
            target.hi[axis][k] = moved.hi[axis][lk];
        }
        target.words[k] = moved.words[lk];
        let tail = &mut self.blocks[li];
        for axis in 0..D {
            tail.lo[axis][lk] = f32::INFINITY;
            tail.hi[axis][lk] = f32::NEG_INFINITY;
        }
        tail.words[lk] = 0;
        self.len = last;
        if lk == 0 {
            self.blocks.pop();
        }
    }

    /// Pushes the objects (not `id`) whose entries overlap `q` and whose pair with `id`
    /// this cell reports (`flags` are `q`'s in this cell).
    #[inline]
    fn partners(&self, q: &Aabb<D>, id: ObjectId, flags: u32, found: &mut Vec<ObjectId>) {
        for block in &self.blocks {
            let mut hits = block.hits(q, flags);
            while hits != 0 {
                let k = hits.trailing_zeros() as usize;
                hits &= hits - 1;
                let b = block.words[k] >> D;
                if b != id {
                    found.push(b);
                }
            }
        }
    }

    fn len(&self) -> usize {
        self.len
    }
}

impl<const D: usize> GridBroadPhase<D> {
    /// Enters `boxes` (box `i` is object `i`) in their cells and finds every overlapping
    /// pair. Errors: a NaN, infinite or inverted box ([`Error::NonFinite`],
    /// [`Error::InvertedBox`]), more boxes than ids with `D` flag bits can name
    /// ([`Error::CapacityExhausted`]).
    pub fn new(boxes: &[Aabb<D>]) -> Result<Self, Error> {
        const { assert!(D >= 1 && D <= MAX_DIMS, "1 to MAX_DIMS axes") };
        let most = (u32::MAX >> D) as usize;
        if boxes.len() > most {
            return Err(Error::CapacityExhausted { capacity: most });
        }
        let extent = Extent::of(boxes)?;
        let (cells, _) = Tiling::new(boxes, &extent, [true; D], CELL_WIDTHS, ENTRIES_PER_BOX);
        let mut entries = vec![Cell::default(); cells.tile_count()];
        let spans: Vec<Span<D>> = boxes.iter().map(|b| cells.span(b)).collect();
        for (id, (b, span)) in boxes.iter().zip(&spans).enumerate() {
            cells.for_each_tile(span, |c, flags| {
                if let Some(cell) = entries.get_mut(c) {
                    cell.push(b, (id as ObjectId) << D | flags);
                }
            });
        }
        Ok(Self {
            cells,
            entries,
            boxes: boxes.to_vec(),
            spans,
            // The first pair set by the column sweep (the fastest here for all pairs).
            partners: Partners::of(&ColumnPairs::new(boxes)?),
            was: Vec::new(),
            is: Vec::new(),
            finals: Vec::new(),
            hits: Vec::new(),
        })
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

    /// Cells per axis (fixed when built).
    pub fn cells_per_axis(&self) -> [u32; D] {
        self.cells.tiles()
    }

    /// Entries in the cells (boxes counted once per cell they overlap).
    pub fn entries(&self) -> usize {
        self.entries.iter().map(Cell::len).sum()
    }

    /// Moves objects (`(id, new box)`; a later move of the same id wins) and reports the
    /// pairs that started and stopped overlapping. Every move is checked first: an
    /// unknown id ([`Error::UnknownId`]) or a NaN, infinite or inverted box is an error
    /// and nothing changes.
    pub fn step(&mut self, moves: &[(ObjectId, Aabb<D>)]) -> Result<PairEvents, Error> {
        for (id, b) in moves {
            if *id as usize >= self.boxes.len() {
                return Err(Error::UnknownId { id: *id });
            }
            b.check()?;
        }
        self.partners.begin(moves);
        // Each moved object's final box (a later move of the same id wins).
        self.finals
            .resize(self.partners.order.len(), Aabb::new([0.0; D], [0.0; D]));
        for &(id, b) in moves {
            self.finals[self.partners.moved[id as usize] as usize] = b;
        }
        // One pass: each moved object goes to its new cells and at once reads them (still
        // in cache) for partners. Objects moved earlier in the pass are already where
        // they end; those moved later are not yet, so a pair with one of them is left to
        // the later object, which records it for both.
        let mut warm = 0u32;
        // The new spans `touch` computed for the moves ahead, by move number modulo the
        // ring's length: each move's span is computed once.
        let mut ahead_spans = [None; LOOKAHEAD + 1];
        for k in 0..self.partners.order.len() {
            let ahead = k + LOOKAHEAD;
            if let (Some(&next), Some(to)) =
                (self.partners.order.get(ahead), self.finals.get(ahead))
            {
                let (touched, span) = self.touch(next, to);
                warm ^= touched;
                ahead_spans[ahead % ahead_spans.len()] = Some(span);
            }
            let (m, b) = (self.partners.order[k], self.finals[k]);
            let new = ahead_spans[k % ahead_spans.len()]
                .take()
                .unwrap_or_else(|| self.cells.span(&b));
            self.move_entries(m, &b, new);
            self.boxes[m as usize] = b;
            // `move_entries` left the new box's cells in `is`.
            let (entries, partners, hits) = (&self.entries, &mut self.partners, &mut self.hits);
            hits.clear();
            for &(c, flags) in &self.is {
                if let Some(cell) = entries.get(c) {
                    cell.partners(&b, m, flags, hits);
                }
            }
            for &other in hits.iter() {
                match partners.moved[other as usize] {
                    Partners::UNMOVED => partners.found[k].push(other),
                    j if (j as usize) < k => {
                        partners.found[k].push(other);
                        partners.found[j as usize].push(m);
                    }
                    _ => {}
                }
            }
        }
        core::hint::black_box(warm);
        Ok(self.partners.finish())
    }

    /// Reads the first entry word of the first cell of object `id`'s old and new box, so
    /// that those lines are on their way into the cache before the move needs them.
    /// Returns what it read (to keep the reads) and the new box's span.
    #[inline(always)]
    fn touch(&self, id: ObjectId, to: &Aabb<D>) -> (u32, Span<D>) {
        let mut warm = 0;
        let new = self.cells.span(to);
        for span in [self.spans.get(id as usize).copied(), Some(new)]
            .into_iter()
            .flatten()
        {
            let cell = self.cells.first_tile(&span);
            if let Some(block) = self.entries.get(cell).and_then(|c| c.blocks.first()) {
                warm ^= block.words[0];
            }
        }
        (warm, new)
    }

    /// Object `id`'s entries from its current box to `b` (whose span is `new`): out of
    /// the cells it leaves, into the ones it enters, rewritten in the ones it keeps.
    /// Leaves the new cells in `is`.
    fn move_entries(&mut self, id: ObjectId, b: &Aabb<D>, new: Span<D>) {
        let old = self.spans[id as usize];
        self.spans[id as usize] = new;
        let (was, is) = (&mut self.was, &mut self.is);
        is.clear();
        self.cells
            .for_each_tile(&new, |c, flags| is.push((c, flags)));
        if old == new {
            // The common case of a small move: the same cells.
            for &(c, flags) in is.iter() {
                self.entries[c].rewrite(id, b, id << D | flags);
            }
            return;
        }
        was.clear();
        self.cells
            .for_each_tile(&old, |c, flags| was.push((c, flags)));
        // Both lists ascend by cell: one merge.
        let (mut i, mut j) = (0, 0);
        loop {
            match (was.get(i), is.get(j)) {
                (Some(&(cw, _)), Some(&(cn, flags))) if cw == cn => {
                    self.entries[cw].rewrite(id, b, id << D | flags);
                    i += 1;
                    j += 1;
                }
                (Some(&(cw, _)), next) if next.is_none_or(|&(cn, _)| cw < cn) => {
                    self.entries[cw].remove(id);
                    i += 1;
                }
                (_, Some(&(cn, flags))) => {
                    self.entries[cn].push(b, id << D | flags);
                    j += 1;
                }
                (None, None) => break,
                // Unreachable: `(Some, None)` is the second arm.
                (Some(_), None) => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    fn recomputed<const D: usize>(boxes: &[Aabb<D>]) -> BTreeSet<(ObjectId, ObjectId)> {
        ColumnPairs::new(boxes)
            .expect("valid boxes")
            .pairs()
            .into_iter()
            .collect()
    }

    #[test]
    fn events_are_the_difference_of_the_pair_sets() {
        let mut boxes: Vec<Aabb<2>> = (0..40)
            .map(|i| {
                let (x, y) = ((i % 8) as f32, (i / 8) as f32);
                Aabb::new([x, y], [x + 0.9, y + 0.9])
            })
            .collect();
        let mut world = GridBroadPhase::new(&boxes).expect("boxes");
        assert_eq!(
            world.pairs().into_iter().collect::<BTreeSet<_>>(),
            recomputed(&boxes)
        );
        for frame in 0..20 {
            let before: BTreeSet<_> = world.pairs().into_iter().collect();
            let moves: Vec<(ObjectId, Aabb<2>)> = (0..40)
                .filter(|i| (i + frame) % 3 == 0)
                .map(|i| {
                    // Up to 3 widths: across cells, and out of the first extent.
                    let d = ((i * 7 + frame * 5) % 13) as f32 * 0.5 - 3.0;
                    let b = boxes[i as usize];
                    (
                        i,
                        Aabb::new([b.lo[0] + d, b.lo[1] - d], [b.hi[0] + d, b.hi[1] - d]),
                    )
                })
                .collect();
            let events = world.step(&moves).expect("moves");
            for &(id, b) in &moves {
                boxes[id as usize] = b;
            }
            let after = recomputed(&boxes);
            assert_eq!(world.pairs().into_iter().collect::<BTreeSet<_>>(), after);
            let started: BTreeSet<_> = events.started.iter().copied().collect();
            let stopped: BTreeSet<_> = events.stopped.iter().copied().collect();
            assert_eq!(started.len(), events.started.len(), "a pair reported twice");
            assert_eq!(stopped.len(), events.stopped.len(), "a pair reported twice");
            assert_eq!(started, after.difference(&before).copied().collect());
            assert_eq!(stopped, before.difference(&after).copied().collect());
            assert_eq!(
                world.entries(),
                boxes
                    .iter()
                    .map(|b| world.cells.span(b).tiles())
                    .sum::<usize>()
            );
        }
    }
}
