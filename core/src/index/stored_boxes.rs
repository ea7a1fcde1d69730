//! The objects' boxes kept in the storage ([`Options::stored_boxes`](crate::Options)), as
//! `f32` faces beside the masks, one box after another by slot (see [`crate::storage`]).
//! The updates keep them equal to the boxes the masks were set from;
//! [`BinaryMasks::validate`] checks that.

use super::{BinaryMasks, ObjectId};
use crate::kernel::Kernel;
use crate::storage::{box_float_at, box_floats, Storage, StorageMut};
use crate::{Aabb, Error};

impl<const D: usize, S: Storage, K: Kernel> BinaryMasks<D, S, K> {
    /// Whether this index keeps its objects' boxes.
    #[inline(always)]
    pub fn keeps_boxes(&self) -> bool {
        self.options.stored_boxes
    }

    /// `Ok` if the storage has room for the boxes the options ask for.
    pub(crate) fn check_box_room(storage: &S, options: crate::Options) -> Result<(), Error> {
        let needed = options.box_floats(D, storage.words_per_mask());
        let got = storage.boxes().len();
        if got < needed {
            return Err(Error::BoxFloats { needed, got });
        }
        Ok(())
    }

    /// The stored box of slot `slot`, if the index keeps boxes and the slot is in range
    /// (its value is meaningful for live slots only).
    #[inline]
    pub(crate) fn slot_box(&self, slot: usize) -> Option<Aabb<D>> {
        if slot >= self.capacity() {
            return None;
        }
        self.boxes().ok()?.slot_box(slot)
    }

    /// The stored box of object `id`, if the index keeps boxes and `id` is live.
    pub fn stored_box(&self, id: ObjectId) -> Option<Aabb<D>> {
        self.slot_box(self.slot_of(id)?)
    }
}

impl<const D: usize, S: StorageMut, K: Kernel> BinaryMasks<D, S, K> {
    /// Writes `b` as slot `slot`'s stored box (nothing without stored boxes).
    #[inline]
    pub(crate) fn write_slot_box(&mut self, slot: usize, b: &Aabb<D>) {
        if !self.options.stored_boxes {
            return;
        }
        if slot >= self.capacity() {
            return;
        }
        let floats = self.storage.boxes_mut();
        for axis in 0..D {
            if let Some(x) = floats.get_mut(box_float_at(D, slot, 0, axis)) {
                *x = b.lo[axis];
            }
            if let Some(x) = floats.get_mut(box_float_at(D, slot, 1, axis)) {
                *x = b.hi[axis];
            }
        }
    }

    /// Zeroes every stored box (nothing without stored boxes).
    pub(crate) fn clear_boxes(&mut self) {
        if !self.options.stored_boxes {
            return;
        }
        let n = box_floats(D, self.words_per_mask());
        self.storage
            .boxes_mut()
            .iter_mut()
            .take(n)
            .for_each(|x| *x = 0.0);
    }
}
