//! The id map of curve-ordered ids: which caller id each slot holds, and which slot each
//! caller id is in. Word `i` holds, in its low half, the id of slot `i` and, in its high
//! half, the slot of id `i`; [`NONE`] in a half means "none".
//!
//! Free ids without a scan: there are as many free ids as free slots, so the low half of
//! a *free* slot's word names one free id (a matching of free slots to free ids). An
//! insert takes the lowest free slot and the id its word names, checked (that id must
//! name no slot) before use, with the scan as the fallback for maps from older buffers;
//! a remove hands the freed id to the freed slot. `O(1)` per insert besides the slot
//! search in the live mask, which plain ids pay too.

use super::ObjectId;

/// No id, or no slot, in a half of an id-map word.
pub(crate) const NONE: u32 = u32::MAX;
/// The low half of an id-map word.
const LOW: u64 = 0xffff_ffff;

/// The low half of an id-map word: the id held by this word's slot.
#[inline(always)]
pub(crate) fn low(w: u64) -> u32 {
    w as u32
}

/// The high half of an id-map word: the slot of this word's id.
#[inline(always)]
pub(crate) fn high(w: u64) -> u32 {
    (w >> 32) as u32
}

/// A read-only view of an id map of `capacity` words.
#[derive(Clone, Copy, Debug)]
pub(crate) struct IdMap<'a> {
    words: &'a [u64],
}

impl<'a> IdMap<'a> {
    /// The map in `words` (the first `capacity` words of the storage's id-map part).
    #[inline(always)]
    pub(crate) fn new(words: &'a [u64]) -> Self {
        Self { words }
    }

    /// The slot id `id` names, if that slot names `id` back (checked both ways, so a map
    /// reopened from corrupt words still answers sanely). Liveness is the caller's check.
    #[inline]
    pub(crate) fn slot_of(&self, id: ObjectId) -> Option<usize> {
        let id = id as usize;
        let slot = high(*self.words.get(id)?) as usize;
        let names_back = self.words.get(slot).is_some_and(|&w| low(w) as usize == id);
        names_back.then_some(slot)
    }

    /// The id slot `slot` holds, as recorded (no liveness check).
    #[inline(always)]
    pub(crate) fn id_at(&self, slot: usize) -> Option<ObjectId> {
        self.words.get(slot).map(|&w| low(w))
    }

    /// The lowest id that names no slot (a scan: the fallback of [`IdMap::free_id_for`]).
    pub(crate) fn free_id(&self) -> Option<usize> {
        self.words.iter().position(|&w| high(w) == NONE)
    }

    /// A free id for free slot `slot`: the one its word names if that id is free, else
    /// the lowest free id.
    pub(crate) fn free_id_for(&self, slot: usize) -> Option<usize> {
        let named = self.words.get(slot).map(|&w| low(w) as usize);
        named
            .filter(|&id| self.words.get(id).is_some_and(|&w| high(w) == NONE))
            .or_else(|| self.free_id())
    }

    /// The ids that name a slot, in increasing order.
    pub(crate) fn ids(&self) -> impl Iterator<Item = ObjectId> + 'a {
        self.words
            .iter()
            .enumerate()
            .filter(|(_, &w)| high(w) != NONE)
            .map(|(id, _)| id as ObjectId)
    }
}

/// A mutable view of an id map.
#[derive(Debug)]
pub(crate) struct IdMapMut<'a> {
    words: &'a mut [u64],
}

impl<'a> IdMapMut<'a> {
    /// The map in `words`.
    #[inline(always)]
    pub(crate) fn new(words: &'a mut [u64]) -> Self {
        Self { words }
    }

    /// Records that slot `slot` holds object `id` (both below the capacity).
    pub(crate) fn assign(&mut self, slot: usize, id: usize) {
        if let Some(w) = self.words.get_mut(slot) {
            *w = (*w & !LOW) | id as u64;
        }
        if let Some(w) = self.words.get_mut(id) {
            *w = (*w & LOW) | ((slot as u64) << 32);
        }
    }

    /// Records that slot `slot` and id `id` are free; the slot's word keeps the id as the
    /// free id the next insert into this slot takes.
    pub(crate) fn release(&mut self, slot: usize, id: usize) {
        if let Some(w) = self.words.get_mut(slot) {
            *w = (*w & !LOW) | id as u64;
        }
        if let Some(w) = self.words.get_mut(id) {
            *w |= !LOW;
        }
    }

    /// Marks every slot and id free, slot `i` keeping free id `i`.
    pub(crate) fn clear(&mut self) {
        for (i, w) in self.words.iter_mut().enumerate() {
            *w = !LOW | i as u64;
        }
    }

    /// Gives the free slots from `first` on the free ids, in increasing order of both
    /// (after a rebuild of slots `..first`): the matching [`IdMap::free_id_for`] reads.
    pub(crate) fn match_free(&mut self, first: usize) {
        let mut slot = first;
        for id in 0..self.words.len() {
            if self.words.get(id).is_some_and(|&w| high(w) == NONE) {
                if let Some(w) = self.words.get_mut(slot) {
                    *w = (*w & !LOW) | id as u64;
                }
                slot += 1;
            }
        }
    }

    /// Gathers the ids that name a slot into the low halves of the first words and returns
    /// how many there are: the k-th such id is at least k, so no high half is overwritten
    /// before it is read.
    pub(crate) fn gather_ids(&mut self) -> usize {
        let mut n = 0;
        for id in 0..self.words.len() {
            if self.words.get(id).is_some_and(|&w| high(w) != NONE) {
                if let Some(w) = self.words.get_mut(n) {
                    *w = (*w & !LOW) | id as u64;
                }
                n += 1;
            }
        }
        n
    }
}
