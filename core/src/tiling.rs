//! [`Tiling`]: space cut into tiles a few mean box widths wide, each box entered in every
//! tile it overlaps. The column sweep's columns and `slicemask-std`'s grid broad phase's
//! cells are both tilings; a pair of boxes is reported by one tile only, the one holding
//! the lower corner of their intersection ([`Tiling::for_each_tile`]'s flags).

use crate::{Aabb, Error};

/// Most tiles on one axis (so a tile number fits 16 bits).
pub const MAX_TILES: u32 = 1 << 16;

/// The extent of a set of boxes on each axis and how many mean box widths it spans.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent<const D: usize> {
    lo: [f32; D],
    hi: [f32; D],
    resolution: [f32; D],
    boxes: usize,
}

impl<const D: usize> Extent<D> {
    /// The extent of `boxes`, each checked: a NaN or infinite coordinate
    /// ([`Error::NonFinite`]) or `lo > hi` ([`Error::InvertedBox`]) is an error.
    pub fn of(boxes: &[Aabb<D>]) -> Result<Self, Error> {
        let mut lo = [f32::INFINITY; D];
        let mut hi = [f32::NEG_INFINITY; D];
        let mut width = [0.0f32; D];
        for b in boxes {
            b.check()?;
            for axis in 0..D {
                lo[axis] = lo[axis].min(b.lo[axis]);
                hi[axis] = hi[axis].max(b.hi[axis]);
                width[axis] += b.hi[axis] - b.lo[axis];
            }
        }
        let count = boxes.len() as f32;
        let mut resolution = [0.0f32; D];
        for axis in 0..D {
            let extent = hi[axis] - lo[axis];
            // Zero-width scenes and points (mean 0) get at most `MAX_TILES` widths.
            if extent > 0.0 && extent.is_finite() {
                let mean = width[axis] / count;
                resolution[axis] = extent / mean.max(extent / MAX_TILES as f32);
            }
        }
        Ok(Self {
            lo,
            hi,
            resolution,
            boxes: boxes.len(),
        })
    }

    /// Mean box widths in the extent, per axis (0 on an axis of zero extent).
    pub fn resolution(&self) -> [f32; D] {
        self.resolution
    }
}

/// A grid of tiles over an [`Extent`]: per axis an origin, tiles per unit length and a
/// count. Coordinates outside the extent fall in the edge tiles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tiling<const D: usize> {
    origin: [f32; D],
    scale: [f32; D],
    tiles: [u32; D],
}

/// The tiles a box overlaps: its first and last tile on each axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span<const D: usize> {
    first: [u16; D],
    last: [u16; D],
}

impl<const D: usize> Span<D> {
    /// Tiles in the span.
    pub fn tiles(&self) -> usize {
        // Zipped, not indexed: no bounds check is left to the optimizer to remove.
        self.first
            .iter()
            .zip(&self.last)
            .map(|(&first, &last)| usize::from(last.saturating_sub(first)) + 1)
            .product()
    }
}

impl<const D: usize> Tiling<D> {
    /// Tiles `widths` mean box widths wide on the axes where `tiled` is set (one tile on
    /// the others), then coarsened, the finest axis halved at a time, until there are no
    /// more tiles than boxes and `boxes` make no more than `entries_per_box` entries per
    /// box on average. Returns the tiling and the entries of `boxes` (those `extent` was
    /// measured over) in it.
    pub fn new(
        boxes: &[Aabb<D>],
        extent: &Extent<D>,
        tiled: [bool; D],
        widths: f32,
        entries_per_box: usize,
    ) -> (Self, usize) {
        if extent.boxes == 0 {
            // No extent (its faces are the empty box's infinities): one tile at the origin.
            let one = Self {
                origin: [0.0; D],
                scale: [0.0; D],
                tiles: [1; D],
            };
            return (one, 0);
        }
        let mut tiling = Self {
            origin: extent.lo,
            scale: [0.0; D],
            tiles: [1; D],
        };
        for axis in 0..D {
            let resolution = extent.resolution[axis];
            if !tiled[axis] || resolution <= 0.0 {
                continue;
            }
            // `as` truncates and saturates; the operands are finite and positive.
            let tiles = ((resolution / widths) as u32).clamp(1, MAX_TILES);
            tiling.tiles[axis] = tiles;
            tiling.scale[axis] = tiles as f32 / (extent.hi[axis] - extent.lo[axis]);
        }
        loop {
            // The axis with the most tiles, and their number.
            let (finest, most) = tiling
                .tiles
                .iter()
                .enumerate()
                .fold(
                    (0, 1),
                    |best, (a, &t)| if t > best.1 { (a, t) } else { best },
                );
            if most <= 1 || tiling.tile_count() <= extent.boxes {
                let entries = boxes
                    .iter()
                    .fold(0usize, |n, b| n.saturating_add(tiling.span(b).tiles()));
                if most <= 1 || entries <= extent.boxes.saturating_mul(entries_per_box) {
                    return (tiling, entries);
                }
            }
            tiling.coarsen(finest);
        }
    }

    /// Halves the tiles on `axis`.
    fn coarsen(&mut self, axis: usize) {
        if let (Some(t), Some(s)) = (self.tiles.get_mut(axis), self.scale.get_mut(axis)) {
            let extent = *t as f32 / *s;
            *t = (*t / 2).max(1);
            *s = *t as f32 / extent;
        }
    }

    /// Tiles per axis.
    pub fn tiles(&self) -> [u32; D] {
        self.tiles
    }

    /// Tiles in all: the tiles per axis multiplied.
    pub fn tile_count(&self) -> usize {
        self.tiles
            .iter()
            .fold(1usize, |n, &t| n.saturating_mul(t as usize))
    }

    /// Tile of coordinate `x` on `axis` (monotone in `x`, clamped to the tiles).
    #[inline(always)]
    pub fn tile(&self, axis: usize, x: f32) -> u32 {
        let (Some(&origin), Some(&scale), Some(&tiles)) = (
            self.origin.get(axis),
            self.scale.get(axis),
            self.tiles.get(axis),
        ) else {
            return 0;
        };
        // `as` saturates: below the origin (and NaN) is tile 0.
        (((x - origin) * scale) as u32).min(tiles - 1)
    }

    /// The tiles `b` overlaps.
    #[inline(always)]
    pub fn span(&self, b: &Aabb<D>) -> Span<D> {
        // Tile numbers are below `MAX_TILES`: 16 bits.
        let (mut first, mut last) = ([0u16; D], [0u16; D]);
        let faces = b.lo.iter().zip(&b.hi);
        for (a, ((f, l), (&lo, &hi))) in first.iter_mut().zip(&mut last).zip(faces).enumerate() {
            (*f, *l) = (self.tile(a, lo) as u16, self.tile(a, hi) as u16);
        }
        Span { first, last }
    }

    /// The number of the first tile of `span` (axis 0 counts fastest).
    #[inline(always)]
    pub fn first_tile(&self, span: &Span<D>) -> usize {
        (0..D).rev().fold(0usize, |tile, axis| {
            tile * self.tiles[axis] as usize + usize::from(span.first[axis])
        })
    }

    /// Calls `f(tile, flags)` for every tile of `span`, in ascending tile order (axis 0
    /// counts fastest); bit `a` of `flags` says the tile holds the box's lower face on
    /// axis `a`. Two overlapping boxes meet in exactly one tile where their flags, OR'd,
    /// have every bit of the tiled axes: the one holding the lower corner of their
    /// intersection (the rule that reports each pair once).
    #[inline]
    pub fn for_each_tile(&self, span: &Span<D>, mut f: impl FnMut(usize, u32)) {
        let (first, last) = (span.first, span.last);
        let mut at = first;
        loop {
            let (mut tile, mut flags) = (0usize, 0u32);
            for axis in (0..D).rev() {
                tile = tile * self.tiles[axis] as usize + usize::from(at[axis]);
                flags |= u32::from(at[axis] == first[axis]) << axis;
            }
            f(tile, flags);
            // Next tile, odometer-wise: axis 0 fastest, as the tile number counts.
            let mut axis = 0;
            loop {
                let (Some(now), Some(&end), Some(&start)) =
                    (at.get_mut(axis), last.get(axis), first.get(axis))
                else {
                    return;
                };
                if *now < end {
                    *now += 1;
                    break;
                }
                *now = start;
                axis += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize, side: f32) -> impl Iterator<Item = Aabb<2>> {
        (0..n * n).map(move |i| {
            let (x, y) = ((i % n) as f32, (i / n) as f32);
            Aabb::new([x, y], [x + side, y + side])
        })
    }

    #[test]
    fn tiles_follow_the_mean_width_and_the_budgets() {
        let boxes: heapless::Vec<Aabb<2>, 400> = lattice(20, 0.5).collect();
        let extent = Extent::of(&boxes).expect("finite boxes");
        // 19.5 units of extent, mean width 0.5: 39 widths, tiles of 3 widths: 13.
        let (tiling, entries) = Tiling::new(&boxes, &extent, [true, false], 3.0, 4);
        assert_eq!(tiling.tiles(), [13, 1]);
        assert_eq!(entries, boxes.iter().map(|b| tiling.span(b).tiles()).sum());
        // Tiles of a tenth of a width: 390 per axis, past both budgets, so coarsened.
        let (fine, entries) = Tiling::new(&boxes, &extent, [true, true], 0.1, 4);
        assert!(fine.tile_count() <= boxes.len(), "{:?}", fine.tiles());
        assert!(entries <= 4 * boxes.len());
    }

    #[test]
    fn one_tile_reports_each_overlapping_pair() {
        let boxes: heapless::Vec<Aabb<2>, 64> = lattice(8, 1.5).collect();
        let extent = Extent::of(&boxes).expect("finite boxes");
        let (tiling, _) = Tiling::new(&boxes, &extent, [true, true], 1.0, 8);
        assert!(tiling.tile_count() > 1);
        for a in &boxes {
            for b in &boxes {
                let mut reported = 0;
                tiling.for_each_tile(&tiling.span(a), |ta, fa| {
                    tiling.for_each_tile(&tiling.span(b), |tb, fb| {
                        reported += usize::from(ta == tb && fa | fb == 0b11);
                    });
                });
                // Boxes that do not overlap may share a tile too: the exact test
                // drops them. Overlapping ones are reported by exactly one.
                if a.intersects(b) {
                    assert_eq!(reported, 1, "{a:?} {b:?}");
                }
            }
        }
    }

    #[test]
    fn degenerate_extents_get_one_tile() {
        let none: [Aabb<2>; 0] = [];
        let (empty, entries) =
            Tiling::new(&none, &Extent::of(&none).expect("empty"), [true; 2], 3.0, 4);
        assert_eq!((empty.tile_count(), entries), (1, 0));
        let points = [Aabb::new([1.0, 2.0], [1.0, 2.0]); 5];
        let extent = Extent::of(&points).expect("finite");
        assert_eq!(extent.resolution(), [0.0, 0.0]);
        let (tiling, entries) = Tiling::new(&points, &extent, [true; 2], 3.0, 4);
        assert_eq!((tiling.tiles(), entries), ([1, 1], 5));
        let nan = [Aabb::new([f32::NAN, 0.0], [1.0, 1.0])];
        assert!(Extent::of(&nan).is_err());
    }
}
