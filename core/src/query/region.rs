//! Candidates of a box, at slice granularity: on each axis the OR of the slices the box
//! covers, ANDed over the axes. Also the exact filter (the paper's `DET_TEST`).

use core::ops::ControlFlow;

use crate::index::ObjectId;
use crate::kernel::{BitVisitor, Kernel};
use crate::{Aabb, BinaryMasks, CellRange, Error, Storage};

/// Words evaluated per step of a region query: two stack buffers of this many words.
const CHUNK: usize = 64;

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Calls `visit` with every candidate of box `query` (every object whose slices meet
    /// the query's slices on every axis), in increasing id order, until `Break`.
    pub fn for_each_in_box(
        &self,
        query: &Aabb<D>,
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        let range = self.grid.cover(query)?;
        Ok(self.visit_range(&range, 0, &mut |i| visit(i as ObjectId)))
    }

    /// Number of candidates of box `query`.
    pub fn count_in_box(&self, query: &Aabb<D>) -> Result<usize, Error> {
        let range = self.grid.cover(query)?;
        Ok(self.count_range(&range, 0))
    }

    /// Number of candidates of a slice range with id at least `first_id`.
    pub(crate) fn count_range(&self, range: &CellRange<D>, first_id: usize) -> usize {
        let mut n = 0u64;
        let _ = self.each_chunk(range, first_id, |words, _| {
            n += self.kernel.popcount(words);
            ControlFlow::Continue(())
        });
        n as usize
    }

    /// Whether box `query` has any candidate; stops at the first non-zero chunk.
    pub fn any_in_box(&self, query: &Aabb<D>) -> Result<bool, Error> {
        let range = self.grid.cover(query)?;
        let found = self.each_chunk(&range, 0, |words, _| {
            if self.kernel.any(words) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        Ok(found.is_break())
    }

    /// Writes the candidate mask of box `query` (`W` words, bit `i` = object `i`) to `dst`.
    pub fn box_mask_into(&self, query: &Aabb<D>, dst: &mut [u64]) -> Result<(), Error> {
        let range = self.grid.cover(query)?;
        self.check_out_len(dst)?;
        let _ = self.each_chunk(&range, 0, |words, base| {
            dst[base / 64..base / 64 + words.len()].copy_from_slice(words);
            ControlFlow::Continue(())
        });
        Ok(())
    }

    pub(crate) fn check_out_len(&self, dst: &[u64]) -> Result<(), Error> {
        if dst.len() == self.words_per_mask() {
            Ok(())
        } else {
            Err(Error::BufferSize {
                expected: self.words_per_mask(),
                got: dst.len(),
            })
        }
    }

    /// The exact answer when the caller holds the boxes (`boxes[id]` is object `id`'s box):
    /// the candidates of `query` whose box really overlaps it. Ids past `boxes` are skipped.
    pub fn for_each_overlapping(
        &self,
        query: &Aabb<D>,
        boxes: &[Aabb<D>],
        mut visit: impl FnMut(ObjectId) -> ControlFlow<()>,
    ) -> Result<ControlFlow<()>, Error> {
        self.for_each_in_box(query, |id| match boxes.get(id as usize) {
            Some(b) if b.intersects(query) => visit(id),
            _ => ControlFlow::Continue(()),
        })
    }

    /// Visits the candidates of a slice range whose id is at least `first_id`.
    pub(crate) fn visit_range(
        &self,
        range: &CellRange<D>,
        first_id: usize,
        visit: &mut BitVisitor<'_>,
    ) -> ControlFlow<()> {
        self.each_chunk(range, first_id, |words, base| {
            self.kernel.for_each_set_bit(words, base, visit)
        })
    }

    /// Evaluates the region `range` chunk by chunk from the word holding `first_id` (lower
    /// ids masked off), handing each chunk of result words and its first bit index to
    /// `step`. A single cell takes the fused path with no intermediate words.
    pub(crate) fn each_chunk(
        &self,
        range: &CellRange<D>,
        first_id: usize,
        mut step: impl FnMut(&[u64], usize) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let w = self.words_per_mask();
        let first_word = first_id / 64;
        let head_mask = !0u64 << (first_id % 64);
        if first_word >= w {
            return ControlFlow::Continue(());
        }
        if w == 1 {
            let word = self.region_word(range, 0) & head_mask;
            return step(&[word], 0);
        }
        let mut acc = [0u64; CHUNK];
        let mut tmp = [0u64; CHUNK];
        let mut start = first_word;
        while start < w {
            let n = CHUNK.min(w - start);
            let acc = &mut acc[..n];
            self.union_of_slices(0, range, start, acc);
            for axis in 1..D {
                if range.lo[axis] == range.hi[axis] {
                    let m = &self.mask(axis, range.lo[axis])[start..start + n];
                    self.kernel.and_into(acc, m);
                } else {
                    let tmp = &mut tmp[..n];
                    self.union_of_slices(axis, range, start, tmp);
                    self.kernel.and_into(acc, tmp);
                }
            }
            if start == first_word {
                acc[0] &= head_mask;
            }
            step(acc, 64 * start)?;
            start += n;
        }
        ControlFlow::Continue(())
    }

    /// `out = OR of the slices range.lo[axis]..=range.hi[axis]`, words `start..start+len`.
    #[inline]
    fn union_of_slices(&self, axis: usize, range: &CellRange<D>, start: usize, out: &mut [u64]) {
        let n = out.len();
        out.copy_from_slice(&self.mask(axis, range.lo[axis])[start..start + n]);
        for s in range.lo[axis] + 1..=range.hi[axis] {
            self.kernel
                .or_into(out, &self.mask(axis, s)[start..start + n]);
        }
    }

    /// Word `i` of the region's candidate mask, computed directly (the one-word path).
    #[inline(always)]
    fn region_word(&self, range: &CellRange<D>, i: usize) -> u64 {
        (0..D).fold(!0u64, |acc, axis| {
            let any =
                (range.lo[axis]..=range.hi[axis]).fold(0u64, |o, s| o | self.mask(axis, s)[i]);
            acc & any
        })
    }
}
