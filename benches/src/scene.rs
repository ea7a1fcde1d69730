//! The scenes: boxes, the grid BM, SS and RM use on them, and the fixed-seed inputs of
//! every question (query batches, the ids Q1 asks about, the objects that move).
//!
//! Synthetic scenes come from fixed seeds, so they are the same on every machine; the real
//! ones are read from the third-party data folder ([`data_dir`]) and skipped, with a
//! message, when it is absent.

use std::path::{Path, PathBuf};

use slicemask::{Aabb, Grid};
use slicemask_std::synthetic::{clustered_boxes, uniform_boxes, unit_domain, SplitMix64};

/// Query batch sizes, per size class.
pub const QUERIES_PER_BATCH: usize = 256;
/// Object ids asked about in one Q1 batch (at most; all objects when fewer).
pub const Q1_IDS: usize = 1024;

/// The three box-query size classes, as an edge length in cells of the scene's grid on
/// every axis: small = half a cell, medium = 2 cells, large = 8 cells. With `M ≈ p^(1/k)`
/// and constant objects per cell, a class hits about the same number of objects at every
/// `p` of the uniform family.
pub const QUERY_CELLS: [(&str, f32); 3] = [("small", 0.5), ("medium", 2.0), ("large", 8.0)];

/// The two move classes: the share of objects moved per step.
pub const MOVE_SHARES: [(&str, f64); 2] = [("1pct", 0.01), ("10pct", 0.10)];

/// One scene and the fixed inputs of every question asked about it.
#[derive(Clone, Debug)]
pub struct Scene<const D: usize> {
    /// Short unique name, e.g. `uniform-p10000` or `dragon-res4`.
    pub name: String,
    /// What the scene is: `uniform`, `clustered`, `sunflower`, `mesh` or `spd`.
    pub family: &'static str,
    /// Where it came from, for the report.
    pub source: String,
    /// The objects' boxes; object `i` is `boxes[i]`.
    pub boxes: Vec<Aabb<D>>,
    /// The grid of BM, SS and RM: the domain cut into `m` slices per axis.
    pub grid: Grid<D>,
    /// Slices per axis.
    pub m: usize,
    /// One batch of box queries per size class of [`QUERY_CELLS`].
    pub queries: [Vec<Aabb<D>>; 3],
    /// The ids of one Q1 batch.
    pub q1_ids: Vec<u32>,
    /// One move set per share of [`MOVE_SHARES`].
    pub moves: [MoveSet<D>; 2],
}

/// The objects that move in one step, and where to.
#[derive(Clone, Debug)]
pub struct MoveSet<const D: usize> {
    /// The ids that move, in increasing order.
    pub ids: Vec<u32>,
    /// The scene's boxes with those objects moved: a step moves every id from
    /// `scene.boxes` to `moved` (or back).
    pub moved: Vec<Aabb<D>>,
}

/// Slices per axis for `p` objects in `k` dimensions: `round(p^(1/k))`, so the average
/// number of objects per cell stays about constant as `p` (and `M`) grows.
pub fn slices_for(p: usize, k: usize) -> usize {
    ((p as f64).powf(1.0 / k as f64).round() as usize).clamp(2, 256)
}

impl<const D: usize> Scene<D> {
    /// A scene over `domain` with `M = slices_for(p, D)`; derives the query batches, Q1
    /// ids and move sets from `seed`.
    pub fn new(
        name: impl Into<String>,
        family: &'static str,
        source: impl Into<String>,
        boxes: Vec<Aabb<D>>,
        domain: Aabb<D>,
        seed: u64,
    ) -> Self {
        let m = slices_for(boxes.len(), D);
        Self::with_slices(name, family, source, boxes, domain, m, seed)
    }

    /// Like [`Scene::new`] with `m` slices per axis.
    pub fn with_slices(
        name: impl Into<String>,
        family: &'static str,
        source: impl Into<String>,
        boxes: Vec<Aabb<D>>,
        domain: Aabb<D>,
        m: usize,
        seed: u64,
    ) -> Self {
        assert!(!boxes.is_empty(), "a scene needs objects");
        let grid = Grid::uniform(domain, m).expect("scene domain and slices are valid");
        let mut rng = SplitMix64::new(seed ^ 0x05EE_D0F5_CE7E);
        let cell: [f32; D] = core::array::from_fn(|a| (domain.hi[a] - domain.lo[a]) / m as f32);
        let queries = QUERY_CELLS.map(|(_, cells)| {
            (0..QUERIES_PER_BATCH)
                .map(|_| {
                    let c = boxes[rng.below(boxes.len() as u64) as usize].center();
                    // Kept inside the domain, so every index answers the same query.
                    let clamp = |a: usize, x: f32| x.clamp(domain.lo[a], domain.hi[a]);
                    let lo = core::array::from_fn(|a| clamp(a, c[a] - 0.5 * cells * cell[a]));
                    let hi = core::array::from_fn(|a| clamp(a, c[a] + 0.5 * cells * cell[a]));
                    Aabb::new(lo, hi)
                })
                .collect()
        });
        let p = boxes.len();
        let step = p.div_ceil(Q1_IDS).max(1);
        let q1_ids = (0..p).step_by(step).map(|i| i as u32).collect();
        let moves = MOVE_SHARES.map(|(_, share)| {
            let count = ((p as f64 * share).round() as usize).clamp(1, p);
            let mut ids = choose(&mut rng, p, count);
            ids.sort_unstable();
            let mut moved = boxes.clone();
            for &id in &ids {
                moved[id as usize] = nudge(&mut rng, &boxes[id as usize], &domain, &cell);
            }
            MoveSet { ids, moved }
        });
        Self {
            name: name.into(),
            family,
            source: source.into(),
            boxes,
            grid,
            m,
            queries,
            q1_ids,
            moves,
        }
    }

    /// Number of objects, `p`.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// Whether the scene is empty (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The same boxes on a grid of `m` slices per axis (for the memory-vs-M sweep).
    pub fn regridded(&self, m: usize) -> Grid<D> {
        Grid::uniform(*self.grid.domain(), m).expect("valid")
    }
}

/// `count` distinct ids below `p`, by a partial Fisher–Yates shuffle.
fn choose(rng: &mut SplitMix64, p: usize, count: usize) -> Vec<u32> {
    let mut all: Vec<u32> = (0..p as u32).collect();
    for i in 0..count {
        let j = i + rng.below((p - i) as u64) as usize;
        all.swap(i, j);
    }
    all.truncate(count);
    all
}

/// `b` shifted by up to half a cell on each axis, kept touching the domain.
fn nudge<const D: usize>(
    rng: &mut SplitMix64,
    b: &Aabb<D>,
    domain: &Aabb<D>,
    cell: &[f32; D],
) -> Aabb<D> {
    let mut out = *b;
    for (a, &edge) in cell.iter().enumerate() {
        let d = (rng.next_f32() - 0.5) * edge;
        let (lo, hi) = (b.lo[a] + d, b.hi[a] + d);
        if hi >= domain.lo[a] && lo <= domain.hi[a] {
            out.lo[a] = lo;
            out.hi[a] = hi;
        }
    }
    out
}

/// The third-party data folder: `$SLICEMASK_DATA`, else `../shared/data` beside the
/// workspace root. `None` when it does not exist.
pub fn data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("SLICEMASK_DATA") {
        Some(d) => PathBuf::from(d),
        None => workspace_root().join("..").join("shared").join("data"),
    };
    dir.is_dir().then_some(dir)
}

/// The workspace root (the folder holding `benches/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("benches/ has a parent")
        .to_path_buf()
}

/// Uniform small boxes in the unit cube: `p` objects, mean edge half a cell of the
/// `M = round(p^(1/3))` grid, seed `p`.
pub fn uniform(p: usize) -> Scene<3> {
    let m = slices_for(p, 3);
    let boxes = uniform_boxes::<3>(p, 0.5 / m as f32, p as u64);
    Scene::new(
        format!("uniform-p{p}"),
        "uniform",
        format!("uniform_boxes(p={p}, size=0.5/M, seed={p})"),
        boxes,
        unit_domain(),
        p as u64,
    )
}

/// Clustered small boxes: `p` objects in 20 clumps.
pub fn clustered(p: usize) -> Scene<3> {
    let m = slices_for(p, 3);
    let boxes = clustered_boxes::<3>(p, 20, 0.5 / m as f32, 7 + p as u64);
    Scene::new(
        format!("clustered-p{p}"),
        "clustered",
        format!("clustered_boxes(p={p}, clusters=20, size=0.5/M)"),
        boxes,
        unit_domain(),
        7 + p as u64,
    )
}

/// broccoli's benchmark scene: `n` squares of half-edge 2 centred on the points of
/// `dists::fib_iter([0, 0], 1.5)` (a sunflower spiral).
pub fn sunflower(n: usize) -> Scene<2> {
    const RADIUS: f32 = 2.0;
    const GROW: f64 = 1.5;
    let boxes: Vec<Aabb<2>> = dists::fib_iter([0.0, 0.0], GROW)
        .take(n)
        .map(|[x, y]| {
            let (x, y) = (x as f32, y as f32);
            Aabb::new([x - RADIUS, y - RADIUS], [x + RADIUS, y + RADIUS])
        })
        .collect();
    let domain = bounds(&boxes);
    Scene::new(
        format!("sunflower-n{n}"),
        "sunflower",
        format!("dists::fib_iter([0,0], {GROW}), squares of half-edge {RADIUS}"),
        boxes,
        domain,
        11 + n as u64,
    )
}

/// The smallest box holding every box.
pub fn bounds<const D: usize>(boxes: &[Aabb<D>]) -> Aabb<D> {
    boxes[1..].iter().fold(boxes[0], |acc, b| acc.union(b))
}

/// The real scenes, each a file below the data folder and a short name.
pub const REAL_SCENES: [(&str, &str, &str); 8] = [
    ("bunny", "mesh", "meshes/bunny-3674.obj"),
    ("dragon-res4", "mesh", "meshes/dragon_vrip_res4.ply.gz"),
    ("dragon-res3", "mesh", "meshes/dragon_vrip_res3.ply.gz"),
    ("dragon-res2", "mesh", "meshes/dragon_vrip_res2.ply.gz"),
    ("balls_s3", "spd", "spd/balls_s3.nff"),
    ("tetra_s6", "spd", "spd/tetra_s6.nff"),
    ("rings_s3", "spd", "spd/rings_s3.nff"),
    ("gears_default", "spd", "spd/gears_default.nff"),
];

/// Reads one real scene: the AABBs of its primitives, on a grid over their bounds.
/// `Err` says why it could not be read.
pub fn real(dir: &Path, name: &str, family: &'static str, file: &str) -> Result<Scene<3>, String> {
    let path = dir.join(file);
    let scene =
        slicemask_std::scene::read_path(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let boxes = scene.aabbs();
    if boxes.is_empty() {
        return Err(format!("{}: no primitives", path.display()));
    }
    let mut domain = bounds(&boxes);
    // A flat scene still needs a non-empty domain on every axis.
    for a in 0..3 {
        if domain.hi[a] <= domain.lo[a] {
            domain.hi[a] = domain.lo[a] + 1.0;
        }
    }
    Ok(Scene::new(
        name,
        family,
        format!("{file} ({} primitives)", boxes.len()),
        boxes,
        domain,
        name.bytes()
            .fold(17u64, |h, b| h.wrapping_mul(31) + u64::from(b)),
    ))
}

/// Which scenes to run: `quick` (the `--test` mode CI runs) keeps small ones only.
/// `SLICEMASK_SCENES=a,b` keeps the scenes whose name contains one of the words.
#[derive(Clone, Debug)]
pub struct SceneFilter {
    /// Quick mode: a reduced list of small scenes.
    pub quick: bool,
    words: Vec<String>,
}

impl SceneFilter {
    /// From the environment.
    pub fn from_env(quick: bool) -> Self {
        let words = std::env::var("SLICEMASK_SCENES")
            .map(|s| {
                s.split(',')
                    .map(|w| w.trim().to_string())
                    .filter(|w| !w.is_empty())
                    .collect()
            })
            .unwrap_or_default();
        Self { quick, words }
    }

    /// Whether to run the scene called `name`.
    pub fn keeps(&self, name: &str) -> bool {
        self.words.is_empty() || self.words.iter().any(|w| name.contains(w.as_str()))
    }
}

/// The 3D scenes to run, in order (synthetic first, then the real ones that are there).
pub fn scenes_3d(filter: &SceneFilter) -> Vec<Scene<3>> {
    let sizes: &[usize] = if filter.quick {
        &[100, 1000]
    } else {
        &[100, 1000, 4096, 10_000, 100_000]
    };
    let mut out = Vec::new();
    for &p in sizes {
        if filter.keeps(&format!("uniform-p{p}")) {
            out.push(uniform(p));
        }
    }
    let clustered_p = if filter.quick { 1000 } else { 10_000 };
    if filter.keeps(&format!("clustered-p{clustered_p}")) {
        out.push(clustered(clustered_p));
    }
    let Some(dir) = data_dir() else {
        println!(
            "slicemask-benches: no data folder (set SLICEMASK_DATA or put shared/data beside \
             the workspace): skipping the real scenes (meshes, SPD)"
        );
        return out;
    };
    for (name, family, file) in REAL_SCENES {
        if filter.quick && !matches!(name, "bunny" | "balls_s3") {
            continue;
        }
        if !filter.keeps(name) {
            continue;
        }
        match real(&dir, name, family, file) {
            Ok(scene) => out.push(scene),
            Err(e) => println!("slicemask-benches: skipping scene {name}: {e}"),
        }
    }
    out
}

/// The 2D scenes to run.
pub fn scenes_2d(filter: &SceneFilter) -> Vec<Scene<2>> {
    let n = if filter.quick { 1000 } else { 10_000 };
    if filter.keeps(&format!("sunflower-n{n}")) {
        vec![sunflower(n)]
    } else {
        Vec::new()
    }
}
