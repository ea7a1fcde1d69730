//! Where the words live. One index implementation runs over any [`Storage`]: owned
//! fixed-capacity arrays ([`ArrayStorage`]), a caller's buffer ([`BufferStorage`], e.g. a
//! `static` in a chosen RAM region), or a `Vec` in `slicemask-std`.
//!
//! A storage has three parts: the live-object mask (`W` words), the masks (`W` words each,
//! mask `m` at word `W · m`), and optionally the summaries (`ceil(W/64)` words per mask:
//! bit `j` of a mask's summary is set iff word `j` of the mask is non-zero).

use crate::Error;

/// The most words per mask any storage may have: ids must fit in `u32`.
pub const MAX_WORDS: usize = (u32::MAX as usize) / 64;

/// The three parts of a storage.
#[derive(Debug)]
pub struct Parts<'a> {
    /// Live mask, `W` words.
    pub live: &'a [u64],
    /// Masks, `W` words each.
    pub masks: &'a [u64],
    /// Summaries, `ceil(W/64)` words per mask, or empty when the storage keeps none.
    pub summaries: &'a [u64],
}

/// The three parts of a storage, mutably.
#[derive(Debug)]
pub struct PartsMut<'a> {
    /// Live mask, `W` words.
    pub live: &'a mut [u64],
    /// Masks, `W` words each.
    pub masks: &'a mut [u64],
    /// Summaries, `ceil(W/64)` words per mask, or empty.
    pub summaries: &'a mut [u64],
}

/// Words for an index. The index checks, when it is created, that the parts are large
/// enough for its grid and layout; extra words are unused.
pub trait Storage {
    /// `W`: words per mask; the object capacity is `64 · W`.
    fn words_per_mask(&self) -> usize;
    /// The parts.
    fn parts(&self) -> Parts<'_>;
    /// The parts, mutably.
    fn parts_mut(&mut self) -> PartsMut<'_>;
}

/// The sizes of a storage: `masks` masks of `words_per_mask` words, with or without
/// summaries. [`Options::shape`](crate::Options::shape) computes it for a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Number of masks.
    pub masks: usize,
    /// `W`.
    pub words_per_mask: usize,
    /// Whether summaries are kept.
    pub summaries: bool,
}

impl Shape {
    /// Summary words per mask: `ceil(W/64)`, or 0 without summaries.
    pub const fn summary_words_per_mask(&self) -> usize {
        if self.summaries {
            self.words_per_mask.div_ceil(64)
        } else {
            0
        }
    }

    /// Total words: live mask, masks and summaries.
    pub const fn words(&self) -> usize {
        self.words_per_mask * (1 + self.masks) + self.summary_words_per_mask() * self.masks
    }
}

/// Owned storage for up to `S` masks on each of `D` axes and `64 · W` objects, as
/// fixed-size arrays: no allocation, the size known and checked at compile time. `SW` is
/// the summary words per mask: 0 (no summaries) or `ceil(W/64)`. The prefix/suffix layout
/// needs `S >= 2·M` on each axis.
#[derive(Clone, Debug)]
pub struct ArrayStorage<const D: usize, const S: usize, const W: usize, const SW: usize = 0> {
    live: [u64; W],
    masks: [[[u64; W]; S]; D],
    summaries: [[[u64; SW]; S]; D],
}

impl<const D: usize, const S: usize, const W: usize, const SW: usize> ArrayStorage<D, S, W, SW> {
    const CHECK: () = {
        assert!(D >= 1, "an index needs at least one axis");
        assert!(S >= 1, "storage needs room for at least one slice per axis");
        assert!(
            W >= 1,
            "storage needs at least one word (64 objects) per mask"
        );
        assert!(
            S <= 2 * crate::grid::MAX_SLICES_PER_AXIS,
            "too many masks per axis"
        );
        assert!(W <= MAX_WORDS, "object ids must fit in u32");
        assert!(
            SW == 0 || SW == W.div_ceil(64),
            "SW must be 0 or ceil(W / 64)"
        );
    };

    /// Zeroed storage. Its parameters are checked at compile time.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::CHECK;
        Self {
            live: [0; W],
            masks: [[[0; W]; S]; D],
            summaries: [[[0; SW]; S]; D],
        }
    }
}

impl<const D: usize, const S: usize, const W: usize, const SW: usize> Default
    for ArrayStorage<D, S, W, SW>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, const S: usize, const W: usize, const SW: usize> Storage
    for ArrayStorage<D, S, W, SW>
{
    fn words_per_mask(&self) -> usize {
        W
    }
    fn parts(&self) -> Parts<'_> {
        Parts {
            live: &self.live,
            masks: self.masks.as_flattened().as_flattened(),
            summaries: self.summaries.as_flattened().as_flattened(),
        }
    }
    fn parts_mut(&mut self) -> PartsMut<'_> {
        PartsMut {
            live: &mut self.live,
            masks: self.masks.as_flattened_mut().as_flattened_mut(),
            summaries: self.summaries.as_flattened_mut().as_flattened_mut(),
        }
    }
}

/// A caller's buffer of words, split into the three parts.
#[derive(Debug)]
pub struct BufferStorage<'a> {
    live: &'a mut [u64],
    masks: &'a mut [u64],
    summaries: &'a mut [u64],
}

impl<'a> BufferStorage<'a> {
    /// Wraps `buf` for `masks` masks without summaries (`masks` is the grid's total slices
    /// in the plain layout). The buffer must hold exactly `W · (1 + masks)` words for some
    /// `W >= 1` (see [`BufferStorage::words_needed`]); `W` is taken from its length.
    pub fn new(buf: &'a mut [u64], masks: usize) -> Result<Self, Error> {
        let per_word = masks.saturating_add(1);
        if buf.is_empty() || !buf.len().is_multiple_of(per_word) || buf.len() / per_word > MAX_WORDS
        {
            return Err(Error::BufferSize {
                expected: per_word,
                got: buf.len(),
            });
        }
        let w = buf.len() / per_word;
        Self::with_shape(
            buf,
            Shape {
                masks,
                words_per_mask: w,
                summaries: false,
            },
        )
    }

    /// Wraps `buf`, which must hold exactly `shape.words()` words.
    pub fn with_shape(buf: &'a mut [u64], shape: Shape) -> Result<Self, Error> {
        let w = shape.words_per_mask;
        if w == 0 || w > MAX_WORDS || buf.len() != shape.words() {
            return Err(Error::BufferSize {
                expected: shape.words(),
                got: buf.len(),
            });
        }
        let (live, rest) = buf.split_at_mut(w);
        let (masks, summaries) = rest.split_at_mut(w * shape.masks);
        Ok(Self {
            live,
            masks,
            summaries,
        })
    }

    /// Words a buffer needs to hold `capacity` objects (rounded up to 64) over `masks`
    /// masks, without summaries.
    pub const fn words_needed(masks: usize, capacity: usize) -> usize {
        capacity.div_ceil(64) * (masks + 1)
    }
}

impl Storage for BufferStorage<'_> {
    fn words_per_mask(&self) -> usize {
        self.live.len()
    }
    fn parts(&self) -> Parts<'_> {
        Parts {
            live: self.live,
            masks: self.masks,
            summaries: self.summaries,
        }
    }
    fn parts_mut(&mut self) -> PartsMut<'_> {
        PartsMut {
            live: self.live,
            masks: self.masks,
            summaries: self.summaries,
        }
    }
}
