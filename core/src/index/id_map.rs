//! The id map of curve-ordered ids: which caller id each slot holds, and which slot each
//! caller id is in. Word `i` holds, in its low half, the id of slot `i` and, in its high
//! half, the slot of id `i`; [`NONE`] in a half means "none".
//!
//! Free ids: an insert takes the lowest free slot and the lowest free id, which the index
//! searches from a floor below which every id is in use (`BinaryMasks::free_id_floor`), so
//! a run of inserts reads each map word once instead of rescanning the map (`O(1)`
//! amortised; a remove lowers the floor to its id). Free slots also keep a free id in
//! their low half (a matching kept by remove, clear, build, reorder and growth), which
//! `validate` leaves alone.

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

    /// The lowest id from `floor` on that names no slot, or, if none is (a `floor` that a
    /// corrupt map made wrong), the lowest one overall.
    pub(crate) fn free_id_from(&self, floor: usize) -> Option<usize> {
        let free = |w: &u64| high(*w) == NONE;
        self.words
            .get(floor..)
            .and_then(|rest| rest.iter().position(free))
            .map(|i| i + floor)
            .or_else(|| self.words.iter().position(free))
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
    /// (after a rebuild of slots `..first`).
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
