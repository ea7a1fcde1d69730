//! Where the words live. One index implementation runs over any [`Storage`]: owned
//! fixed-capacity arrays ([`ArrayStorage`]), a caller's buffer ([`BufferStorage`], e.g. a
//! `static` in a chosen RAM region), or a `Vec` in `slicemask-std`.
//!
//! A storage has four parts: the live-slot mask (`W` words), the masks (`W` words each,
//! mask `m` at word `W · m`), optionally the summaries (`ceil(W/64)` words per mask:
//! bit `j` of a mask's summary is set iff word `j` of the mask is non-zero), and optionally
//! the id map (`64 · W` words: word `i` holds, in its low half, the caller's id of slot
//! `i` and, in its high half, the slot of the caller's id `i`; `u32::MAX` for none).
//!
//! A storage may also keep *coarse summaries*, the summaries' own summaries
//! ([`coarse_words_per_mask`]): a query over a large index then reads the few summary
//! words whose coarse bits survive instead of every summary word of its masks (at 10^6
//! objects, 6 · 245 summary words a box query, about a third of its time). [`ArrayStorage`],
//! [`BufferStorage`] and [`RomStorage`] keep none (their indexes are small); `VecStorage` in
//! `slicemask-std` does. They are derived words: [`write_coarse_summaries`] computes them.
//!
//! Apart from the words, a storage may keep the objects' boxes
//! ([`Options::stored_boxes`](crate::Options::stored_boxes)): [`box_floats`]`(D, W)` floats,
//! one box after another by slot, so that a candidate's box is one read of `2 · D`
//! neighbouring floats (one cache line, two for some): slot `s`'s lower face on axis `a` is
//! float `2D · s + a`, its upper face float `2D · s + D + a`. Growing `W` appends slots.

use crate::Error;

/// The most words per mask any storage may have: ids must fit in `u32`.
pub const MAX_WORDS: usize = (u32::MAX as usize) / 64;

/// Floats a storage needs to keep the boxes of `64 · words_per_mask` object slots in `dims`
/// dimensions: `2 · dims · 64 · words_per_mask` (saturated).
pub const fn box_floats(dims: usize, words_per_mask: usize) -> usize {
    dims.saturating_mul(128).saturating_mul(words_per_mask)
}

/// Where slot `slot`'s face on `axis` lies among stored-box floats of `dims` dimensions:
/// its lower face (`side` 0) or upper (`side` 1); see the [module docs](self).
#[inline(always)]
pub(crate) const fn box_float_at(dims: usize, slot: usize, side: usize, axis: usize) -> usize {
    slot.saturating_mul(2 * dims)
        .saturating_add(side * dims + axis)
}

/// Block `i` of `words` (or of stored-box floats), in blocks of `len` (mask `i`, say);
/// empty if it lies past the end, so a caller's length rule turns a bad block number into
/// an empty answer.
#[inline(always)]
pub(crate) fn block<T>(words: &[T], i: usize, len: usize) -> &[T] {
    let start = i.saturating_mul(len);
    words
        .get(start..start.saturating_add(len))
        .unwrap_or_default()
}

/// Block `i` of `words`, mutably; empty if it lies past the end.
#[inline(always)]
pub(crate) fn block_mut(words: &mut [u64], i: usize, len: usize) -> &mut [u64] {
    let start = i.saturating_mul(len);
    words
        .get_mut(start..start.saturating_add(len))
        .unwrap_or_default()
}

/// The parts of a storage.
#[derive(Debug)]
pub struct Parts<'a> {
    /// Live mask, `W` words.
    pub live: &'a [u64],
    /// Masks, `W` words each.
    pub masks: &'a [u64],
    /// Summaries, `ceil(W/64)` words per mask, or empty when the storage keeps none.
    pub summaries: &'a [u64],
    /// The id map, `64 · W` words, or empty.
    pub id_map: &'a [u64],
    /// Coarse summaries, [`coarse_words_per_mask`] words per mask, or empty (the index
    /// then reads every summary word).
    pub coarse: &'a [u64],
}

/// The parts of a storage, mutably.
#[derive(Debug)]
pub struct PartsMut<'a> {
    /// Live mask, `W` words.
    pub live: &'a mut [u64],
    /// Masks, `W` words each.
    pub masks: &'a mut [u64],
    /// Summaries, `ceil(W/64)` words per mask, or empty.
    pub summaries: &'a mut [u64],
    /// The id map, `64 · W` words, or empty.
    pub id_map: &'a mut [u64],
    /// Coarse summaries, [`coarse_words_per_mask`] words per mask, or empty.
    pub coarse: &'a mut [u64],
}

/// Coarse summary words per mask for `summary_words` summary words per mask: bit `j` of
/// a mask's coarse summary is set iff its summary word `j` is non-zero. `ceil(summary_words
/// / 64)` once a mask has more than 4 summary words (over 16,384 objects), else 0: up to
/// 4 summary words a query reads them inline, as cheaply as a coarse word.
pub const fn coarse_words_per_mask(summary_words: usize) -> usize {
    if summary_words > 4 {
        summary_words.div_ceil(64)
    } else {
        0
    }
}

/// Writes the coarse summaries of `summaries` (`summary_words` words per mask) into
/// `coarse` ([`coarse_words_per_mask`]`(summary_words)` words per mask), as many masks as
/// both hold.
pub fn write_coarse_summaries(summaries: &[u64], summary_words: usize, coarse: &mut [u64]) {
    let cw = coarse_words_per_mask(summary_words);
    if cw == 0 {
        return;
    }
    // The coarse chunks taken by `next`, not zipped in: the zip's length divides by the
    // chunk size, a division-by-zero panic path (the firmware link check).
    let mut coarse = coarse.chunks_mut(cw.max(1));
    for summary in summaries.chunks(summary_words.max(1)) {
        let Some(coarse) = coarse.next() else {
            return;
        };
        summarize(summary, coarse);
    }
}

/// Writes the summary of one mask's `words` into `bits`: bit `i` set iff word `i` is
/// non-zero, every other bit clear (a summary from its mask, or a coarse summary from its
/// summary).
pub(crate) fn summarize(words: &[u64], bits: &mut [u64]) {
    bits.fill(0);
    for (i, &word) in words.iter().enumerate() {
        if let Some(b) = bits.get_mut(i / 64) {
            *b |= u64::from(word != 0) << (i % 64);
        }
    }
}

/// Words for an index, read-only: enough for every query. The index checks, when it is
/// created, that the parts are large enough for its grid and layout; extra words are
/// unused. [`RomStorage`] is one over `&'static [u64]`, for an index kept in flash.
pub trait Storage {
    /// `W`: words per mask; the object capacity is `64 · W`.
    fn words_per_mask(&self) -> usize;
    /// The parts.
    fn parts(&self) -> Parts<'_>;
    /// The stored boxes (see the [module docs](self)): [`box_floats`]`(D, W)` floats, or
    /// empty when the storage has no room for them (the default).
    fn boxes(&self) -> &[f32] {
        &[]
    }
    /// Whether [`Storage::words_per_mask`] is the same for every value of the type (a
    /// const generic, as in [`ArrayStorage`]), so that the compiler knows it. On bare
    /// metal only such storages compile the small-index fast paths: any other takes the
    /// general path, which answers the same with one copy of the query code instead of
    /// two (the firmware test's `full` binary: 17 KB less flash). `false` by default.
    fn fixed_words(&self) -> bool {
        false
    }
}

/// Words an index can also change: what the updates (insert, remove, build, clear, ...)
/// need.
pub trait StorageMut: Storage {
    /// The parts, mutably.
    fn parts_mut(&mut self) -> PartsMut<'_>;
    /// The stored boxes, mutably (empty when the storage has no room for them).
    fn boxes_mut(&mut self) -> &mut [f32] {
        &mut []
    }
}

/// `Storage` for a borrow of a storage, forwarding every method.
macro_rules! borrowed_storage {
    ($(#[$doc:meta])* $borrow:ty) => {
        $(#[$doc])*
        impl<S: Storage + ?Sized> Storage for $borrow {
            fn words_per_mask(&self) -> usize {
                (**self).words_per_mask()
            }
            fn parts(&self) -> Parts<'_> {
                (**self).parts()
            }
            fn boxes(&self) -> &[f32] {
                (**self).boxes()
            }
            fn fixed_words(&self) -> bool {
                (**self).fixed_words()
            }
        }
    };
}

borrowed_storage!(
    /// A borrowed storage: the index reads the caller's words where they are, so a large
    /// storage (a `static`, say) is never moved or copied.
    &S
);
borrowed_storage!(
    /// A borrowed storage, read-only through a mutable borrow.
    &mut S
);

/// A mutably borrowed storage: `BinaryMasks::new(grid, &mut storage)` builds the index
/// in the caller's words, in place.
impl<S: StorageMut + ?Sized> StorageMut for &mut S {
    fn parts_mut(&mut self) -> PartsMut<'_> {
        (**self).parts_mut()
    }
    fn boxes_mut(&mut self) -> &mut [f32] {
        (**self).boxes_mut()
    }
}

/// The sizes of a storage: `masks` masks of `words_per_mask` words, with or without
/// summaries. [`Options::shape`](crate::Options::shape) computes it for a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Shape {
    /// Number of masks.
    pub masks: usize,
    /// `W`.
    pub words_per_mask: usize,
    /// Whether summaries are kept.
    pub summaries: bool,
    /// Whether an id map is kept (curve-ordered slots).
    pub id_map: bool,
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

    /// Coarse summary words per mask ([`coarse_words_per_mask`]), 0 without summaries.
    /// Not part of [`Shape::words`]: only storages with room for them keep them.
    pub const fn coarse_words_per_mask(&self) -> usize {
        coarse_words_per_mask(self.summary_words_per_mask())
    }

    /// Id-map words: `64 · W`, or 0 without a map.
    pub const fn id_map_words(&self) -> usize {
        if self.id_map {
            self.words_per_mask.saturating_mul(64)
        } else {
            0
        }
    }

    /// Total words: live mask, masks, summaries and id map (`usize::MAX` if that does not
    /// fit in memory at all, so no buffer matches it).
    pub const fn words(&self) -> usize {
        self.words_per_mask
            .saturating_mul(self.masks.saturating_add(1))
            .saturating_add(self.summary_words_per_mask().saturating_mul(self.masks))
            .saturating_add(self.id_map_words())
    }

    /// Words of all the masks and of all the summaries: where a buffer of this shape
    /// splits after its live mask (the id map is the rest).
    const fn mask_and_summary_words(&self) -> (usize, usize) {
        (
            self.words_per_mask.saturating_mul(self.masks),
            self.summary_words_per_mask().saturating_mul(self.masks),
        )
    }
}

/// Owned storage for up to `S` masks on each of `D` axes and `64 · W` objects, as
/// fixed-size arrays: no allocation, the size known and checked at compile time. `SW` is
/// the summary words per mask: 0 (no summaries) or `ceil(W/64)`. The prefix/suffix layout
/// needs `S >= 2·M` on each axis. `IW` is `W` to keep an id map (curve-ordered slots), or 0.
/// `BW` is `W` to keep the objects' boxes ([`Options::stored_boxes`](crate::Options::stored_boxes)),
/// or 0.
///
/// Two storages are equal when every word (live mask, masks, summaries, id map) and every
/// stored box coordinate (bit for bit) is equal.
#[derive(Clone, Debug)]
pub struct ArrayStorage<
    const D: usize,
    const S: usize,
    const W: usize,
    const SW: usize = 0,
    const IW: usize = 0,
    const BW: usize = 0,
> {
    live: [u64; W],
    masks: [[[u64; W]; S]; D],
    summaries: [[[u64; SW]; S]; D],
    id_map: [[u64; 64]; IW],
    /// Lower faces (`[0]`) and upper faces (`[1]`), per axis, per word, per bit.
    boxes: [[[[f32; 64]; BW]; D]; 2],
}

/// Stored boxes compared bit for bit, so equality is an equivalence (`Eq`) even for a
/// NaN a caller wrote through [`StorageMut::boxes_mut`].
fn same_floats(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > PartialEq for ArrayStorage<D, S, W, SW, IW, BW>
{
    fn eq(&self, other: &Self) -> bool {
        self.live == other.live
            && self.masks == other.masks
            && self.summaries == other.summaries
            && self.id_map == other.id_map
            && same_floats(self.boxes(), other.boxes())
    }
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > Eq for ArrayStorage<D, S, W, SW, IW, BW>
{
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > ArrayStorage<D, S, W, SW, IW, BW>
{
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
        assert!(BW == 0 || BW == W, "BW must be 0 or W");
    };

    /// Zeroed storage. Its parameters are checked at compile time.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::CHECK;
        Self {
            live: [0; W],
            masks: [[[0; W]; S]; D],
            summaries: [[[0; SW]; S]; D],
            id_map: [[0; 64]; IW],
            boxes: [[[[0.0; 64]; BW]; D]; 2],
        }
    }
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > Default for ArrayStorage<D, S, W, SW, IW, BW>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > Storage for ArrayStorage<D, S, W, SW, IW, BW>
{
    fn words_per_mask(&self) -> usize {
        W
    }
    fn fixed_words(&self) -> bool {
        true
    }
    fn parts(&self) -> Parts<'_> {
        Parts {
            live: &self.live,
            masks: self.masks.as_flattened().as_flattened(),
            summaries: self.summaries.as_flattened().as_flattened(),
            id_map: self.id_map.as_flattened(),
            coarse: &[],
        }
    }
    fn boxes(&self) -> &[f32] {
        self.boxes.as_flattened().as_flattened().as_flattened()
    }
}

impl<
        const D: usize,
        const S: usize,
        const W: usize,
        const SW: usize,
        const IW: usize,
        const BW: usize,
    > StorageMut for ArrayStorage<D, S, W, SW, IW, BW>
{
    fn parts_mut(&mut self) -> PartsMut<'_> {
        PartsMut {
            live: &mut self.live,
            masks: self.masks.as_flattened_mut().as_flattened_mut(),
            summaries: self.summaries.as_flattened_mut().as_flattened_mut(),
            id_map: self.id_map.as_flattened_mut(),
            coarse: &mut [],
        }
    }
    fn boxes_mut(&mut self) -> &mut [f32] {
        self.boxes
            .as_flattened_mut()
            .as_flattened_mut()
            .as_flattened_mut()
    }
}

/// A caller's buffer of words, split into the parts.
///
/// Two buffer storages are equal when their words are equal part by part (not when they
/// borrow the same buffer). There is no `Clone`: the storage holds the caller's `&mut`
/// borrow, which cannot be shared; copy the words into a second buffer and wrap that instead.
#[derive(Debug)]
pub struct BufferStorage<'a> {
    live: &'a mut [u64],
    masks: &'a mut [u64],
    summaries: &'a mut [u64],
    id_map: &'a mut [u64],
    /// Always empty: a caller's buffer holds the words of [`Shape::words`] only.
    coarse: &'a mut [u64],
    boxes: &'a mut [f32],
}

impl PartialEq for BufferStorage<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.live == other.live
            && self.masks == other.masks
            && self.summaries == other.summaries
            && self.id_map == other.id_map
            && same_floats(self.boxes, other.boxes)
    }
}

impl Eq for BufferStorage<'_> {}

impl<'a> BufferStorage<'a> {
    /// Wraps `buf` for `masks` masks without summaries (`masks` is the grid's total slices
    /// in the plain layout). The buffer must hold exactly `W · (1 + masks)` words for some
    /// `W >= 1` (see [`BufferStorage::words_needed`]); `W` is taken from its length.
    pub fn new(buf: &'a mut [u64], masks: usize) -> Result<Self, Error> {
        let per_word = masks.saturating_add(1);
        if buf.is_empty() || !buf.len().is_multiple_of(per_word) || buf.len() / per_word > MAX_WORDS
        {
            return Err(Error::BufferNotMultiple {
                unit: per_word,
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
                id_map: false,
            },
        )
    }

    /// Wraps `buf`, which must hold exactly `shape.words()` words.
    pub fn with_shape(buf: &'a mut [u64], shape: Shape) -> Result<Self, Error> {
        let w = shape.words_per_mask;
        if w == 0 || w > MAX_WORDS {
            return Err(Error::WordsPerMask { words: w });
        }
        let wrong = Error::BufferSize {
            expected: shape.words(),
            got: buf.len(),
        };
        if buf.len() != shape.words() {
            return Err(wrong);
        }
        // The length matches the shape, so the splits succeed; checked anyway, as an error.
        let (mask_words, summary_words) = shape.mask_and_summary_words();
        let (live, rest) = buf.split_at_mut_checked(w).ok_or(wrong)?;
        let (masks, rest) = rest.split_at_mut_checked(mask_words).ok_or(wrong)?;
        let (summaries, id_map) = rest.split_at_mut_checked(summary_words).ok_or(wrong)?;
        Ok(Self {
            live,
            masks,
            summaries,
            id_map,
            coarse: &mut [],
            boxes: &mut [],
        })
    }

    /// This storage with room for stored boxes in `boxes`, which should hold
    /// [`box_floats`]`(D, W)` floats (opening an index with
    /// [`Options::stored_boxes`](crate::Options::stored_boxes) checks that).
    pub fn with_boxes(self, boxes: &'a mut [f32]) -> Self {
        Self { boxes, ..self }
    }

    /// Words a buffer needs to hold `capacity` objects (rounded up to 64) over `masks`
    /// masks, without summaries (`usize::MAX` if that does not fit in memory at all).
    pub const fn words_needed(masks: usize, capacity: usize) -> usize {
        capacity
            .div_ceil(64)
            .saturating_mul(masks.saturating_add(1))
    }
}

/// `Storage` for a storage of borrowed slices (fields `live`, `masks`, `summaries`,
/// `id_map`, `boxes`): [`BufferStorage`] (`&mut`) and [`RomStorage`] (`&`) read alike.
macro_rules! slice_storage {
    ($ty:ident) => {
        impl Storage for $ty<'_> {
            fn words_per_mask(&self) -> usize {
                self.live.len()
            }
            fn parts(&self) -> Parts<'_> {
                Parts {
                    live: self.live,
                    masks: self.masks,
                    summaries: self.summaries,
                    id_map: self.id_map,
                    coarse: self.coarse,
                }
            }
            fn boxes(&self) -> &[f32] {
                self.boxes
            }
        }
    };
}

slice_storage!(BufferStorage);

impl StorageMut for BufferStorage<'_> {
    fn parts_mut(&mut self) -> PartsMut<'_> {
        PartsMut {
            live: self.live,
            masks: self.masks,
            summaries: self.summaries,
            id_map: self.id_map,
            coarse: self.coarse,
        }
    }
    fn boxes_mut(&mut self) -> &mut [f32] {
        self.boxes
    }
}

/// Read-only words, such as a `static` array in flash written at compile time (see
/// `slicemask_std::rom`): an index over it answers every query and cannot change.
#[derive(Clone, Copy, Debug)]
pub struct RomStorage<'a> {
    live: &'a [u64],
    masks: &'a [u64],
    summaries: &'a [u64],
    id_map: &'a [u64],
    /// Empty, unless this is a view of a storage that keeps coarse summaries.
    coarse: &'a [u64],
    boxes: &'a [f32],
}

impl<'a> RomStorage<'a> {
    /// Reads `words`, which must hold exactly `shape.words()` words laid out as in a
    /// [`BufferStorage`] of that shape (live mask, masks, summaries, id map).
    pub const fn new(words: &'a [u64], shape: Shape) -> Result<Self, Error> {
        let w = shape.words_per_mask;
        let wrong = Error::BufferSize {
            expected: shape.words(),
            got: words.len(),
        };
        if w == 0 || w > MAX_WORDS || words.len() != shape.words() {
            return Err(wrong);
        }
        let (mask_words, summary_words) = shape.mask_and_summary_words();
        let Some((live, rest)) = words.split_at_checked(w) else {
            return Err(wrong);
        };
        let Some((masks, rest)) = rest.split_at_checked(mask_words) else {
            return Err(wrong);
        };
        let Some((summaries, id_map)) = rest.split_at_checked(summary_words) else {
            return Err(wrong);
        };
        Ok(Self {
            live,
            masks,
            summaries,
            id_map,
            coarse: &[],
            boxes: &[],
        })
    }

    /// This storage with the stored boxes `boxes` ([`box_floats`]`(D, W)` floats, laid out
    /// as the [module docs](self) say).
    pub const fn with_boxes(self, boxes: &'a [f32]) -> Self {
        Self { boxes, ..self }
    }

    /// A read-only view of another storage's parts and boxes.
    pub(crate) fn view(parts: Parts<'a>, boxes: &'a [f32]) -> Self {
        Self {
            live: parts.live,
            masks: parts.masks,
            summaries: parts.summaries,
            id_map: parts.id_map,
            coarse: parts.coarse,
            boxes,
        }
    }
}

slice_storage!(RomStorage);
