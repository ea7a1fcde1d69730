//! A BM index whose capacity grows on demand: the core's index over `Vec` storage.

use std::ops::Deref;

use slicemask::storage::{write_coarse_summaries, Parts, PartsMut, Shape, MAX_WORDS};
use slicemask::{Aabb, BinaryMasks, Error, Grid, Kernel, ObjectId, Options, Storage, StorageMut};

use crate::broad_phase::ColumnPairs;
use crate::DefaultKernel;

/// Words on the heap: the live mask, the masks, the summaries, the id map, the coarse
/// summaries of a large index's summaries, and the stored boxes of an index that keeps
/// them ([`Options::stored_boxes`]).
#[derive(Clone, Debug)]
pub struct VecStorage {
    live: Vec<u64>,
    masks: Vec<u64>,
    summaries: Vec<u64>,
    id_map: Vec<u64>,
    coarse: Vec<u64>,
    boxes: Vec<f32>,
}

impl VecStorage {
    /// Zeroed storage of the given shape. Aborts the process if memory cannot hold it;
    /// [`VecStorage::try_new`] reports that as an error instead.
    pub fn new(shape: Shape) -> Self {
        let w = shape.words_per_mask.max(1);
        Self {
            live: vec![0; w],
            masks: vec![0; w * shape.masks],
            summaries: vec![0; shape.summary_words_per_mask() * shape.masks],
            id_map: vec![!0; shape.id_map_words()],
            coarse: vec![0; shape.coarse_words_per_mask() * shape.masks],
            boxes: Vec::new(),
        }
    }

    /// Zeroed storage of the given shape, or [`Error::AllocationFailed`] when its size
    /// overflows or memory cannot be reserved for it.
    pub fn try_new(shape: Shape) -> Result<Self, Error> {
        let w = shape.words_per_mask.max(1);
        let words = |per: usize| per.checked_mul(shape.masks);
        let overflow = Error::AllocationFailed { bytes: usize::MAX };
        Ok(Self {
            live: try_filled(w, 0)?,
            masks: try_filled(words(w).ok_or(overflow)?, 0)?,
            summaries: try_filled(words(shape.summary_words_per_mask()).ok_or(overflow)?, 0)?,
            id_map: try_filled(shape.id_map_words(), !0)?,
            coarse: try_filled(words(shape.coarse_words_per_mask()).ok_or(overflow)?, 0)?,
            boxes: Vec::new(),
        })
    }

    /// [`VecStorage::try_new`] with room for `box_floats` stored-box floats, zeroed
    /// ([`Options::box_floats`]: 0 for an index that keeps no boxes).
    pub fn try_with_boxes(shape: Shape, box_floats: usize) -> Result<Self, Error> {
        let boxes = try_filled(box_floats, 0.0)?;
        Ok(Self {
            boxes,
            ..Self::try_new(shape)?
        })
    }
}

impl VecStorage {
    /// Storage from its parts as they are (the snapshot reader checks their lengths) and
    /// the coarse summaries computed from the summaries of `shape`.
    #[cfg(feature = "serde")]
    pub(crate) fn from_parts(
        shape: Shape,
        [live, masks, summaries, id_map]: [Vec<u64>; 4],
        boxes: Vec<f32>,
    ) -> Result<Self, Error> {
        let coarse_words = shape.coarse_words_per_mask().saturating_mul(shape.masks);
        let mut coarse = try_filled(coarse_words, 0)?;
        write_coarse_summaries(&summaries, shape.summary_words_per_mask(), &mut coarse);
        Ok(Self {
            live,
            masks,
            summaries,
            id_map,
            coarse,
            boxes,
        })
    }
}

/// A vector of `n` copies of `value`, or [`Error::AllocationFailed`] if memory cannot be
/// reserved for it: the one way a user-given size reaches an allocation here.
pub(crate) fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>, Error> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| Error::AllocationFailed {
            bytes: n.saturating_mul(size_of::<T>()),
        })?;
    v.resize(n, value);
    Ok(v)
}

impl Storage for VecStorage {
    fn words_per_mask(&self) -> usize {
        self.live.len()
    }
    fn parts(&self) -> Parts<'_> {
        Parts {
            live: &self.live,
            masks: &self.masks,
            summaries: &self.summaries,
            id_map: &self.id_map,
            coarse: &self.coarse,
        }
    }
    fn boxes(&self) -> &[f32] {
        &self.boxes
    }
}

impl StorageMut for VecStorage {
    fn parts_mut(&mut self) -> PartsMut<'_> {
        PartsMut {
            live: &mut self.live,
            masks: &mut self.masks,
            summaries: &mut self.summaries,
            id_map: &mut self.id_map,
            coarse: &mut self.coarse,
        }
    }
    fn boxes_mut(&mut self) -> &mut [f32] {
        &mut self.boxes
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

    /// An empty index with the given layout and summaries, using the dispatched kernel.
    pub fn with_options(grid: Grid<D>, capacity: usize, options: Options) -> Result<Self, Error> {
        Self::build_empty(grid, capacity, options, DefaultKernel::default())
    }
}

impl<const D: usize, K: Kernel> GrowableMasks<D, K> {
    /// An empty index with room for `capacity` objects, using `kernel`.
    pub fn with_capacity_and_kernel(
        grid: Grid<D>,
        capacity: usize,
        kernel: K,
    ) -> Result<Self, Error> {
        Self::build_empty(grid, capacity, Options::PLAIN, kernel)
    }

    /// An empty index with every choice made: capacity, layout and summaries, kernel.
    pub fn build_empty(
        grid: Grid<D>,
        capacity: usize,
        options: Options,
        kernel: K,
    ) -> Result<Self, Error> {
        check_capacity(capacity)?;
        let shape = options.shape(&grid, capacity);
        let storage =
            VecStorage::try_with_boxes(shape, options.box_floats(D, shape.words_per_mask))?;
        let inner = BinaryMasks::with_options(grid, storage, options)?.with_kernel(kernel);
        Ok(Self { inner })
    }

    /// Wraps a core index over `Vec` storage (the snapshot reader builds one).
    #[cfg(feature = "serde")]
    pub(crate) fn from_inner(inner: BinaryMasks<D, VecStorage, K>) -> Self {
        Self { inner }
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
        let (grid, options) = (*self.inner.grid(), self.inner.options());
        let old_shape = options.shape(&grid, 64 * w);
        let shape = options.shape(&grid, 64 * new_w);
        let mut storage =
            VecStorage::try_with_boxes(shape, options.box_floats(D, shape.words_per_mask))?;
        storage.live[..w].copy_from_slice(self.inner.live_mask());
        // Mask by mask: the old words and summaries, then zeros for the new ids.
        for (old, new) in self
            .inner
            .mask_words()
            .chunks(w)
            .zip(storage.masks.chunks_mut(new_w))
        {
            new[..w].copy_from_slice(old);
        }
        let (sw, new_sw) = (
            old_shape.summary_words_per_mask(),
            shape.summary_words_per_mask(),
        );
        if sw > 0 {
            let old_summaries = self.inner.summary_words().chunks(sw);
            for (old, new) in old_summaries.zip(storage.summaries.chunks_mut(new_sw)) {
                new[..sw].copy_from_slice(old);
            }
            write_coarse_summaries(&storage.summaries, new_sw, &mut storage.coarse);
        }
        // Stored boxes, by slot: the old slots' faces, then zeroed new ones.
        let old_boxes = &self.inner.as_storage().boxes;
        storage.boxes[..old_boxes.len()].copy_from_slice(old_boxes);
        if options.curve_ids {
            // Ids and slots below the old capacity keep their entries; the rest are free.
            let old = self.inner.capacity();
            storage.id_map[..old].copy_from_slice(&old_map(&self.inner)[..old]);
            // The new free slots keep the new free ids (the matching inserts read).
            for (slot, w) in storage.id_map.iter_mut().enumerate().skip(old) {
                *w = (!0u64 << 32) | slot as u64;
            }
        }
        let kernel = self.inner.kernel();
        self.inner = BinaryMasks::open(grid, storage, options)?.with_kernel(kernel);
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
        // Boxes given in tiled order keep the tiled pair sweep (see `build_for_pairs`).
        self.inner.build_for_pairs(boxes)
    }

    /// With curve ids, gives the objects new slots along the curve (`boxes[id]` is object
    /// `id`'s box); see [`BinaryMasks::reorder`].
    pub fn reorder(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        self.inner.reorder(boxes)
    }

    /// Removes every object (the capacity stays).
    pub fn clear(&mut self) {
        self.inner.clear()
    }

    /// Every overlapping pair of live objects, `(a, b)` with `a < b`, sorted: the pairs of
    /// `self.pairs().exact(boxes)`, found by the column sweep ([`ColumnPairs`]) in
    /// `O(p + pairs)` instead of a box query per object. `boxes[id]` is object `id`'s box,
    /// as the index holds it; as with `exact`, an object that `boxes` has no box for, or a
    /// NaN, infinite or inverted one, takes part in no pair. The sweep is built for the
    /// call, and that is most of its cost (10^4 uniform boxes, AMD EPYC: 2.2 ms, against
    /// 4.3 ms for `pairs().exact` over a plain index of 34 slices per axis; the sweep's pass
    /// alone is about 0.3 ms): keep a [`ColumnPairs`] and `rebuild` it to reuse its buffers.
    pub fn overlapping_pairs(&self, boxes: &[Aabb<D>]) -> Result<Vec<(ObjectId, ObjectId)>, Error> {
        let (mut ids, mut live) = (Vec::new(), Vec::new());
        for (id, b) in (0..=ObjectId::MAX).zip(boxes) {
            if self.inner.contains(id) && b.check().is_ok() {
                ids.push(id);
                live.push(*b);
            }
        }
        // `ids` ascends, so the sweep's sorted pairs `a < b` stay sorted mapped through it.
        let name = |i: ObjectId| ids.get(i as usize).copied().unwrap_or(ObjectId::MAX);
        Ok(ColumnPairs::new(&live)?
            .pairs()
            .into_iter()
            .map(|(a, b)| (name(a), name(b)))
            .collect())
    }
}

/// The id-map words of a curve-ordered index.
fn old_map<const D: usize, K: Kernel>(index: &BinaryMasks<D, VecStorage, K>) -> &[u64] {
    &index.as_storage().id_map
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

impl<const D: usize, K: Kernel> crate::SpatialIndex<D> for GrowableMasks<D, K> {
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
        visit: &mut crate::IdVisitor<'_>,
    ) -> Result<std::ops::ControlFlow<()>, Error> {
        crate::SpatialIndex::visit_cell(&self.inner, cell, visit)
    }
    fn visit_box(
        &self,
        query: &Aabb<D>,
        visit: &mut crate::IdVisitor<'_>,
    ) -> Result<std::ops::ControlFlow<()>, Error> {
        crate::SpatialIndex::visit_box(&self.inner, query, visit)
    }
    fn cells_of(&self, id: ObjectId) -> Result<slicemask::CellRange<D>, Error> {
        self.inner.cells_of(id)
    }
    fn visit_pairs(&self, visit: &mut crate::PairVisitor<'_>) -> std::ops::ControlFlow<()> {
        crate::SpatialIndex::visit_pairs(&self.inner, visit)
    }
    fn memory_bytes(&self) -> usize {
        crate::SpatialIndex::memory_bytes(&self.inner)
    }
}
