//! The Binary Masks index: one bit mask over the objects for every slice of every axis.
//! This file holds its state and the updates; the queries are in [`crate::query`].

use crate::kernel::{Kernel, Scalar};
use crate::storage::{Storage, MAX_WORDS};
use crate::{Aabb, CellRange, Error, Grid};

/// An object id: the bit position of the object in every mask.
pub type ObjectId = u32;

/// Skala's Binary Masks over `D` axes, with words in `S` and AND/popcount work done by `K`.
///
/// Bit `i` of slice `s` of axis `a` is set iff object `i`'s box covers slice `s` of axis
/// `a` (by the [boundary rule](crate::grid)). Memory is `W · total slices` words of masks
/// plus `W` words of live mask, whatever the number of cells.
#[derive(Clone, Debug)]
pub struct BinaryMasks<const D: usize, S: Storage, K: Kernel = Scalar> {
    pub(crate) grid: Grid<D>,
    /// Word offset of slice 0 of each axis in the mask part of the storage.
    pub(crate) axis_start: [usize; D],
    pub(crate) len: usize,
    pub(crate) storage: S,
    pub(crate) kernel: K,
}

impl<const D: usize, S: Storage> BinaryMasks<D, S, Scalar> {
    /// An empty index over `grid` in `storage` (whose words are zeroed), with the scalar
    /// kernel; see [`BinaryMasks::with_kernel`] for another.
    pub fn new(grid: Grid<D>, storage: S) -> Result<Self, Error> {
        let mut index = Self::open(grid, storage)?;
        index.clear();
        Ok(index)
    }

    /// Re-opens `storage` that already holds an index over `grid` (say a buffer kept across
    /// a reset), trusting its words; call [`BinaryMasks::validate`] to check them.
    pub fn open(grid: Grid<D>, storage: S) -> Result<Self, Error> {
        const { assert!(D >= 1, "an index needs at least one axis") };
        let w = storage.words_per_mask();
        let (live, masks) = storage.parts();
        if w == 0 || w > MAX_WORDS || live.len() != w {
            return Err(Error::BufferSize {
                expected: w.clamp(1, MAX_WORDS),
                got: live.len(),
            });
        }
        let mut axis_start = [0usize; D];
        let mut used = 0usize;
        for (axis, &m) in grid.slices().iter().enumerate() {
            let room = (masks.len() / w).saturating_sub(used);
            if m as usize > room {
                return Err(Error::TooManySubdivisions {
                    axis,
                    requested: m as usize,
                    max: room,
                });
            }
            axis_start[axis] = used * w;
            used += m as usize;
        }
        let len = live.iter().map(|x| x.count_ones() as usize).sum();
        Ok(Self {
            grid,
            axis_start,
            len,
            storage,
            kernel: Scalar,
        })
    }
}

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// The same index, with its AND/popcount work done by `kernel`.
    pub fn with_kernel<K2: Kernel>(self, kernel: K2) -> BinaryMasks<D, S, K2> {
        BinaryMasks {
            grid: self.grid,
            axis_start: self.axis_start,
            len: self.len,
            storage: self.storage,
            kernel,
        }
    }

    /// Gives the storage back.
    pub fn into_storage(self) -> S {
        self.storage
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The kernel in use.
    pub fn kernel(&self) -> K {
        self.kernel
    }

    /// Live objects.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no live objects.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `W`, words per mask.
    pub fn words_per_mask(&self) -> usize {
        self.storage.words_per_mask()
    }

    /// The most objects the index holds, `64 · W`.
    pub fn capacity(&self) -> usize {
        64 * self.words_per_mask()
    }

    /// Whether `id` names a live object.
    pub fn contains(&self, id: ObjectId) -> bool {
        let (live, _) = self.storage.parts();
        bit(live, id as usize)
    }

    /// The live ids, in increasing order.
    pub fn ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        self.live_mask().iter().enumerate().flat_map(|(i, &word)| {
            let mut word = word;
            core::iter::from_fn(move || {
                (word != 0).then(|| {
                    let b = word.trailing_zeros();
                    word &= word - 1;
                    (64 * i) as ObjectId + b
                })
            })
        })
    }

    /// The live-object mask, `W` words.
    pub fn live_mask(&self) -> &[u64] {
        self.storage.parts().0
    }

    /// The mask of slice `slice` on `axis`, `W` words; `None` if either is out of range.
    pub fn slice_mask(&self, axis: usize, slice: u32) -> Option<&[u64]> {
        if axis >= D || slice >= self.grid.slices()[axis] {
            return None;
        }
        Some(self.mask(axis, slice))
    }

    /// The mask words of slice `s` of `axis` (both in range).
    #[inline(always)]
    pub(crate) fn mask(&self, axis: usize, s: u32) -> &[u64] {
        let w = self.words_per_mask();
        let start = self.axis_start[axis] + s as usize * w;
        &self.storage.parts().1[start..start + w]
    }

    fn check_live(&self, id: ObjectId) -> Result<(), Error> {
        if self.contains(id) {
            Ok(())
        } else {
            Err(Error::UnknownId { id })
        }
    }

    /// Adds an object with box `b` and returns its id: the lowest free one.
    pub fn insert(&mut self, b: &Aabb<D>) -> Result<ObjectId, Error> {
        let range = self.grid.cover(b)?;
        let id = self.first_free()?;
        self.occupy(id, &range);
        Ok(id)
    }

    fn first_free(&self) -> Result<ObjectId, Error> {
        let (live, _) = self.storage.parts();
        live.iter()
            .position(|&w| w != !0)
            .map(|i| (i * 64) as u32 + live[i].trailing_ones())
            .ok_or(Error::CapacityExhausted {
                capacity: self.capacity(),
            })
    }

    fn occupy(&mut self, id: ObjectId, range: &CellRange<D>) {
        let w = self.words_per_mask();
        let (live, masks) = self.storage.parts_mut();
        set_bit(live, id as usize, true);
        for axis in 0..D {
            for s in range.lo[axis]..=range.hi[axis] {
                let word = self.axis_start[axis] + s as usize * w;
                set_bit(&mut masks[word..word + w], id as usize, true);
            }
        }
        self.len += 1;
    }

    /// Removes object `id`; its id becomes free for the next insert.
    pub fn remove(&mut self, id: ObjectId) -> Result<(), Error> {
        self.check_live(id)?;
        let range = self.cells_of_live(id);
        let w = self.words_per_mask();
        let (live, masks) = self.storage.parts_mut();
        set_bit(live, id as usize, false);
        for axis in 0..D {
            for s in range.lo[axis]..=range.hi[axis] {
                let word = self.axis_start[axis] + s as usize * w;
                set_bit(&mut masks[word..word + w], id as usize, false);
            }
        }
        self.len -= 1;
        Ok(())
    }

    /// Moves object `id` to box `b`, touching only the slices it leaves or enters.
    pub fn move_to(&mut self, id: ObjectId, b: &Aabb<D>) -> Result<(), Error> {
        let new = self.grid.cover(b)?;
        self.check_live(id)?;
        let old = self.cells_of_live(id);
        let w = self.words_per_mask();
        let (_, masks) = self.storage.parts_mut();
        for axis in 0..D {
            let (lo, hi) = (
                old.lo[axis].min(new.lo[axis]),
                old.hi[axis].max(new.hi[axis]),
            );
            for s in lo..=hi {
                let was = old.lo[axis] <= s && s <= old.hi[axis];
                let is = new.lo[axis] <= s && s <= new.hi[axis];
                if was != is {
                    let word = self.axis_start[axis] + s as usize * w;
                    set_bit(&mut masks[word..word + w], id as usize, is);
                }
            }
        }
        Ok(())
    }

    /// Replaces the contents with `boxes`, object `i` getting id `i`. Every box is checked
    /// before anything changes.
    pub fn build(&mut self, boxes: &[Aabb<D>]) -> Result<(), Error> {
        if boxes.len() > self.capacity() {
            return Err(Error::CapacityExhausted {
                capacity: self.capacity(),
            });
        }
        for b in boxes {
            self.grid.cover(b)?;
        }
        self.clear();
        for (id, b) in boxes.iter().enumerate() {
            if let Ok(range) = self.grid.cover(b) {
                self.occupy(id as ObjectId, &range);
            }
        }
        Ok(())
    }

    /// Removes every object.
    pub fn clear(&mut self) {
        let used = self.grid.total_slices() * self.words_per_mask();
        let (live, masks) = self.storage.parts_mut();
        live.fill(0);
        masks[..used].fill(0);
        self.len = 0;
    }

    /// The slices object `id` covers on each axis, read from the masks (`id` live). An axis
    /// where a corrupt index has no bit for it reads as slice 0.
    pub(crate) fn cells_of_live(&self, id: ObjectId) -> CellRange<D> {
        let mut range = CellRange {
            lo: [0; D],
            hi: [0; D],
        };
        for axis in 0..D {
            let m = self.grid.slices()[axis];
            let has = |s: u32| bit(self.mask(axis, s), id as usize);
            if let Some(lo) = (0..m).find(|&s| has(s)) {
                range.lo[axis] = lo;
                range.hi[axis] = (lo..m).take_while(|&s| has(s)).last().unwrap_or(lo);
            }
        }
        range
    }
}

#[inline(always)]
pub(crate) fn bit(words: &[u64], i: usize) -> bool {
    words.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
}

#[inline(always)]
fn set_bit(words: &mut [u64], i: usize, on: bool) {
    if let Some(w) = words.get_mut(i / 64) {
        let m = 1u64 << (i % 64);
        if on {
            *w |= m;
        } else {
            *w &= !m;
        }
    }
}
