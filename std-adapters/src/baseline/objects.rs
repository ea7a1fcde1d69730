//! The id bookkeeping SS, RM and brute force share: a value per live id, ids handed out
//! lowest free first (the rule BM follows, so all methods hand out the same ids), and the
//! live count.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, TryReserveError};

use slicemask::{Error, ObjectId};

/// Lowest-free-id allocation.
#[derive(Clone, Debug, Default)]
struct IdAllocator {
    /// One past the highest id ever issued.
    end: u32,
    free: BinaryHeap<Reverse<u32>>,
}

impl IdAllocator {
    fn next(&mut self) -> u32 {
        match self.free.pop() {
            Some(Reverse(id)) => id,
            None => {
                self.end += 1;
                self.end - 1
            }
        }
    }
}

/// The live objects of a baseline: `T` for each live id (its cell range, or `()` where
/// the structure itself holds the rest).
#[derive(Clone, Debug)]
pub(crate) struct Objects<T> {
    items: Vec<Option<T>>,
    ids: IdAllocator,
    len: usize,
}

impl<T> Default for Objects<T> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            ids: IdAllocator::default(),
            len: 0,
        }
    }
}

impl<T: Copy> Objects<T> {
    /// Live objects.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Ids issued so far and not forgotten by `clear`: one past the highest slot.
    pub(crate) fn slots(&self) -> usize {
        self.items.len()
    }

    /// Stores `item` under the lowest free id, which it returns.
    pub(crate) fn insert(&mut self, item: T) -> ObjectId {
        let id = self.ids.next();
        if self.items.len() <= id as usize {
            self.items.resize(id as usize + 1, None);
        }
        self.items[id as usize] = Some(item);
        self.len += 1;
        id
    }

    /// The item of live object `id`, or [`Error::UnknownId`].
    pub(crate) fn get(&self, id: ObjectId) -> Result<T, Error> {
        self.items
            .get(id as usize)
            .copied()
            .flatten()
            .ok_or(Error::UnknownId { id })
    }

    /// Replaces the item of live object `id`, returning the old one.
    pub(crate) fn replace(&mut self, id: ObjectId, item: T) -> Result<T, Error> {
        match self.items.get_mut(id as usize) {
            Some(Some(old)) => Ok(std::mem::replace(old, item)),
            _ => Err(Error::UnknownId { id }),
        }
    }

    /// Forgets live object `id`, freeing its id; returns its item.
    pub(crate) fn remove(&mut self, id: ObjectId) -> Result<T, Error> {
        match self.items.get_mut(id as usize).and_then(Option::take) {
            Some(item) => {
                self.ids.free.push(Reverse(id));
                self.len -= 1;
                Ok(item)
            }
            None => Err(Error::UnknownId { id }),
        }
    }

    /// Replaces everything: item `i` gets id `i`.
    pub(crate) fn rebuild(&mut self, items: impl IntoIterator<Item = T>) {
        self.items.clear();
        self.items.extend(items.into_iter().map(Some));
        self.len = self.items.len();
        self.ids = IdAllocator {
            end: self.len as u32,
            free: BinaryHeap::new(),
        };
    }

    /// Forgets everything; ids start again at 0.
    pub(crate) fn clear(&mut self) {
        self.rebuild([]);
    }

    /// The live objects in id order.
    pub(crate) fn live(&self) -> impl Iterator<Item = (ObjectId, T)> + '_ {
        self.items
            .iter()
            .enumerate()
            .filter_map(|(i, item)| item.map(|item| (i as ObjectId, item)))
    }

    /// Reserves room for `slots` ids in all, so a later insert cannot fail to allocate.
    pub(crate) fn try_reserve(&mut self, slots: usize) -> Result<(), TryReserveError> {
        self.items
            .try_reserve(slots.saturating_sub(self.items.len()))
    }

    /// Heap bytes: the items and the free-id heap.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.items.capacity() * size_of::<Option<T>>() + self.ids.free.capacity() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_lowest_free_first() {
        let mut objects = Objects::default();
        assert_eq!(
            [
                objects.insert('a'),
                objects.insert('b'),
                objects.insert('c')
            ],
            [0, 1, 2]
        );
        assert_eq!(objects.remove(1), Ok('b'));
        assert_eq!(objects.remove(0), Ok('a'));
        assert_eq!(objects.remove(0), Err(Error::UnknownId { id: 0 }));
        assert_eq!(objects.len(), 1);
        assert_eq!(objects.insert('d'), 0);
        assert_eq!(objects.insert('e'), 1);
        assert_eq!(objects.insert('f'), 3);
        assert_eq!(objects.replace(3, 'g'), Ok('f'));
        assert_eq!(objects.replace(9, 'x'), Err(Error::UnknownId { id: 9 }));
        assert_eq!(
            objects.live().collect::<Vec<_>>(),
            [(0, 'd'), (1, 'e'), (2, 'c'), (3, 'g')]
        );
        objects.rebuild(['p', 'q']);
        assert_eq!((objects.len(), objects.slots()), (2, 2));
        assert_eq!(objects.get(1), Ok('q'));
        assert_eq!(objects.get(2), Err(Error::UnknownId { id: 2 }));
        assert_eq!(objects.insert('r'), 2);
        objects.clear();
        assert_eq!((objects.len(), objects.insert('s')), (0, 0));
    }
}
