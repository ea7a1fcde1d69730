//! RM: a residency mask per object, one bit per cell.

use std::ops::ControlFlow;

use crate::{IdVisitor, PairVisitor, SpatialIndex};
use slicemask::{Aabb, CellRange, Error, Grid, ObjectId};

use super::Objects;

/// Residency masks: object `i` keeps a row of `M^k` bits, bit `c` set iff it touches cell
/// `c`. Q1 reads a row; Q2 tests one bit in every row, as the paper says.
#[derive(Clone, Debug)]
pub struct ResidencyMasks<const D: usize> {
    grid: Grid<D>,
    /// Words per row: `ceil(M^k / 64)`.
    row_words: usize,
    rows: Vec<u64>,
    /// Which ids are live; the rows hold the rest.
    objects: Objects<()>,
}

impl<const D: usize> ResidencyMasks<D> {
    /// An empty index. Fails if the cells cannot be counted in a `usize`
    /// ([`Error::TooManyCells`]); rows too big for memory fail at insert.
    pub fn new(grid: Grid<D>) -> Result<Self, Error> {
        let cells = super::addressable_cells(&grid)?;
        Ok(Self {
            grid,
            row_words: cells.div_ceil(64),
            rows: Vec::new(),
            objects: Objects::default(),
        })
    }

    /// The row of object `id` (a live one).
    pub fn row(&self, id: ObjectId) -> Result<&[u64], Error> {
        self.check_live(id)?;
        let start = id as usize * self.row_words;
        Ok(&self.rows[start..start + self.row_words])
    }

    fn check_live(&self, id: ObjectId) -> Result<(), Error> {
        self.objects.get(id)
    }

    fn has(&self, id: ObjectId, cell: u64) -> bool {
        let word = self.rows[id as usize * self.row_words + (cell / 64) as usize];
        word >> (cell % 64) & 1 == 1
    }

    /// Reserves memory for `rows` rows (a row is `M^k` bits, so a few objects on a fine
    /// grid may not fit), or [`Error::AllocationFailed`] with nothing changed.
    fn make_room(&mut self, rows: usize) -> Result<(), Error> {
        let failed = |words: usize| Error::AllocationFailed {
            bytes: words.saturating_mul(8),
        };
        let words = rows.checked_mul(self.row_words).ok_or(failed(usize::MAX))?;
        self.rows
            .try_reserve(words.saturating_sub(self.rows.len()))
            .map_err(|_| failed(words))?;
        self.objects.try_reserve(rows).map_err(|_| failed(rows))
    }

    fn write_row(&mut self, id: ObjectId, range: Option<&CellRange<D>>) {
        let id = id as usize;
        if self.rows.len() < (id + 1) * self.row_words {
            self.rows.resize((id + 1) * self.row_words, 0);
        }
        let row = &mut self.rows[id * self.row_words..(id + 1) * self.row_words];
        row.fill(0);
        if let Some(range) = range {
            for cell in range.cells() {
                let c = self.grid.cell_index(cell);
                row[(c / 64) as usize] |= 1 << (c % 64);
            }
        }
    }

    fn live_ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        self.objects.live().map(|(id, ())| id)
    }
}

impl<const D: usize> SpatialIndex<D> for ResidencyMasks<D> {
    grid_and_objects!("RM");
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let range = self.grid.cover(b)?;
        self.make_room(self.objects.slots() + 1)?;
        let id = self.objects.insert(());
        self.write_row(id, Some(&range));
        Ok(id)
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        self.objects.remove(id)?;
        self.write_row(id, None);
        Ok(())
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let range = self.grid.cover(b)?;
        self.check_live(id)?;
        self.write_row(id, Some(&range));
        Ok(())
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        let ranges = super::cover_all(&self.grid, boxes)?;
        self.make_room(boxes.len())?;
        self.rows.clear();
        for (id, range) in ranges.iter().enumerate() {
            self.write_row(id as ObjectId, Some(range));
        }
        self.objects.rebuild(ranges.iter().map(|_| ()));
        Ok(())
    }
    fn clear(&mut self) {
        self.rows.clear();
        self.objects.clear();
    }
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        self.grid.check_cell(cell)?;
        let c = self.grid.cell_index(cell);
        Ok(self
            .live_ids()
            .filter(|&id| self.has(id, c))
            .try_for_each(&mut *visit))
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut IdVisitor<'_>,
    ) -> Result<ControlFlow<()>, Error> {
        let q = self.grid.cover(query)?;
        let hit = |&id: &ObjectId| {
            q.cells()
                .any(|cell| self.has(id, self.grid.cell_index(cell)))
        };
        Ok(self.live_ids().filter(hit).try_for_each(&mut *visit))
    }
    fn cells_of(&self, id: ObjectId) -> Result<CellRange<D>, Error> {
        let row = self.row(id)?;
        // The bounding range of the set cells: the row holds exactly a box of cells.
        let mut range = CellRange {
            lo: [u32::MAX; D],
            hi: [0; D],
        };
        let slices = self.grid.slices();
        for (w, &word) in row.iter().enumerate() {
            let mut word = word;
            while word != 0 {
                let mut c = (64 * w) as u64 + u64::from(word.trailing_zeros());
                word &= word - 1;
                for axis in 0..D {
                    let s = (c % u64::from(slices[axis])) as u32;
                    c /= u64::from(slices[axis]);
                    range.lo[axis] = range.lo[axis].min(s);
                    range.hi[axis] = range.hi[axis].max(s);
                }
            }
        }
        Ok(range)
    }
    fn visit_pairs(&self, visit: &mut PairVisitor<'_>) -> ControlFlow<()> {
        let ids: Vec<ObjectId> = self.live_ids().collect();
        for (i, &a) in ids.iter().enumerate() {
            let ra = &self.rows[a as usize * self.row_words..][..self.row_words];
            for &b in &ids[i + 1..] {
                let rb = &self.rows[b as usize * self.row_words..][..self.row_words];
                if ra.iter().zip(rb).any(|(x, y)| x & y != 0) {
                    visit(a, b)?;
                }
            }
        }
        ControlFlow::Continue(())
    }
    fn memory_bytes(&self) -> usize {
        self.rows.capacity() * 8 + self.objects.heap_bytes()
    }
}

impl<const D: usize> ResidencyMasks<D> {
    /// Bytes of the rows alone (what the paper's formula counts): `p · ceil(M^k/64) · 8`.
    pub fn row_bytes(&self) -> usize {
        self.objects.len() * self.row_words * 8
    }
}
