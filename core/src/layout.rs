//! How an index lays its masks out, and the options chosen at construction.

use crate::storage::Shape;
use crate::Grid;

/// How the masks of each axis are laid out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Layout {
    /// The paper's layout: one mask per slice, bit `i` of `S[s]` set iff object `i` covers
    /// slice `s`. `k·M` masks. A box over slices `a..=b` ORs `b - a + 1` masks per axis.
    #[default]
    Slices,
    /// Prefix and suffix masks: `L[s]` holds the objects whose first slice is `<= s`,
    /// `H[s]` those whose last slice is `>= s`. Slices `a..=b` on an axis are `H[a] & L[b]`,
    /// so every cell or box query ANDs `2·k` masks whatever its width. `2·k·M` masks:
    /// twice the memory, and an update touches `O(M)` masks instead of the box's slices.
    PrefixSuffix,
}

/// The order in which `build` and `reorder` number objects internally when
/// [`Options::curve_ids`] is on (callers keep their own ids through the id map).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum IdOrder {
    /// Along the Z (Morton) curve of the box centres: near objects share words, which
    /// makes summaries sparse for cell and box queries. The curve jumps between distant
    /// regions, so one word can hold objects from two of them (see [`IdOrder::Hilbert`]).
    Morton,
    /// By the lower box face along the axis whose extent, in slices, is largest relative
    /// to the boxes' mean width (the order of sort-and-sweep). Self pairs then read only a
    /// contiguous run of words per object (see [`crate::query::broad_phase`]).
    Sweep,
    /// Tiled sweep order: by column (tiles about one widest box wide on every axis but
    /// the sweep axis), then by the lower face on the sweep axis. Exact self pairs then
    /// read `O(1)` boxes per object (see [`crate::query::broad_phase`]); cell and box
    /// queries find near objects in few words, as with curve order.
    Tiled,
    // Last, so the variants before it keep their indices (serde's in compact formats).
    /// Along the Hilbert curve of the box centres ([`crate::curve::hilbert_key`]): as
    /// Morton order, but the curve never jumps, so a word's objects stay in one region and
    /// fewer words pass a query's summaries (at 10^6 uniform boxes, 4.5 words against
    /// Morton's 7.2 a box query).
    #[default]
    Hilbert,
}

/// Construction options of a [`BinaryMasks`](crate::BinaryMasks) index.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Options {
    /// The mask layout.
    pub layout: Layout,
    /// Keep a summary bit per mask word (is it non-zero?), so queries touch only the
    /// words that can hold an answer. Costs `1/64` more memory.
    pub summaries: bool,
    /// Number objects internally along a curve of their box centres at `build`
    /// (and `reorder`), so that near objects share words; callers keep their own ids
    /// through an id map of 8 bytes per object slot.
    pub curve_ids: bool,
    /// Which order curve ids follow.
    pub id_order: IdOrder,
    /// Keep each object's box in the storage, as `f32` faces by slot beside the masks
    /// (`2 · D · 4` bytes per object slot), so exact queries need no caller boxes:
    /// see [`BinaryMasks::boxes`](crate::BinaryMasks::boxes). Absent in serialized options
    /// written before it existed: off.
    #[cfg_attr(feature = "serde", serde(default))]
    pub stored_boxes: bool,
}

impl Options {
    /// The plain layout without summaries: the paper's index.
    pub const PLAIN: Options = Options {
        layout: Layout::Slices,
        summaries: false,
        curve_ids: false,
        id_order: IdOrder::Hilbert,
        stored_boxes: false,
    };

    /// These options with `layout`.
    pub const fn with_layout(mut self, layout: Layout) -> Self {
        self.layout = layout;
        self
    }

    /// These options with summaries on or off.
    pub const fn with_summaries(mut self, on: bool) -> Self {
        self.summaries = on;
        self
    }

    /// These options with curve-ordered ids on or off.
    pub const fn with_curve_ids(mut self, on: bool) -> Self {
        self.curve_ids = on;
        self
    }

    /// These options with curve ids on, in `order`.
    pub const fn with_id_order(mut self, order: IdOrder) -> Self {
        self.curve_ids = true;
        self.id_order = order;
        self
    }

    /// These options with stored boxes on or off.
    pub const fn with_stored_boxes(mut self, on: bool) -> Self {
        self.stored_boxes = on;
        self
    }

    /// Masks kept for an axis of `m` slices.
    pub const fn masks_per_axis(&self, m: u32) -> usize {
        match self.layout {
            Layout::Slices => m as usize,
            Layout::PrefixSuffix => 2 * m as usize,
        }
    }

    /// Masks kept for `grid`.
    pub fn masks<const D: usize>(&self, grid: &Grid<D>) -> usize {
        grid.slices().iter().map(|&m| self.masks_per_axis(m)).sum()
    }

    /// Stored-box floats these options need for `words_per_mask` words of `dims`-dimensional
    /// objects: [`box_floats`](crate::storage::box_floats), or 0 without stored boxes.
    pub const fn box_floats(&self, dims: usize, words_per_mask: usize) -> usize {
        if self.stored_boxes {
            crate::storage::box_floats(dims, words_per_mask)
        } else {
            0
        }
    }

    /// The storage shape for `grid` and `capacity` objects (rounded up to 64).
    pub fn shape<const D: usize>(&self, grid: &Grid<D>, capacity: usize) -> Shape {
        Shape {
            masks: self.masks(grid),
            words_per_mask: capacity.div_ceil(64).max(1),
            summaries: self.summaries,
            id_map: self.curve_ids,
        }
    }
}
