//! A BM index whose capacity grows on demand: the core's index over `Vec` storage.

use std::ops::Deref;

use slicemask::storage::MAX_WORDS;
use slicemask::{Aabb, BinaryMasks, Error, Grid, Kernel, ObjectId, Storage};

use crate::DefaultKernel;

/// Words on the heap: the live mask and the slice masks, `W` words each.
#[derive(Clone, Debug)]
pub struct VecStorage {
    live: Vec<u64>,
    masks: Vec<u64>,
}

impl VecStorage {
    /// Zeroed storage for `capacity` objects (rounded up to 64) over `total_slices` slices.
    pub fn new(total_slices: usize, capacity: usize) -> Self {
        let w = capacity.div_ceil(64).max(1);
        Self {
            live: vec![0; w],
            masks: vec![0; w * total_slices],
        }
    }
}

impl Storage for VecStorage {
    fn words_per_mask(&self) -> usize {
        self.live.len()
    }
    fn parts(&self) -> (&[u64], &[u64]) {
        (&self.live, &self.masks)
    }
    fn parts_mut(&mut self) -> (&mut [u64], &mut [u64]) {
        (&mut self.live, &mut self.masks)
    }
}

/// Binary Masks with subdivisions and capacity chosen at run time; the capacity doubles
/// when an insert or build needs it. Queries are the core's, through `Deref`.
#[derive(Clone, Debug)]
pub struct GrowableMasks<const D: usize, K: Kernel = DefaultKernel> {
    inner: BinaryMasks<D, VecStorage, K>,
}

impl<const D: usize> GrowableMasks<D> {
    /// An empty index with room for 64 objects, using the dispatched kernel.
    pub fn new(grid: Grid<D>) -> Self {
        Self::with_capacity(grid, 64).expect("one word per mask always fits a valid grid")
    }

    /// An empty index with room for `capacity` objects, using the dispatched kernel.
    pub fn with_capacity(grid: Grid<D>, capacity: usize) -> Result<Self, Error> {
        Self::with_capacity_and_kernel(grid, capacity, DefaultKernel::default())
    }
}

impl<const D: usize, K: Kernel> GrowableMasks<D, K> {
    /// An empty index with room for `capacity` objects, using `kernel`.
    pub fn with_capacity_and_kernel(
        grid: Grid<D>,
        capacity: usize,
        kernel: K,
    ) -> Result<Self, Error> {
        check_capacity(capacity)?;
        let storage = VecStorage::new(grid.total_slices(), capacity);
        let inner = BinaryMasks::new(grid, storage)?.with_kernel(kernel);
        Ok(Self { inner })
    }

    /// The core index inside.
    pub fn as_inner(&self) -> &BinaryMasks<D, VecStorage, K> {
        &self.inner
    }

    /// Makes room for at least `capacity` objects (at least doubling when it grows).
    pub fn reserve(&mut self, capacity: usize) -> Result<(), Error> {
        check_capacity(capacity)?;
        let w = self.inner.words_per_mask();
        let needed = capacity.div_ceil(64);
        if needed <= w {
            return Ok(());
        }
        let new_w = needed.max(2 * w).min(MAX_WORDS);
        let grid = *self.inner.grid();
        let mut storage = VecStorage::new(grid.total_slices(), 64 * new_w);
        storage.live[..w].copy_from_slice(self.inner.live_mask());
        let mut mask = 0;
        for (axis, &m) in grid.slices().iter().enumerate() {
            for s in 0..m {
                let old = self.inner.slice_mask(axis, s).unwrap_or(&[]);
                storage.masks[mask * new_w..][..old.len()].copy_from_slice(old);
                mask += 1;
            }
        }
        let kernel = self.inner.kernel();
        self.inner = BinaryMasks::open(grid, storage)?.with_kernel(kernel);
        Ok(())
    }

    /// Adds an object, growing if every slot is taken.
    pub fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        match self.inner.insert(b) {
            Err(Error::CapacityExhausted { .. }) => {
                self.reserve(self.inner.capacity() + 1)?;
                self.inner.insert(b)
            }
            other => other,
        }
    }

    /// Removes an object.
    pub fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        self.inner.remove(id)
    }

    /// Moves an object.
    pub fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        self.inner.move_to(id, b)
    }

    /// Replaces the contents with `boxes` (box `i` gets id `i`), growing to fit.
    pub fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        for b in boxes {
            self.inner.grid().cover(b)?;
        }
        self.reserve(boxes.len())?;
        self.inner.build(boxes)
    }

    /// Removes every object (the capacity stays).
    pub fn clear(&mut self) {
        self.inner.clear()
    }
}

/// Ids must fit in `u32`: at most `64 · MAX_WORDS` objects.
fn check_capacity(capacity: usize) -> Result<(), Error> {
    if capacity > 64 * MAX_WORDS {
        return Err(Error::CapacityExhausted {
            capacity: 64 * MAX_WORDS,
        });
    }
    Ok(())
}

impl<const D: usize, K: Kernel> Deref for GrowableMasks<D, K> {
    type Target = BinaryMasks<D, VecStorage, K>;
    fn deref(&self) -> &Self::Target {
        &self.inner
    }
}

impl<const D: usize, K: Kernel> slicemask::SpatialIndex<D> for GrowableMasks<D, K> {
    fn method(&self) -> &'static str {
        "BM (growable)"
    }
    fn grid(&self) -> &Grid<D> {
        self.inner.grid()
    }
    fn len(&self) -> usize {
        self.inner.len()
    }
    fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        GrowableMasks::insert(self, b)
    }
    fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        GrowableMasks::remove(self, id)
    }
    fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        GrowableMasks::move_to(self, id, b)
    }
    fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        GrowableMasks::build(self, boxes)
    }
    fn clear(&mut self) {
        GrowableMasks::clear(self)
    }
    fn visit_cell(
        &self,
        cell: [u32; D],
        visit: &mut slicemask::IdVisitor<'_>,
    ) -> Result<std::ops::ControlFlow<()>, Error> {
        self.inner.for_each_in_cell(cell, visit)
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut slicemask::IdVisitor<'_>,
    ) -> Result<std::ops::ControlFlow<()>, Error> {
        self.inner.for_each_in_box(query, visit)
    }
    fn cells_of(&self, id: ObjectId) -> Result<slicemask::CellRange<D>, Error> {
        self.inner.cells_of(id)
    }
    fn visit_pairs(&self, visit: &mut slicemask::PairVisitor<'_>) -> std::ops::ControlFlow<()> {
        self.inner.for_each_pair(visit)
    }
    fn memory_bytes(&self) -> usize {
        slicemask::SpatialIndex::memory_bytes(&self.inner)
    }
}
