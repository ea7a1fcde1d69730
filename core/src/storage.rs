//! Where the words live. One index implementation runs over any [`Storage`]: owned
//! fixed-capacity arrays ([`ArrayStorage`]), a caller's buffer ([`BufferStorage`], e.g. a
//! `static` in a chosen RAM region), or a `Vec` in `slicemask-std`.
//!
//! Every storage has two parts of `W` words per mask: the live-object mask (`W` words) and
//! the slice masks (slice `s` of axis `a` at word `W · (slices before axis a + s)`).

use crate::Error;

/// Words for an index: a live mask and the slice masks, `W` words each.
///
/// The index checks, when it is created, that the mask part holds `W · total slices` words
/// for its grid; any extra words are unused.
pub trait Storage {
    /// `W`: words per mask; the object capacity is `64 · W`.
    fn words_per_mask(&self) -> usize;
    /// `(live mask, slice masks)`.
    fn parts(&self) -> (&[u64], &[u64]);
    /// `(live mask, slice masks)`, mutably.
    fn parts_mut(&mut self) -> (&mut [u64], &mut [u64]);
}

/// Owned storage for up to `S` slices on each of `D` axes and `64 · W` objects, as
/// fixed-size arrays: no allocation, the size known and checked at compile time.
#[derive(Clone, Debug)]
pub struct ArrayStorage<const D: usize, const S: usize, const W: usize> {
    live: [u64; W],
    masks: [[[u64; W]; S]; D],
}

impl<const D: usize, const S: usize, const W: usize> ArrayStorage<D, S, W> {
    const CHECK: () = {
        assert!(D >= 1, "an index needs at least one axis");
        assert!(S >= 1, "storage needs room for at least one slice per axis");
        assert!(
            W >= 1,
            "storage needs at least one word (64 objects) per mask"
        );
        assert!(
            S <= crate::grid::MAX_SLICES_PER_AXIS,
            "too many slices per axis"
        );
        assert!(W <= (u32::MAX as usize) / 64, "object ids must fit in u32");
    };

    /// Zeroed storage. Its parameters are checked at compile time.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::CHECK;
        Self {
            live: [0; W],
            masks: [[[0; W]; S]; D],
        }
    }
}

impl<const D: usize, const S: usize, const W: usize> Default for ArrayStorage<D, S, W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, const S: usize, const W: usize> Storage for ArrayStorage<D, S, W> {
    fn words_per_mask(&self) -> usize {
        W
    }
    fn parts(&self) -> (&[u64], &[u64]) {
        (&self.live, self.masks.as_flattened().as_flattened())
    }
    fn parts_mut(&mut self) -> (&mut [u64], &mut [u64]) {
        (
            &mut self.live,
            self.masks.as_flattened_mut().as_flattened_mut(),
        )
    }
}

/// A caller's buffer of words, split into the live mask and the slice masks.
#[derive(Debug)]
pub struct BufferStorage<'a> {
    live: &'a mut [u64],
    masks: &'a mut [u64],
}

impl<'a> BufferStorage<'a> {
    /// Wraps `buf` for a grid with `total_slices` slices over all axes. The buffer must hold
    /// exactly `W · (1 + total_slices)` words for some `W >= 1`
    /// (see [`BufferStorage::words_needed`]); `W` is taken from its length.
    pub fn new(buf: &'a mut [u64], total_slices: usize) -> Result<Self, Error> {
        let per_word = total_slices.saturating_add(1);
        if buf.is_empty() || !buf.len().is_multiple_of(per_word) || buf.len() / per_word > MAX_WORDS
        {
            return Err(Error::BufferSize {
                expected: per_word,
                got: buf.len(),
            });
        }
        let (live, masks) = buf.split_at_mut(buf.len() / per_word);
        Ok(Self { live, masks })
    }

    /// Words a buffer needs to hold `capacity` objects (rounded up to 64) over
    /// `total_slices` slices.
    pub const fn words_needed(total_slices: usize, capacity: usize) -> usize {
        capacity.div_ceil(64) * (total_slices + 1)
    }
}

/// The most words per mask any storage may have: ids must fit in `u32`.
pub const MAX_WORDS: usize = (u32::MAX as usize) / 64;

impl Storage for BufferStorage<'_> {
    fn words_per_mask(&self) -> usize {
        self.live.len()
    }
    fn parts(&self) -> (&[u64], &[u64]) {
        (self.live, self.masks)
    }
    fn parts_mut(&mut self) -> (&mut [u64], &mut [u64]) {
        (self.live, self.masks)
    }
}
