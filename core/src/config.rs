//! Automatic configuration: from a summary of the scene and the questions the caller will
//! ask, choose the slices per axis, the layout, summaries and id order.
//!
//! Everything here is `no_std` and allocation-free. [`SceneSummary::from_boxes`] reads the
//! boxes twice (bounds, then sizes and positions) into fixed-size histograms;
//! [`choose`] evaluates a cost model over a small set of option combinations and slice
//! counts per axis and returns the cheapest [`Config`]. The model's constants ([`COST`])
//! were measured by the `auto` bench's calibration group (see that bench), not guessed.
//!
//! ```
//! use slicemask::{config, Aabb};
//!
//! let boxes = [Aabb::new([0.0; 3], [0.1; 3]), Aabb::new([0.5; 3], [0.6; 3])];
//! let summary = config::SceneSummary::from_boxes(&boxes);
//! let chosen = config::choose(&summary, &config::Workload::BOXES);
//! let grid = chosen.grid()?;
//! assert!(grid.cover(&boxes[0]).is_ok());
//! # Ok::<(), slicemask::Error>(())
//! ```

use core::fmt;

use crate::grid::MAX_SLICES_PER_AXIS;
use crate::{Aabb, Error, Grid, IdOrder, Layout, Options};

/// Half-octave buckets of box widths: the top 9 bits of a non-negative `f32` below the
/// sign (8 exponent bits and the first mantissa bit).
pub const WIDTH_BUCKETS: usize = 512;

/// Buckets of box centres along each axis of the scene's bounds.
pub const POSITION_BUCKETS: usize = 64;

/// What the chooser knows about a scene: count, bounds and, per axis, a histogram of box
/// widths and of box centres. Fixed size whatever the number of boxes.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary<const D: usize> {
    /// Valid boxes summarised.
    pub count: u64,
    /// Boxes skipped because [`Aabb::check`] refused them (NaN, infinite, inverted).
    pub rejected: u64,
    /// The smallest box holding every valid box (`None` when there is none).
    pub bounds: Option<Aabb<D>>,
    /// Per axis, box widths counted by half-octave (see [`width_bucket`]).
    pub widths: [[u32; WIDTH_BUCKETS]; D],
    /// Per axis, box centres counted in [`POSITION_BUCKETS`] equal buckets of `bounds`.
    pub positions: [[u32; POSITION_BUCKETS]; D],
}

/// The half-octave bucket of a finite non-negative width.
pub fn width_bucket(width: f32) -> usize {
    let bits = width.max(0.0).to_bits();
    ((bits >> 22) as usize).min(WIDTH_BUCKETS - 1)
}

/// A representative width of bucket `bucket` (its geometric middle; 0 for bucket 0,
/// `f32::MAX` for the top buckets, those of infinite and NaN widths).
pub fn bucket_width(bucket: usize) -> f32 {
    if bucket == 0 {
        return 0.0;
    }
    let b = (bucket.min(WIDTH_BUCKETS - 1) as u32) << 22;
    // The top buckets have an all-ones exponent: their middle is a NaN (a signalling one
    // for bucket 510, which `f32::min` passes through on aarch64), so say `f32::MAX`.
    let middle = f32::from_bits(b | (1 << 21));
    if middle.is_finite() {
        middle
    } else {
        f32::MAX
    }
}

impl<const D: usize> SceneSummary<D> {
    /// The summary of no boxes.
    pub const fn empty() -> Self {
        Self {
            count: 0,
            rejected: 0,
            bounds: None,
            widths: [[0; WIDTH_BUCKETS]; D],
            positions: [[0; POSITION_BUCKETS]; D],
        }
    }

    /// Summarises `boxes` in two streaming passes; invalid boxes are counted in
    /// [`SceneSummary::rejected`] and otherwise ignored.
    pub fn from_boxes(boxes: &[Aabb<D>]) -> Self {
        let mut s = Self::empty();
        for b in boxes.iter().filter(|b| b.check().is_ok()) {
            s.bounds = Some(s.bounds.map_or(*b, |u| u.union(b)));
            s.count = s.count.saturating_add(1);
        }
        s.rejected = (boxes.len() as u64).saturating_sub(s.count);
        let Some(bounds) = s.bounds else {
            return s;
        };
        for b in boxes.iter().filter(|b| b.check().is_ok()) {
            for axis in 0..D {
                let width = f64::from(b.hi[axis]) - f64::from(b.lo[axis]);
                if let Some(c) = s.widths[axis].get_mut(width_bucket(width as f32)) {
                    *c = c.saturating_add(1);
                }
                let (lo, hi) = (f64::from(bounds.lo[axis]), f64::from(bounds.hi[axis]));
                let centre = 0.5 * (f64::from(b.lo[axis]) + f64::from(b.hi[axis]));
                let t = if hi > lo {
                    (centre - lo) / (hi - lo)
                } else {
                    0.0
                };
                let bucket = ((t * POSITION_BUCKETS as f64) as usize).min(POSITION_BUCKETS - 1);
                if let Some(c) = s.positions[axis].get_mut(bucket) {
                    *c = c.saturating_add(1);
                }
            }
        }
        s
    }

    /// The median box width on `axis` (robust: a floor spanning the scene does not move
    /// it); 0 for an empty scene or an axis out of range.
    pub fn median_width(&self, axis: usize) -> f32 {
        self.width_quantile(axis, 0.5)
    }

    /// The mean box width on `axis`, to half an octave; 0 for an empty scene or an axis
    /// out of range.
    pub fn mean_width(&self, axis: usize) -> f64 {
        let Some(hist) = self.widths.get(axis) else {
            return 0.0;
        };
        let (n, sum) = hist.iter().enumerate().filter(|&(_, &c)| c > 0).fold(
            (0f64, 0f64),
            |(n, sum), (b, &c)| {
                let c = f64::from(c);
                (n + c, sum + c * f64::from(bucket_width(b)))
            },
        );
        if n > 0.0 {
            sum / n
        } else {
            0.0
        }
    }

    /// The `q`-quantile (`0..=1`) of box widths on `axis`, to half an octave.
    pub fn width_quantile(&self, axis: usize, q: f64) -> f32 {
        let Some(hist) = self.widths.get(axis) else {
            return 0.0;
        };
        let total: u64 = hist.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return 0.0;
        }
        let target = (ceil(q.clamp(0.0, 1.0) * total as f64) as u64).max(1);
        let mut seen = 0u64;
        for (bucket, &c) in hist.iter().enumerate() {
            seen += u64::from(c);
            if seen >= target {
                return bucket_width(bucket);
            }
        }
        0.0
    }

    /// How evenly the centres spread along `axis`, in `(0, 1]`: 1 when every position
    /// bucket holds as many boxes, `1/64` when all share one. The scene's local density
    /// along the axis is its mean density over this.
    pub fn spread(&self, axis: usize) -> f64 {
        let Some(hist) = self.positions.get(axis) else {
            return 1.0;
        };
        let (n, sq) = hist.iter().fold((0f64, 0f64), |(n, sq), &c| {
            let c = f64::from(c);
            (n + c, sq + c * c)
        });
        // n boxes thrown at random into equal buckets give E[sum c^2] = n + n(n-1)/B, not
        // n^2/B: without taking the n off, 64 uniform boxes looked half as spread as they
        // are and got too many slices (the auto bench's 64-box rays and pairs).
        let excess = sq - n;
        if n < 2.0 || excess <= 0.0 {
            return 1.0;
        }
        (n * (n - 1.0) / (POSITION_BUCKETS as f64 * excess))
            .clamp(1.0 / POSITION_BUCKETS as f64, 1.0)
    }
}

/// The questions the caller will ask, as relative counts (how many of each per rebuild),
/// and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Workload {
    /// Cell queries (Q2).
    pub cells: f32,
    /// Box queries with the exact test.
    pub boxes: f32,
    /// Full self-pair passes (broad phase).
    pub pairs: f32,
    /// Rays that start anywhere in the scene or outside it (camera rays, probes).
    pub rays: f32,
    /// Rays that start on an object's surface (shadow, reflected and other secondary
    /// rays): each starts in a cell as full as those around objects, so it tests more
    /// candidates than a ray from anywhere, and finer slices pay more for it.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rays_from_surfaces: f32,
    /// Objects moved.
    pub moves: f32,
    /// Edge of a box query as a multiple of the median object width, per axis.
    pub query_scale: f32,
    /// The most bytes the index may use (masks, summaries, live mask and id map). `None`:
    /// [`default_budget`], so a sparse scene does not get thousands of slices for a
    /// nanosecond.
    pub memory_budget: Option<u64>,
}

impl Workload {
    /// Box queries of twice the median object size, nothing else.
    pub const BOXES: Workload = Workload {
        cells: 0.0,
        boxes: 1.0,
        pairs: 0.0,
        rays: 0.0,
        rays_from_surfaces: 0.0,
        moves: 0.0,
        query_scale: 2.0,
        memory_budget: None,
    };

    /// Only rays, from anywhere in the scene.
    pub const RAYS: Workload = Workload {
        rays: 1.0,
        boxes: 0.0,
        ..Workload::BOXES
    };

    /// Rendering with shadows: one camera ray a pixel and, where it hits, a shadow ray to
    /// each of `lights` lights from the surface it hit (priced as if every camera ray hit:
    /// a scene that fills the picture).
    pub const fn render(lights: f32) -> Workload {
        Workload {
            rays: 1.0,
            rays_from_surfaces: lights,
            boxes: 0.0,
            ..Workload::BOXES
        }
    }

    /// Only self pairs.
    pub const PAIRS: Workload = Workload {
        pairs: 1.0,
        boxes: 0.0,
        ..Workload::BOXES
    };

    /// Only cell queries.
    pub const CELLS: Workload = Workload {
        cells: 1.0,
        boxes: 0.0,
        ..Workload::BOXES
    };
}

impl Default for Workload {
    fn default() -> Self {
        Self::BOXES
    }
}

/// The measured constants of the cost model, in nanoseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// Fixed cost of one query (planning, dispatch).
    pub query: f64,
    /// One mask or summary word read in a streaming pass (plain layout, summary level).
    pub word: f64,
    /// One mask word read for a surviving summary bit (a scattered read, in cache).
    pub survivor: f64,
    /// Extra per surviving mask word when the index does not fit in the last-level cache.
    pub survivor_cold: f64,
    /// One candidate: id decode and exact test.
    pub candidate: f64,
    /// One mask bit probed or written (moves, an object's range in a pair pass).
    pub bit: f64,
    /// Building one object in curve order (sort and place): the price of `reorder`.
    pub reorder_object: f64,
    /// One grid cell a ray walks (level-2 ANDs, the packed words of its slices).
    pub ray_cell: f64,
    /// One object of an occupied cell a ray walks into, for the share it tests.
    pub ray_candidate: f64,
    /// Index bytes at which half the scattered reads are taken to miss the cache (about
    /// one core's share of the last-level cache).
    pub cache_bytes: f64,
}

/// The model's constants. `query`, `word`, `survivor`, `survivor_cold` and `candidate`
/// were fitted by `cargo bench -p slicemask-benches --bench auto -- calibrate` (box-query
/// times over M = 4..1024 and the four candidate options on uniform scenes of 4,096 to
/// 262,144 boxes, non-negative least squares on relative error; the table and fit are in
/// `benches/results/auto-calibration.md`), on an Intel Xeon @ 2.0 GHz (Sapphire Rapids,
/// 2 MB L2 per core, 35.8 MB L3) shared with other jobs (load average ~18), so they are
/// ratios more than absolute times. `survivor_cold` was fitted with an earlier form of the
/// miss share (a step at 2 MB); `cache_bytes` and the smooth share `bytes / (bytes +
/// cache_bytes)` came after and were not refitted. `bit` and `reorder_object` do not occur
/// in box queries:
/// `reorder_object` is the large-scene bench's build time with curve ids (368 ms for 2^20
/// boxes), `bit` one read-modify-write of a mask word.
/// `ray_cell` and `ray_candidate` were fitted on rays (least squares on relative error,
/// with a free per-ray constant for shading): `slicemask render` of the four SPD scenes
/// at 320×240 (primary and shadow rays, one thread) at each `-m` of 4..400, time per ray
/// against the model's cells and candidates (20.6 ns per cell, 5.73 ns per candidate); the box-query constants price too little per cell
/// (the old ray model, 18 ns per cell and 4.7 ns per candidate with the candidates of
/// every cell walked, gave SPD balls 96×96×48 and rendered it 2.1× slower than the best).
/// The exact tests per ray were later modelled as the objects along the path, each once,
/// plus a full cell for the rays that start on a surface
/// (`benches/results/auto-ray-calibration.md` counts the tests beside the model: within
/// 1.3× on the uniform scenes and 1.6× on the clustered ones at the grids chosen, where
/// the old term was off by up to 30×). The two constants were kept: a least-squares
/// refit on those samples picked worse configurations among them than they do.
pub const COST: CostModel = CostModel {
    query: 139.0,
    word: 0.74,
    survivor: 2.14,
    survivor_cold: 37.0,
    candidate: 9.3,
    bit: 1.0,
    reorder_object: 370.0,
    ray_cell: 20.6,
    ray_candidate: 5.73,
    cache_bytes: 16.0 * 1024.0 * 1024.0,
};

/// The mean of `|d_a|` over directions `d` uniform on the unit sphere of `D` dimensions
/// (`Γ(D/2) / (√π·Γ((D+1)/2))`), by `D`.
const MEAN_ABS_COSINE: [f64; 9] = [
    1.0,
    1.0,
    core::f64::consts::FRAC_2_PI,
    0.5,
    0.4244,
    0.375,
    0.3395,
    0.3125,
    0.2910,
];

/// The option combinations the chooser considers. Summaries without curve ids are left
/// out: with random ids nearly every word holds some object of every slab, so they only
/// add a level (measured in the large-scene bench). The last, ids in sweep order, is
/// offered only when the workload asks for pairs (it is the broad phase's order, see
/// [`crate::query::broad_phase`]; for box queries and rays it is plain BM with an id map).
pub const CANDIDATE_OPTIONS: [Options; 5] = [
    Options::PLAIN,
    Options::PLAIN.with_summaries(true).with_curve_ids(true),
    Options::PLAIN.with_layout(Layout::PrefixSuffix),
    Options::PLAIN
        .with_layout(Layout::PrefixSuffix)
        .with_summaries(true)
        .with_curve_ids(true),
    Options::PLAIN.with_id_order(IdOrder::Sweep),
];

/// Whether `options` number objects in sweep order (the broad phase's contiguous runs).
fn sweep_order(options: &Options) -> bool {
    options.curve_ids && options.id_order == IdOrder::Sweep
}

/// Slice counts tried per axis (roughly 1.25× apart).
const SLICE_STEPS: [u32; 37] = [
    1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 20, 24, 28, 32, 40, 48, 56, 64, 80, 96, 112, 128, 160,
    192, 224, 256, 320, 384, 448, 512, 640, 768, 1024, 1280, 1536, 2048,
];

/// How much more (as a fraction of the modelled optimum) [`choose`] accepts to pay for
/// fewer slices.
const SLICE_THRIFT: f64 = 0.03;

/// What a candidate pair of the small pass costs, as a share of [`CostModel::candidate`]:
/// a bit of a partner word in a register and one box test, no id decode or cache miss.
/// From the small bench's fixed-storage pass over 64 uniform boxes at M = 7 … 112 (0.93,
/// 0.84, 0.86, 0.88, 0.95, 1.03, 1.18, 1.37, 1.63 µs): what the sweep term leaves is
/// about 0.7 ns per modelled candidate, 1/13 of a box query's 9.3 ns.
const SMALL_PAIR_CANDIDATE: f64 = 0.075;

/// The fewest slices on an axis that the thrift step of [`choose`] goes down to.
const THRIFT_FLOOR: u32 = 32;

/// The most objects for which [`choose`] trades slices for memory.
const THRIFT_OBJECTS: f64 = 65_536.0;

/// The fewest objects for which [`choose`] keeps the boxes in the index, for box queries
/// with curve ids. The exact test then reads them by slot, and a query's candidates are
/// neighbours on the curve, so their boxes share cache lines; the caller's boxes, by id,
/// cost a miss each once they outgrow the cache. Measured with the chosen grid, both ways
/// in one process (AMD EPYC): 1.01× on 65,536 uniform boxes, 1.09-1.26× on 262,144,
/// 1.13-1.17× on 10^6; the auto bench's hand search, 1.16× on 65,536 clustered boxes
/// (many candidates a query: 2,698 against 2,317 ns at M = 256). Below 65,536 the caller's
/// boxes stay in the cache.
const STORED_BOXES_OBJECTS: f64 = 65_536.0;

/// The fewest objects from which [`choose`] does not offer the prefix/suffix layout: its
/// twice as many masks take twice the memory, and on scenes this large the extra misses
/// cost more than its fewer masks a query save, which the model does not price. Measured
/// with the chosen grids on uniform boxes (AMD EPYC, one process; "warm": one index's
/// queries repeated, "cold": the indexes alternating every 100 queries), slices layout
/// over prefix/suffix: 10^6 objects 1.05-1.09× faster warm, 1.24× cold, 97 MB against
/// 167 MB; 262,144 objects 0.97× warm, 1.19× cold, 18 MB against 44 MB; 65,536 objects
/// 0.88× warm (so prefix/suffix stays offered there), 1.07× cold.
const PREFIX_SUFFIX_MAX_OBJECTS: f64 = 131_072.0;

/// A chosen configuration: everything needed to build the index, and what the model
/// expects of it. Print it (`{}` or `{:?}`) to see it and pin it.
#[derive(Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config<const D: usize> {
    /// The grid's domain: the scene's bounds, widened where an axis has no extent.
    pub domain: Aabb<D>,
    /// Slices per axis.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_arrays"))]
    pub slices: [u32; D],
    /// Layout, summaries and id order.
    pub options: Options,
    /// The object count the model assumed.
    pub objects: u64,
    /// Modelled cost of the workload, in nanoseconds.
    pub estimated_ns: f64,
    /// Bytes of masks, summaries, live mask, id map and stored boxes at this object count.
    pub estimated_bytes: u64,
}

impl<const D: usize> Config<D> {
    /// The grid of this configuration.
    pub fn grid(&self) -> Result<Grid<D>, Error> {
        let mut slices = [1usize; D];
        for (s, &m) in slices.iter_mut().zip(self.slices.iter()) {
            *s = m as usize;
        }
        Grid::new(self.domain, slices)
    }

    /// Whether `reorder` pays before the next `queries` box queries, after `scattered`
    /// inserts since the last build or reorder: with curve ids an insert takes the lowest
    /// free slot, far from its neighbours on the curve, so every word it lands in survives
    /// more queries. Compares the modelled extra survivor reads with the price of a
    /// reorder (`n` objects sorted and placed again). Always `false` without curve ids.
    pub fn reorder_pays(&self, scattered: u64, queries: u64) -> bool {
        if !self.options.curve_ids || scattered == 0 {
            return false;
        }
        // A query ORs about three slices per axis for each surviving word.
        let per_axis = 3.0 * D as f64;
        // A scattered object makes its word survive a query when the query's slab meets it
        // on every axis: about the fraction of the domain one query's slices cover.
        let mut hit = 1.0;
        for &m in self.slices.iter() {
            hit *= (3.0 / f64::from(m.max(1))).min(1.0);
        }
        let extra_words = (scattered as f64).min(self.objects as f64 / 64.0 + 1.0);
        let lost = queries as f64 * extra_words * hit * per_axis * COST.survivor;
        lost > self.objects as f64 * COST.reorder_object
    }
}

fn layout_name(options: &Options) -> &'static str {
    match options.layout {
        Layout::Slices => "slices",
        Layout::PrefixSuffix => "prefix/suffix",
    }
}

impl<const D: usize> fmt::Display for Config<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "M = {:?}, layout {}, summaries {}, curve ids {}, stored boxes {} (for {} objects: ~{:.0} ns, {} bytes)",
            self.slices,
            layout_name(&self.options),
            if self.options.summaries { "on" } else { "off" },
            match (self.options.curve_ids, self.options.id_order) {
                (false, _) => "off",
                (true, IdOrder::Morton) => "on (Morton order)",
                (true, IdOrder::Hilbert) => "on (Hilbert order)",
                (true, IdOrder::Sweep) => "on (sweep order)",
                (true, IdOrder::Tiled) => "on (tiled order)",
            },
            if self.options.stored_boxes { "on" } else { "off" },
            self.objects,
            self.estimated_ns,
            self.estimated_bytes,
        )
    }
}

impl<const D: usize> fmt::Debug for Config<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Config")
            .field("domain", &self.domain)
            .field("slices", &self.slices)
            .field("options", &self.options)
            .field("objects", &self.objects)
            .field("estimated_ns", &self.estimated_ns)
            .field("estimated_bytes", &self.estimated_bytes)
            .finish()
    }
}

/// The per-axis facts the model uses.
#[derive(Clone, Copy, Debug)]
struct Axis {
    /// Domain extent.
    extent: f64,
    /// Extent the objects effectively fill (extent times spread).
    filled: f64,
    /// Median object width.
    width: f64,
    /// Mean object width (at most the extent): big objects count by their size.
    mean_width: f64,
    /// Box query edge.
    query: f64,
    /// `pairs[d]`: the share of ordered pairs of distinct boxes whose centres lie `d`
    /// position buckets apart (both signs), from the position histogram.
    pairs: [f64; POSITION_BUCKETS],
}

impl Axis {
    /// The expected share of the other boxes whose centres lie within a window of
    /// `window` (in the axis' units) around a box's centre: for clumps (SPD gears' layers)
    /// a slice thinner than the clump spacing leaves out the other clumps, which the mean
    /// density over `filled` does not see. Uniform centres give `window / extent`.
    fn share_within(&self, window: f64) -> f64 {
        let bucket = self.extent / POSITION_BUCKETS as f64;
        let k = (window / bucket).max(0.0);
        let half = 0.5 * k;
        let mut share = 0.0;
        for (d, &p) in self.pairs.iter().enumerate() {
            // Overlap of the window [-k/2, k/2] with a bucket centred d buckets away.
            let d = d as f64;
            let overlap = ((half).min(d + 0.5) - (-half).max(d - 0.5)).clamp(0.0, 1.0);
            if overlap <= 0.0 && d > half + 1.0 {
                break;
            }
            share += p * overlap;
        }
        share.clamp(0.0, 1.0)
    }
}

/// `pairs` of [`Axis`] from a position histogram (uniform when it has fewer than two
/// boxes).
fn pair_distances(hist: Option<&[u32; POSITION_BUCKETS]>) -> [f64; POSITION_BUCKETS] {
    let mut out = [0.0f64; POSITION_BUCKETS];
    let n: f64 = hist.map_or(0.0, |h| h.iter().map(|&c| f64::from(c)).sum());
    let Some(hist) = hist.filter(|_| n >= 2.0) else {
        // Centres spread evenly: distance d holds 2(B - d) of B^2 bucket pairs.
        let b = POSITION_BUCKETS as f64;
        for (d, o) in out.iter_mut().enumerate() {
            *o = if d == 0 {
                1.0 / b
            } else {
                2.0 * (b - d as f64) / (b * b)
            };
        }
        return out;
    };
    for (i, &ci) in hist.iter().enumerate() {
        let ci = f64::from(ci);
        if ci == 0.0 {
            continue;
        }
        for (j, &cj) in hist.iter().enumerate().skip(i) {
            let cj = f64::from(cj);
            if let Some(o) = out.get_mut(j - i) {
                *o += if i == j {
                    ci * (ci - 1.0)
                } else {
                    2.0 * ci * cj
                };
            }
        }
    }
    let total = n * (n - 1.0);
    for o in out.iter_mut() {
        *o /= total;
    }
    out
}

/// The domain for `summary`: its bounds, each axis of no extent widened around its
/// coordinate so the grid is valid (the unit box for an empty scene).
pub fn domain_of<const D: usize>(summary: &SceneSummary<D>) -> Aabb<D> {
    let Some(b) = summary.bounds else {
        return Aabb::new([0.0; D], [1.0; D]);
    };
    let largest = (0..D)
        .map(|a| f64::from(b.hi[a]) - f64::from(b.lo[a]))
        .fold(0.0f64, f64::max);
    let mut out = b;
    for axis in 0..D {
        if b.hi[axis] > b.lo[axis] {
            continue;
        }
        let at = f64::from(b.lo[axis]);
        let pad = (largest * 1e-3).max(at.abs() * 1e-3).max(1e-3);
        let max = f64::from(f32::MAX);
        out.lo[axis] = (at - pad).clamp(-max, max) as f32;
        out.hi[axis] = (at + pad).clamp(-max, max) as f32;
        if out.lo[axis] >= out.hi[axis] {
            // So near f32::MAX that the pad rounds away: step one representable value.
            out.lo[axis] = next_down(b.lo[axis]);
            out.hi[axis] = next_up(b.hi[axis]);
        }
    }
    out
}

fn next_up(x: f32) -> f32 {
    if x >= f32::MAX {
        return x;
    }
    let bits = x.to_bits();
    if x == 0.0 {
        f32::from_bits(1)
    } else if x > 0.0 {
        f32::from_bits(bits + 1)
    } else {
        f32::from_bits(bits - 1)
    }
}

fn next_down(x: f32) -> f32 {
    -next_up(-x)
}

/// What a workload does on one configuration, in the units the cost model prices: the
/// model's cost is the dot product with [`CostModel`]'s constants ([`Terms::ns`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms {
    /// Queries (fixed cost each).
    pub queries: f64,
    /// Mask or summary words read in streaming passes.
    pub words: f64,
    /// Mask words read for surviving summary bits.
    pub survivors: f64,
    /// The part of `survivors` expected to miss the last-level cache, counted again.
    pub cold_survivors: f64,
    /// Candidates decoded and tested.
    pub candidates: f64,
    /// Mask bits probed or written.
    pub bits: f64,
    /// Grid cells walked by rays (weighted by the words a cell reads with random ids).
    pub ray_cells: f64,
    /// Objects rays test, each once: those whose boxes reach the cells along the path to
    /// the hit, and for rays starting on a surface those of a full cell.
    pub ray_candidates: f64,
}

impl Terms {
    /// The modelled nanoseconds of these terms with `model`'s constants.
    pub fn ns(&self, model: &CostModel) -> f64 {
        self.queries * model.query
            + self.words * model.word
            + self.survivors * model.survivor
            + self.cold_survivors * model.survivor_cold
            + self.candidates * model.candidate
            + self.bits * model.bit
            + self.ray_cells * model.ray_cell
            + self.ray_candidates * model.ray_candidate
    }

    /// The terms as an array, in field order (for fitting the constants).
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.queries,
            self.words,
            self.survivors,
            self.cold_survivors,
            self.candidates,
            self.bits,
            self.ray_cells,
            self.ray_candidates,
        ]
    }

    fn add_scaled(&mut self, other: &Terms, by: f64) {
        self.queries += by * other.queries;
        self.words += by * other.words;
        self.survivors += by * other.survivors;
        self.cold_survivors += by * other.cold_survivors;
        self.candidates += by * other.candidates;
        self.bits += by * other.bits;
        self.ray_cells += by * other.ray_cells;
        self.ray_candidates += by * other.ray_candidates;
    }
}

/// The model's terms for `workload` on `summary` with `slices` and `options` (what
/// [`choose`] minimises, priced by [`COST`]).
pub fn terms<const D: usize>(
    summary: &SceneSummary<D>,
    workload: &Workload,
    slices: &[u32; D],
    options: &Options,
) -> Terms {
    let axes = axes_of(summary, &domain_of(summary), workload);
    model_terms(
        &axes,
        summary.count as f64,
        slices,
        options,
        &sanitized(workload),
    )
}

fn model_terms<const D: usize>(
    axes: &[Axis; D],
    n: f64,
    slices: &[u32; D],
    options: &Options,
    workload: &Workload,
) -> Terms {
    let words = ceil(n / 64.0).max(1.0);
    let summaries = options.summaries && words > 1.0;
    let summary_words = ceil(words / 64.0);
    let prefix = options.layout == Layout::PrefixSuffix;
    let bytes = bytes_of(n, slices, options) as f64;
    // The share of scattered reads that miss the cache: grows smoothly with the index.
    let cold = bytes / (bytes + COST.cache_bytes);
    // Objects in one word (curve order) fill about this fraction of each axis, and the
    // 4,096 objects of one summary word about this one.
    let word_share = 1.0 / root(n.max(64.0) / 64.0, D);
    let summary_share = 1.0 / root(n.max(4096.0) / 4096.0, D);
    // Coarse summaries (a growable index's, past 4 summary words a mask): the summary
    // words read are the survivors of the coarse level, not all of them.
    let coarse_words = crate::storage::coarse_words_per_mask(summary_words as usize) as f64;

    // One region query over slices covering `edge(axis)` on every axis.
    let region = |edge: &dyn Fn(&Axis) -> f64| -> Terms {
        let (mut candidates, mut survivors, mut masks) = (n, words, 0.0);
        let mut summary_survivors = summary_words;
        for (a, &m) in axes.iter().zip(slices.iter()) {
            let m = f64::from(m);
            let h = a.extent / m;
            let q = edge(a);
            let reach = a.width + q + 2.0 * h;
            candidates *= a.share_within(reach);
            survivors *= ((reach + word_share * a.filled) / a.filled).min(1.0);
            summary_survivors *= ((reach + summary_share * a.filled) / a.filled).min(1.0);
            masks += if prefix { 2.0 } else { (q / h + 1.0).min(m) };
        }
        let survivors = survivors.max(1.0).min(words);
        let summary_survivors = summary_survivors.max(1.0).min(summary_words);
        let mut t = Terms {
            queries: 1.0,
            candidates,
            ..Terms::default()
        };
        if summaries && coarse_words > 0.0 {
            // The coarse words streamed, the surviving summary words read like mask words.
            t.words = masks * coarse_words;
            t.survivors = masks * (survivors + summary_survivors);
            t.cold_survivors = cold * masks * survivors;
        } else if summaries {
            t.words = masks * summary_words;
            t.survivors = masks * survivors;
            t.cold_survivors = cold * t.survivors;
        } else {
            t.words = masks * words * (1.0 + cold);
        }
        t
    };

    let mut total = Terms::default();
    if workload.boxes > 0.0 {
        total.add_scaled(&region(&|a| a.query), f64::from(workload.boxes));
    }
    if workload.cells > 0.0 {
        total.add_scaled(&region(&|_| 0.0), f64::from(workload.cells));
    }
    if workload.pairs > 0.0 && words <= crate::query::SMALL_WORDS as f64 {
        // The bit-parallel pass of a small index (`query/pairs_small.rs`): for each pair of
        // slot words, every axis swept up and down, a few mask words read per slice (one
        // per sweep step, two of each kind with prefix/suffix masks), and each object's
        // partner word narrowed once per axis end; then the exact tests, each pair once.
        // No per-object query: pricing one (as below) made a 64-box pass look M-free and
        // bought 27-32 slices an axis where 7-16 were faster (the small bench).
        let word_pairs = words * (words + 1.0) / 2.0;
        let per_slice = if prefix { 7.0 } else { 3.0 };
        let slice_sum: f64 = slices.iter().map(|&m| f64::from(m)).sum();
        let mut pass = Terms {
            words: word_pairs * per_slice * slice_sum,
            bits: 2.0 * D as f64 * n * words,
            ..Terms::default()
        };
        pass.candidates = SMALL_PAIR_CANDIDATE * 0.5 * n * region(&|a| a.width).candidates;
        total.add_scaled(&pass, f64::from(workload.pairs));
    } else if workload.pairs > 0.0 {
        // One region query per object over its own slices (each pair found once: half),
        // plus reading its slice range back from the masks.
        let probes: f64 = slices
            .iter()
            .map(|&m| {
                if prefix {
                    2.0 * log2(f64::from(m)).max(1.0)
                } else {
                    f64::from(m)
                }
            })
            .sum();
        let mut per_object = Terms::default();
        per_object.add_scaled(&region(&|a| a.width), 0.5);
        if sweep_order(options) {
            // Sweep order: the partners of an object are one run of slots after it, those
            // whose first slice on the sweep axis lies within its own slices; every word
            // of the run ANDs the object's slice masks of every axis (no summaries).
            let run = axes
                .iter()
                .zip(slices.iter())
                .map(|(a, &m)| (a.width + a.extent / f64::from(m)) / a.filled)
                .fold(1.0f64, f64::min)
                .min(1.0);
            let run_words = n * run / 64.0 + 1.0;
            let masks: f64 = axes
                .iter()
                .zip(slices.iter())
                .map(|(a, &m)| {
                    if prefix {
                        2.0
                    } else {
                        (a.width / (a.extent / f64::from(m)) + 1.0).min(f64::from(m))
                    }
                })
                .sum();
            per_object.words = run_words * masks;
            per_object.survivors = 0.0;
            per_object.cold_survivors = 0.0;
            // With the caller's boxes (the exact test) an object's slices come from its box,
            // not from probing the masks.
        } else {
            per_object.bits += probes;
            if options.curve_ids {
                // The pass asks in slot order, which is curve order: each object's region
                // is next to the one before, so its surviving words are mostly in cache
                // (measured at 10^6 uniform boxes: 0.47 s a pass at 48-96 slices an axis,
                // a third of what cold survivors would cost).
                per_object.cold_survivors = 0.0;
            }
        }
        total.add_scaled(&per_object, f64::from(workload.pairs) * n);
    }
    let all_rays = f64::from(workload.rays) + f64::from(workload.rays_from_surfaces);
    if all_rays > 0.0 {
        // A ray crosses the domain along a line in a random direction (camera and shadow
        // rays do not follow the scene's aspect). By Cauchy's mean-chord formula its mean
        // travel along every axis is 2V/S = 1 / sum(1/extent), so it crosses
        // m·travel/extent slices of each axis: a slice of a flat axis costs a ray far more
        // cells than one of a wide axis (SPD balls on its floor: 96×96×48 slices walked 48
        // cells a ray and rendered 2.1× slower than 48×48×3's 7).
        let inverse: f64 = axes.iter().map(|a| 1.0 / a.extent).sum();
        let crossed: f64 = axes
            .iter()
            .zip(slices.iter())
            .map(|(a, &m)| f64::from(m) / a.extent)
            .sum();
        let cells = 1.0 + crossed / inverse.max(f64::MIN_POSITIVE);
        // The objects of one occupied cell (on each axis, the boxes whose centres lie
        // within a slice and a box width of an occupied slice's box): with random ids,
        // the words a cell's candidates are spread over.
        let mut per_cell_candidates = n;
        for (a, &m) in axes.iter().zip(slices.iter()) {
            let h = a.extent / f64::from(m);
            per_cell_candidates *= a.share_within(a.width + h);
        }
        // A ray hits within a free path (domain volume over objects times their mean
        // projected area, a quarter of a box's surface), or leaves the domain first.
        let volume: f64 = axes.iter().map(|a| a.extent).product();
        let projected = 0.5
            * (0..D)
                .map(|skip| {
                    axes.iter()
                        .enumerate()
                        .filter(|&(axis, _)| axis != skip)
                        .map(|(_, a)| a.width)
                        .product::<f64>()
                })
                .sum::<f64>();
        let travel = 1.0 / inverse.max(f64::MIN_POSITIVE);
        let free_path = if projected > 0.0 && n > 0.0 {
            volume / (n * projected)
        } else {
            f64::INFINITY
        };
        // Huge extents in many dimensions overflow both products (inf / inf): no hit.
        let free_path = if free_path.is_nan() {
            f64::INFINITY
        } else {
            free_path
        };
        let to_hit = 1.0 / (1.0 / travel + 1.0 / free_path);
        let walked: f64 = axes
            .iter()
            .zip(slices.iter())
            .map(|(a, &m)| f64::from(m) * to_hit / a.extent)
            .sum();
        // The objects a ray tests: each once (the walk skips those it tested in earlier
        // cells), so those whose boxes reach the cells along its path to the hit: centres
        // within the path swept by a cell grown by a box, a cell-and-box volume at the start
        // plus, per unit of path, its cross-section (a direction uniform on the sphere
        // crosses the face normal to an axis with mean |d_a| = `MEAN_ABS_COSINE[D]`), at
        // the scene's mean density. Rays start at any point of the scene, so the mean
        // density, not the density around objects, prices their cells.
        let grown: [f64; D] = core::array::from_fn(|a| {
            let (ax, m) = (&axes[a], f64::from(slices[a]).max(1.0));
            (ax.mean_width + ax.extent / m).min(ax.extent)
        });
        let start_share: f64 = axes
            .iter()
            .zip(grown.iter())
            .map(|(a, g)| g / a.extent)
            .product();
        let cosine = MEAN_ABS_COSINE.get(D).copied().unwrap_or(0.3);
        let section_share: f64 = (0..D)
            .map(|along| {
                axes.iter()
                    .zip(grown.iter())
                    .enumerate()
                    .map(|(b, (a, g))| {
                        if b == along {
                            1.0 / a.extent
                        } else {
                            g / a.extent
                        }
                    })
                    .product::<f64>()
            })
            .sum();
        let path = n * (start_share + cosine * to_hit * section_share);
        // A ray that starts on an object's surface (a shadow or secondary ray) starts in a
        // cell as full as the ones around objects are and tests that cell's objects too.
        let from_surfaces = f64::from(workload.rays_from_surfaces) / all_rays;
        let tested = (path + from_surfaces * per_cell_candidates).min(n);
        // Ray summaries find a cell's words in a few reads when ids follow the curve;
        // with random ids a cell's objects are spread over its slices' words (the auto
        // bench measured 2.7-5.8× slower rays).
        let per_cell = if options.curve_ids && !sweep_order(options) {
            1.0
        } else {
            1.0 + 0.5 * per_cell_candidates.min(words)
        };
        // The walk ends at the hit: cells up to it, not the whole chord (a dense scene's
        // rays stop after a few cells, so the chord made fine grids look dear).
        let cells = cells.min(1.0 + walked);
        let ray = Terms {
            queries: 1.0,
            ray_cells: cells * per_cell,
            ray_candidates: tested,
            ..Terms::default()
        };
        total.add_scaled(&ray, all_rays);
    }
    if workload.moves > 0.0 {
        let bits: f64 = slices
            .iter()
            .zip(axes.iter())
            .map(|(&m, a)| {
                if prefix {
                    2.0 * f64::from(m)
                } else {
                    2.0 * (a.width / (a.extent / f64::from(m)) + 1.0)
                }
            })
            .sum();
        let one = Terms {
            queries: 1.0,
            bits,
            ..Terms::default()
        };
        total.add_scaled(&one, f64::from(workload.moves));
    }
    total
}

fn cost<const D: usize>(
    axes: &[Axis; D],
    n: f64,
    slices: &[u32; D],
    options: &Options,
    workload: &Workload,
) -> f64 {
    model_terms(axes, n, slices, options, workload).ns(&COST)
}

fn axes_of<const D: usize>(
    summary: &SceneSummary<D>,
    domain: &Aabb<D>,
    workload: &Workload,
) -> [Axis; D] {
    core::array::from_fn(|axis| {
        let extent = f64::from(domain.hi[axis]) - f64::from(domain.lo[axis]);
        let extent = if extent.is_finite() && extent > 0.0 {
            extent
        } else {
            1.0
        };
        let width = f64::from(summary.median_width(axis)).min(extent);
        let scale = if workload.query_scale.is_finite() {
            f64::from(workload.query_scale.max(0.0))
        } else {
            2.0
        };
        Axis {
            extent,
            filled: (extent * summary.spread(axis)).max(f64::MIN_POSITIVE),
            width,
            mean_width: summary.mean_width(axis).min(extent),
            query: (width * scale).min(extent),
            pairs: pair_distances(summary.positions.get(axis)),
        }
    })
}

/// Bytes of an index over `n` objects with `slices` and `options` (masks, summaries and
/// coarse summaries as a growable index keeps them, live mask, id map and stored boxes).
pub fn bytes_of<const D: usize>(n: f64, slices: &[u32; D], options: &Options) -> u64 {
    let words = ceil(n / 64.0).max(1.0);
    let masks: f64 = slices
        .iter()
        .map(|&m| options.masks_per_axis(m) as f64)
        .sum();
    let summary = if options.summaries {
        let summary_words = ceil(words / 64.0);
        let coarse = crate::storage::coarse_words_per_mask(summary_words as usize) as f64;
        (summary_words + coarse) * masks
    } else {
        0.0
    };
    let id_map = if options.curve_ids { 64.0 * words } else { 0.0 };
    // Stored boxes: `2·D` floats per slot, two to a word.
    let boxes = options.box_floats(D, words as usize) as f64 / 2.0;
    let total = 8.0 * (masks * words + summary + words + id_map + boxes);
    if total >= u64::MAX as f64 {
        u64::MAX
    } else {
        total as u64
    }
}

/// Chooses slices per axis, layout, summaries and id order for `summary` and `workload`:
/// the cheapest by the cost model among [`CANDIDATE_OPTIONS`] and slice counts up to
/// 2,048 per axis, within the memory budget when there is one (the smallest index when
/// nothing fits). Deterministic, total, allocation-free.
pub fn choose<const D: usize>(summary: &SceneSummary<D>, workload: &Workload) -> Config<D> {
    choose_among(summary, workload, &CANDIDATE_OPTIONS)
}

/// [`choose`] restricted to the option combinations in `among` (say `&[Options::PLAIN]`
/// for the paper's index, whose memory the paper's formulas describe): the slices per axis
/// the cost model finds best for them. An empty `among` means [`Options::PLAIN`].
pub fn choose_among<const D: usize>(
    summary: &SceneSummary<D>,
    workload: &Workload,
    among: &[Options],
) -> Config<D> {
    let among = if among.is_empty() {
        &[Options::PLAIN][..]
    } else {
        among
    };
    let domain = domain_of(summary);
    let n = summary.count as f64;
    let axes = axes_of(summary, &domain, workload);
    // An axis whose boxes all share one coordinate gains nothing from slices.
    let flat: [bool; D] =
        core::array::from_fn(|axis| summary.bounds.is_none_or(|b| b.lo[axis] >= b.hi[axis]));
    let mut workload = sanitized(workload);
    // The default budget is for the masks; stored boxes, when they pay, come on top.
    let budget_given = workload.memory_budget.is_some();
    if workload.memory_budget.is_none() {
        workload.memory_budget = Some(default_budget(summary.count, D));
    }

    let mut best: Option<Config<D>> = None;
    let mut smallest: Option<Config<D>> = None;
    let offered = |options: &Options| {
        let pays_nothing =
            // One word: nothing to summarise, no order to keep.
            (n <= 64.0 && options.summaries)
            // Only the broad phase gains from sweep order.
            || (sweep_order(options) && workload.pairs <= 0.0)
            // A pair pass on prefix/suffix masks lost to the plain layout on every scene of
            // the auto bench (1.6-2.2×), more than this model explains: not offered.
            || (workload.pairs > 0.0 && options.layout == Layout::PrefixSuffix)
            // Large scenes: see `PREFIX_SUFFIX_MAX_OBJECTS`.
            || (n >= PREFIX_SUFFIX_MAX_OBJECTS && options.layout == Layout::PrefixSuffix);
        !pays_nothing
    };
    // When the caller's list holds nothing offered, every entry is priced as it is.
    let any_offered = among.iter().any(offered);
    for &options in among {
        if any_offered && !offered(&options) {
            continue;
        }
        let mut guess = [1.0f64; D];
        for (axis, g) in guess.iter_mut().enumerate() {
            if !flat.get(axis).copied().unwrap_or(true) {
                *g = f64::from(start_guess(&axes[axis], n, D));
            }
        }
        // First every axis together: the guess's proportions scaled by 1/16 .. 16, so a
        // symmetric scene keeps symmetric slices under the memory budget.
        let mut slices = [1u32; D];
        let mut current = f64::INFINITY;
        let mut scale = 1.0 / 16.0;
        while scale <= 16.0 {
            let trial: [u32; D] = core::array::from_fn(|axis| {
                if flat.get(axis).copied().unwrap_or(true) {
                    1
                } else {
                    (guess[axis] * scale).clamp(1.0, 2048.0) as u32
                }
            });
            if fits(n, &trial, &options, workload.memory_budget) {
                let c = cost(&axes, n, &trial, &options, &workload);
                if c < current {
                    current = c;
                    slices = trial;
                }
            }
            scale *= 1.25;
        }
        if !current.is_finite() {
            current = cost(&axes, n, &slices, &options, &workload);
        }
        // Then each axis in turn, one ladder step up or down, while that pays.
        for _round in 0..8 {
            let mut moved = false;
            for axis in 0..D {
                if flat.get(axis).copied().unwrap_or(true) {
                    continue;
                }
                let at = slices[axis];
                let up = SLICE_STEPS.iter().copied().find(|&m| m > at);
                let down = SLICE_STEPS.iter().copied().rev().find(|&m| m < at);
                for m in [up, down].into_iter().flatten() {
                    let mut trial = slices;
                    trial[axis] = m;
                    if !fits(n, &trial, &options, workload.memory_budget) {
                        continue;
                    }
                    let c = cost(&axes, n, &trial, &options, &workload);
                    if c < current * (1.0 - 1e-3) {
                        current = c;
                        slices = trial;
                        moved = true;
                    }
                }
            }
            if !moved {
                break;
            }
        }
        // Then as few slices as cost at most `SLICE_THRIFT` more than the optimum. Where
        // the model's curve is flat (small scenes, priced near their floor at hundreds of
        // slices) the last slices buy a nanosecond of box queries for several times the
        // memory, and for moves and pair passes that grow with `M`, which the workload may
        // not have named. The cheapest step first, so a symmetric scene stays symmetric;
        // never below `THRIFT_FLOOR`, where masks are small anyway and one step is a large
        // share of the slices (rays measured up to 1.15× slower for a step priced at 3%).
        // Not above `THRIFT_OBJECTS`: there fewer slices measured 6-21% slower at 262,144
        // and 10^6 boxes (more candidates, each a cache miss the model prices too low).
        if n <= THRIFT_OBJECTS {
            (slices, current) = thrift(&axes, n, slices, current, &options, &workload);
        }
        let config = Config {
            domain,
            slices,
            options,
            objects: summary.count,
            estimated_ns: current,
            estimated_bytes: bytes_of(n, &slices, &options),
        };
        let fits_budget = fits(n, &slices, &options, workload.memory_budget);
        if fits_budget && best.is_none_or(|b| config.estimated_ns < b.estimated_ns) {
            best = Some(config);
        }
        let tiny = Config {
            slices: [1; D],
            estimated_ns: cost(&axes, n, &[1; D], &options, &workload),
            estimated_bytes: bytes_of(n, &[1; D], &options),
            ..config
        };
        if smallest.is_none_or(|s| tiny.estimated_bytes < s.estimated_bytes) {
            smallest = Some(tiny);
        }
    }
    let chosen = best.or(smallest).map(|config| {
        let options = config.options.with_stored_boxes(true);
        let keep_boxes = workload.boxes > 0.0
            && n >= STORED_BOXES_OBJECTS
            && config.options.curve_ids
            && (!budget_given || fits(n, &config.slices, &options, workload.memory_budget));
        if !keep_boxes {
            return config;
        }
        Config {
            options,
            estimated_bytes: bytes_of(n, &config.slices, &options),
            ..config
        }
    });
    chosen.unwrap_or(Config {
        domain,
        slices: [1; D],
        options: Options::PLAIN,
        objects: summary.count,
        estimated_ns: 0.0,
        estimated_bytes: bytes_of(n, &[1; D], &Options::PLAIN),
    })
}

/// The fewest slices, one ladder step at a time (the cheapest step first), that cost at
/// most `SLICE_THRIFT` more than `current`, never below `THRIFT_FLOOR` on an axis: the
/// slices and their cost.
fn thrift<const D: usize>(
    axes: &[Axis; D],
    n: f64,
    mut slices: [u32; D],
    mut current: f64,
    options: &Options,
    workload: &Workload,
) -> ([u32; D], f64) {
    let limit = current * (1.0 + SLICE_THRIFT);
    for _round in 0..D * SLICE_STEPS.len() {
        let mut step: Option<([u32; D], f64)> = None;
        for axis in 0..D {
            let Some(down) = SLICE_STEPS
                .iter()
                .copied()
                .rev()
                .find(|&m| m < slices[axis])
            else {
                continue;
            };
            if down < THRIFT_FLOOR {
                continue;
            }
            let mut trial = slices;
            trial[axis] = down;
            let c = cost(axes, n, &trial, options, workload);
            if c <= limit && step.is_none_or(|(_, best)| c < best) {
                step = Some((trial, c));
            }
        }
        let Some((trial, c)) = step else {
            break;
        };
        slices = trial;
        current = c;
    }
    (slices, current)
}

/// Negative or NaN weights count as zero; nothing asked means box queries.
fn sanitized(w: &Workload) -> Workload {
    let clean = |x: f32| if x.is_finite() && x > 0.0 { x } else { 0.0 };
    let mut out = Workload {
        cells: clean(w.cells),
        boxes: clean(w.boxes),
        pairs: clean(w.pairs),
        rays: clean(w.rays),
        rays_from_surfaces: clean(w.rays_from_surfaces),
        moves: clean(w.moves),
        query_scale: if w.query_scale.is_finite() && w.query_scale >= 0.0 {
            w.query_scale
        } else {
            2.0
        },
        memory_budget: w.memory_budget,
    };
    if out.cells + out.boxes + out.pairs + out.rays + out.rays_from_surfaces + out.moves <= 0.0 {
        out.boxes = 1.0;
    }
    out
}

/// The memory budget when the workload names none: `48·D` bytes per object (about 6× plain
/// BM at `M = p^(1/3)` slices of 64 objects per word), at least 64 KiB.
pub fn default_budget(objects: u64, dims: usize) -> u64 {
    objects
        .saturating_mul(48)
        .saturating_mul(dims as u64)
        .max(64 << 10)
}

fn fits<const D: usize>(n: f64, slices: &[u32; D], options: &Options, budget: Option<u64>) -> bool {
    budget.is_none_or(|b| bytes_of(n, slices, options) <= b)
}

/// A first slice count for an axis: slices about as wide as its objects or as the mean
/// spacing of their centres along it, whichever is larger.
fn start_guess(a: &Axis, n: f64, dims: usize) -> u32 {
    let spacing = a.filled * (1.0 / root(n.max(1.0), dims));
    let target = a.width.max(spacing).max(a.extent / 2048.0);
    let m = (a.extent / target).clamp(1.0, 2048.0) as u32;
    SLICE_STEPS
        .iter()
        .copied()
        .min_by_key(|&s| s.abs_diff(m))
        .unwrap_or(1)
        .min(MAX_SLICES_PER_AXIS as u32)
}

/// `ceil(x)` for `x >= 0` (no `std` here); huge values come back as they are.
fn ceil(x: f64) -> f64 {
    if x.is_nan() || x >= 9.0e15 {
        return x;
    }
    let t = x.max(0.0) as u64 as f64;
    if t < x {
        t + 1.0
    } else {
        t
    }
}

/// `log2(x)` for `x >= 1`, to about 0.09 (exponent plus the mantissa's linear part):
/// enough for a probe count.
fn log2(x: f64) -> f64 {
    let bits = x.max(1.0).to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as f64 - 1023.0;
    let mantissa = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    exponent + mantissa - 1.0
}

/// The `d`-th root of `x >= 1` by Newton's method from a power-of-two guess.
fn root(x: f64, d: usize) -> f64 {
    let d = d.max(1) as i32;
    if x.is_nan() || x <= 1.0 {
        return 1.0;
    }
    if d == 1 || !x.is_finite() {
        return x.min(f64::MAX);
    }
    let mut y =
        f64::from_bits((((log2(x) / f64::from(d)) as i64 + 1023).clamp(1, 2046) as u64) << 52);
    for _ in 0..60 {
        let p = (1..d).fold(1.0, |p, _| p * y);
        let next = y - (y * p - x) / (f64::from(d) * p);
        if (next - y).abs() <= 1e-12 * y {
            return next;
        }
        y = next;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator for test scenes (no `std` here).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// SPD balls' shape: 800 small spheres in a clump 6 wide and 1.3 high standing on a
    /// floor polygon 24 × 24 (one flat box spanning the scene).
    fn floor_and_clump() -> [Aabb<3>; 801] {
        let mut rng = Lcg(3);
        let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); 801];
        boxes[0] = Aabb::new([0.0, 0.0, 0.0], [24.0, 24.0, 0.0]);
        for b in boxes.iter_mut().skip(1) {
            let r = 0.02 + 0.08 * rng.next();
            let c = [
                9.0 + 6.0 * rng.next(),
                9.0 + 6.0 * rng.next(),
                r + (1.3 - 2.0 * r) * rng.next(),
            ];
            *b = Aabb::new(c.map(|x| x - r), c.map(|x| x + r));
        }
        boxes
    }

    #[test]
    fn rays_floor_and_objects_do_not_slice_the_flat_axis_finely() {
        // A ray crosses the thin axis' slices in a few steps of the wide axes': the old
        // model gave SPD balls 96×96×48 slices (48 cells a ray, 2.1× slower to render
        // than 48×48×3).
        let boxes = floor_and_clump();
        let summary = SceneSummary::from_boxes(&boxes);
        let c = choose(&summary, &Workload::RAYS);
        assert!(c.slices[2] <= 8, "{c}");
        assert!(c.slices[2] * 6 <= c.slices[0].min(c.slices[1]), "{c}");
        assert!(c.slices[0] >= 16 && c.slices[1] >= 16, "{c}");
        assert!(c.grid().is_ok());
    }

    #[test]
    fn rays_from_surfaces_pay_for_finer_cells() {
        // A shadow ray starts in a cell as full as those around objects: a render (a camera
        // ray and three shadow rays a pixel) gets finer slices than rays from anywhere, and
        // its pricing of the same grid is higher.
        let boxes = floor_and_clump();
        let summary = SceneSummary::from_boxes(&boxes);
        let anywhere = choose(&summary, &Workload::RAYS);
        let render = choose(&summary, &Workload::render(3.0));
        let cells = |c: &Config<3>| c.slices.iter().map(|&m| u64::from(m)).product::<u64>();
        assert!(cells(&render) > cells(&anywhere), "{render} vs {anywhere}");
        let tested = |w: &Workload| terms(&summary, w, &anywhere.slices, &anywhere.options);
        let (a, r) = (tested(&Workload::RAYS), tested(&Workload::render(3.0)));
        assert!(r.ray_candidates > a.ray_candidates, "{r:?} vs {a:?}");
        // Four rays a pixel are priced as four rays.
        assert!((r.queries - 4.0).abs() < 1e-9 && (a.queries - 1.0).abs() < 1e-9);
        // Rays from surfaces alone are a workload too, and bad weights count as none.
        let only = Workload {
            rays: f32::NAN,
            ..Workload::render(1.0)
        };
        assert!(choose(&summary, &only).grid().is_ok());
        let negative = Workload {
            rays_from_surfaces: -5.0,
            ..Workload::RAYS
        };
        assert_eq!(choose(&summary, &negative), anywhere);
    }

    #[test]
    fn rays_layers_on_the_thin_axis_are_told_apart() {
        // SPD gears' shape: 3,000 small plates in three layers of a 4 × 4 × 1 scene. The
        // mean density over the filled extent saw no gain in slicing the thin axis (one
        // slice: 2× slower to render than 8); the pair distances of the position
        // histogram see the layers.
        let mut rng = Lcg(7);
        let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); 3000];
        for (i, b) in boxes.iter_mut().enumerate() {
            let z = [0.05, 0.45, 0.85][i % 3];
            let lo = [4.0 * rng.next(), 4.0 * rng.next(), z + 0.05 * rng.next()];
            *b = Aabb::new(lo, [lo[0] + 0.03, lo[1] + 0.03, lo[2] + 0.05]);
        }
        let summary = SceneSummary::from_boxes(&boxes);
        let c = choose(&summary, &Workload::RAYS);
        assert!(c.slices[2] >= 2, "{c}");
        assert!(
            c.slices[2] < c.slices[0] && c.slices[2] < c.slices[1],
            "{c}"
        );
        // The old model's 192×192×48 for gears: more than twice the ray's cost.
        let fine = cost_of(&summary, &[192, 192, 48], &c.options);
        assert!(fine > 2.0 * c.estimated_ns, "{c}: {fine}");
    }

    fn cost_of(summary: &SceneSummary<3>, slices: &[u32; 3], options: &Options) -> f64 {
        terms(summary, &Workload::RAYS, slices, options).ns(&COST)
    }

    #[test]
    fn rays_in_huge_twelve_dimensional_scenes_are_priced() {
        // Volume and projected area both overflow to infinity here.
        let boxes = [
            Aabb::new([-3.0e38; 12], [-1.0e38; 12]),
            Aabb::new([1.0e38; 12], [3.0e38; 12]),
            Aabb::new([-1.0e37; 12], [1.0e37; 12]),
        ];
        let summary = SceneSummary::from_boxes(&boxes);
        for w in [Workload::RAYS, Workload::BOXES, Workload::PAIRS] {
            let c = choose(&summary, &w);
            assert!(!c.estimated_ns.is_nan(), "{c}");
            assert!(c.grid().is_ok(), "{c}");
        }
    }

    #[test]
    fn rays_uniform_cube_unchanged_in_shape() {
        // Uniform centres: every axis gets the same slices, and the pair distances give
        // the uniform share.
        let mut rng = Lcg(11);
        let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); 2000];
        for b in boxes.iter_mut() {
            let lo = [rng.next(), rng.next(), rng.next()];
            *b = Aabb::new(lo, lo.map(|x| x + 0.01));
        }
        let summary = SceneSummary::from_boxes(&boxes);
        let c = choose(&summary, &Workload::RAYS);
        let (lo, hi) = (
            *c.slices.iter().min().unwrap_or(&0),
            *c.slices.iter().max().unwrap_or(&0),
        );
        assert!(lo >= 4 && hi <= lo + lo / 2, "{c}");
        let a = axes_of(&summary, &domain_of(&summary), &Workload::RAYS);
        let share = a[0].share_within(0.25 * a[0].extent);
        assert!((share - 0.25).abs() < 0.05, "{share}");
    }

    #[test]
    fn rays_test_each_object_along_the_path_once() {
        // 4,096 uniform boxes of side 0.02 in the unit cube (the auto bench's uniform
        // scene measured 74 exact tests per ray at M = 4 and 2.0 at M = 64): the
        // objects a ray tests fall towards the one it hits as the cells shrink, instead
        // of staying at a full cell's worth.
        let mut rng = Lcg(5);
        let mut boxes = [Aabb::new([0.0; 3], [0.0; 3]); 4096];
        for b in boxes.iter_mut() {
            let lo = [rng.next(), rng.next(), rng.next()].map(|x| 0.98 * x);
            *b = Aabb::new(lo, lo.map(|x| x + 0.02));
        }
        let summary = SceneSummary::from_boxes(&boxes);
        let plain = Options::PLAIN.with_summaries(true).with_curve_ids(true);
        let tested = |m: u32| terms(&summary, &Workload::RAYS, &[m; 3], &plain).ray_candidates;
        let (coarse, fine) = (tested(4), tested(64));
        assert!((30.0..200.0).contains(&coarse), "{coarse}");
        assert!((0.5..5.0).contains(&fine), "{fine}");
    }

    #[test]
    fn every_width_bucket_has_a_finite_width() {
        // Bucket 510's middle is a signalling NaN, which `f32::min(NaN, MAX)` kept as NaN
        // on aarch64 (and made every mean width, and so the ray model, NaN there).
        for b in 0..WIDTH_BUCKETS {
            let w = bucket_width(b);
            assert!(w.is_finite() && w >= 0.0, "bucket {b}: {w}");
        }
        assert_eq!(bucket_width(WIDTH_BUCKETS - 2), f32::MAX);
    }
}
