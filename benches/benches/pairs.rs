//! Group `pairs`: the broad phase against parry3d's `Bvh` and broccoli, side by side in one
//! run, every answer checked equal before anything is timed. Ours is `ColumnPairs` (the
//! core's column sweep); the mask index's own pairs (`pairs().exact(..)`, tiled sweep) run
//! beside it as the previous path.
//!
//! - 3D uniform (about two overlaps per box), 10^4 and 10^5: pairs on a prebuilt structure,
//!   and build + pairs, against parry3d's `Bvh` (binned build, self traversal);
//! - 2D 10^4 uniform and broccoli's sunflower (`dists::fib_iter`) against broccoli's
//!   `find_colliding_pairs`;
//! - the per-frame loop, 10^4 boxes, 10% moved per frame: move + pair events
//!   (`GridBroadPhase`; the mask index's `BroadPhase` beside it) against parry's refit +
//!   traversal;
//! - the real scenes (dragon res4 and res2, gears, tetra) against parry;
//! - time per (pair + object) from 10^3 to 10^6 boxes, as a plot.
//!
//! Full run: writes `benches/results/pairs.md` and `benches/plots/pairs_time_per_item.svg`.
//! `--test` (CI): every function once on small scenes, answers checked, nothing written.

use std::cell::Cell;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::rc::Rc;
use std::time::{Duration, Instant};

use criterion::Criterion;
use plotters::prelude::*;
use slicemask::{Aabb, Grid, IdOrder, ObjectId, Options};
use slicemask_benches::contender::PairSink;
use slicemask_benches::harness::{self, RunMode};
use slicemask_benches::peers;
use slicemask_benches::record;
use slicemask_benches::scene::{self, Scene};
use slicemask_std::broad_phase::{tiled_order, BroadPhase, ColumnPairs, GridBroadPhase};
use slicemask_std::synthetic::{uniform_boxes, unit_domain, SplitMix64};
use slicemask_std::GrowableMasks;

/// Mean time per iteration of every criterion function, recorded through `iter_custom`.
#[derive(Clone, Default)]
struct Timer(Rc<Cell<(Duration, u64)>>);

impl Timer {
    fn add(&self, d: Duration, iters: u64) {
        let (t, n) = self.0.get();
        self.0.set((t + d, n + iters));
    }
    fn seconds(&self) -> f64 {
        let (t, n) = self.0.get();
        t.as_secs_f64() / n.max(1) as f64
    }
}

/// Runs `pairs` into a counting sink and keeps the count from the optimiser: the body of
/// every timed pair loop.
#[inline(always)]
fn count_pairs(pairs: impl FnOnce(&mut PairSink)) {
    let mut s = PairSink::counting();
    pairs(&mut s);
    black_box(s.count);
}

/// Runs `f` as criterion function `name` of group `pairs` and returns its mean seconds.
fn measure(c: &mut Criterion, name: &str, mut f: impl FnMut()) -> f64 {
    let timer = Timer::default();
    let t = timer.clone();
    c.benchmark_group("pairs").bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                f();
            }
            let d = start.elapsed();
            t.add(d, iters);
            d
        })
    });
    timer.seconds()
}

/// One line of the results table.
struct Row {
    scenario: String,
    p: usize,
    pairs: usize,
    ours_name: String,
    ours: f64,
    peer_name: String,
    peer: f64,
    /// The ratio the issue asks for (peer time / ours), if this row has a target.
    target: Option<f64>,
}

/// The smallest box holding every box, nudged open on a flat axis.
fn domain_of<const D: usize>(boxes: &[Aabb<D>]) -> Aabb<D> {
    let mut d = scene::bounds(boxes);
    for a in 0..D {
        if d.hi[a] <= d.lo[a] {
            d.hi[a] = d.lo[a] + 1.0;
        }
    }
    d
}

/// The grid the broad phase uses: on every axis about one slice per mean box width (so a
/// box covers one or two slices), at most `cap` slices.
fn pair_grid<const D: usize>(boxes: &[Aabb<D>], cap: usize) -> Grid<D> {
    let domain = domain_of(boxes);
    let slices = core::array::from_fn(|a| {
        let extent = f64::from(domain.hi[a] - domain.lo[a]);
        let mean = boxes
            .iter()
            .map(|b| f64::from(b.hi[a] - b.lo[a]))
            .sum::<f64>()
            / boxes.len().max(1) as f64;
        ((extent / mean.max(extent * 1e-6)).round() as usize).clamp(1, cap)
    });
    Grid::new(domain, slices).expect("valid domain and slices")
}

/// The options the broad phase runs with: tiled ids.
const TILED: Options = Options::PLAIN.with_id_order(IdOrder::Tiled);

fn bm_build<const D: usize>(grid: Grid<D>, boxes: &[Aabb<D>]) -> GrowableMasks<D> {
    let mut ix = GrowableMasks::with_options(grid, boxes.len(), TILED).expect("index");
    ix.build(boxes).expect("boxes fit");
    // Tiles too coarse (a few very wide boxes) fall back to the global sweep order.
    assert!(ix.is_tiled() || ix.sweep_axis().is_some(), "a fast path");
    ix
}

/// The name of the path an index takes: the tiled sweep, or its fallback.
fn path_name<const D: usize>(ix: &GrowableMasks<D>, tiled: &str) -> String {
    if ix.is_tiled() {
        tiled.into()
    } else {
        "slicemask global sweep (tiles too coarse)".into()
    }
}

fn bm_pairs<const D: usize>(ix: &GrowableMasks<D>, boxes: &[Aabb<D>], sink: &mut PairSink) {
    let _ = ix.pairs().exact(boxes).for_each(|a, b| {
        sink.hit(a, b);
        ControlFlow::<()>::Continue(())
    });
}

/// The caller's side of the tiled sweep with plain ids: the boxes in tiled order
/// ([`tiled_order`]), the permutation back to the caller's ids, and a plain index over the
/// sorted boxes (so slots, ids and box order agree and every box read is sequential).
struct Presorted<const D: usize> {
    index: GrowableMasks<D>,
    boxes: Vec<Aabb<D>>,
    ids: Vec<u32>,
}

impl<const D: usize> Presorted<D> {
    fn new(grid: Grid<D>, boxes: &[Aabb<D>]) -> Self {
        let ids = tiled_order(grid, boxes).expect("tiled order");
        let sorted: Vec<Aabb<D>> = ids.iter().map(|&i| boxes[i as usize]).collect();
        let mut index =
            GrowableMasks::with_options(grid, boxes.len(), Options::PLAIN).expect("index");
        index.build(&sorted).expect("boxes fit");
        assert!(
            index.is_tiled() || index.sweep_axis().is_some(),
            "boxes in tiled (or, for coarse tiles, sweep) order give a fast path"
        );
        Self {
            index,
            boxes: sorted,
            ids,
        }
    }

    fn pairs(&self, sink: &mut PairSink) {
        let _ = self
            .index
            .pairs()
            .exact(self.boxes.as_slice())
            .for_each(|a, b| {
                sink.hit(self.ids[a as usize], self.ids[b as usize]);
                ControlFlow::<()>::Continue(())
            });
    }
}

/// `p` uniform boxes in the unit cube (or square) with about two overlaps per box.
fn two_overlaps<const D: usize>(p: usize, seed: u64) -> Vec<Aabb<D>> {
    // Edges `size·[0.5, 1.5)`: overlap probability per pair about (2·size)^D, so
    // p·(2·size)^D = 2 overlaps per box.
    let size = 0.5 * (2.0 / p as f64).powf(1.0 / D as f64);
    uniform_boxes::<D>(p, size as f32, seed)
}

/// A scene (for the peers' contender API) over `boxes`.
fn scene_of<const D: usize>(name: &str, boxes: Vec<Aabb<D>>) -> Scene<D> {
    let domain = domain_of(&boxes);
    Scene::new(name, "uniform", name, boxes, domain, 17)
}

fn sorted(sink: &PairSink) -> Vec<(u32, u32)> {
    sink.sorted()
}

/// 3D: pairs (prebuilt), build + pairs, and the parallel form, against parry.
fn column_pairs<const D: usize>(cp: &ColumnPairs<D>, sink: &mut PairSink) {
    let _ = cp.for_each_pair(|a, b| {
        sink.hit(a, b);
        ControlFlow::<()>::Continue(())
    });
}

fn compare_3d(c: &mut Criterion, label: &str, boxes: &[Aabb<3>], rows: &mut Vec<Row>, build: bool) {
    let p = boxes.len();
    let sc = scene_of(label, boxes.to_vec());
    let grid = pair_grid(boxes, 256);
    let ix = bm_build(grid, boxes);
    let cp = ColumnPairs::new(boxes).expect("finite boxes");
    let mut parry = peers::parry_bvh();
    drop(parry.build(&sc));
    let (mut ours_sink, mut peer_sink) = (PairSink::collecting(), PairSink::collecting());
    column_pairs(&cp, &mut ours_sink);
    parry.pairs(boxes, &mut peer_sink);
    let truth = sorted(&peer_sink);
    assert_eq!(
        sorted(&ours_sink),
        truth,
        "{label}: slicemask and parry disagree"
    );
    let mut masks = PairSink::collecting();
    bm_pairs(&ix, boxes, &mut masks);
    assert_eq!(sorted(&masks), truth, "{label}: mask index pairs disagree");
    let n = truth.len();
    let target = if label.starts_with("uniform") {
        2.0
    } else {
        1.0
    };
    let ours = measure(c, &format!("slicemask-columns/{label}"), || {
        count_pairs(|s| column_pairs(&cp, s))
    });
    let peer = measure(c, &format!("parry/{label}"), || {
        count_pairs(|s| parry.pairs(boxes, s))
    });
    // Checked (and its rayon workers woken) only now: workers still spinning after it
    // shared the two cores with the single-thread timings above (the first scene's
    // ColumnPairs time varied 360-660 µs between runs while parry's did not).
    let mut par = cp.par_pairs();
    par.sort_unstable();
    assert_eq!(par, truth, "{label}: parallel pairs disagree");
    let parallel = measure(c, &format!("slicemask-columns-parallel/{label}"), || {
        black_box(cp.par_pairs().len());
    });
    let tiled = measure(c, &format!("slicemask-masks-tiled/{label}"), || {
        count_pairs(|s| bm_pairs(&ix, boxes, s))
    });
    let row = |scenario: String, ours_name: &str, ours: f64, peer_name: &str, target| Row {
        scenario,
        p,
        pairs: n,
        ours_name: ours_name.into(),
        ours,
        peer_name: peer_name.into(),
        peer,
        target,
    };
    rows.push(row(
        format!("{label}: pairs, structure prebuilt"),
        "slicemask ColumnPairs",
        ours,
        "parry3d Bvh",
        Some(target),
    ));
    rows.push(row(
        format!(
            "{label}: pairs, parallel ({} threads), collected",
            rayon_threads()
        ),
        "slicemask ColumnPairs::par_pairs",
        parallel,
        "parry3d Bvh (1 thread)",
        None,
    ));
    rows.push(row(
        format!("{label}: pairs, mask index (previous path)"),
        &path_name(&ix, "slicemask mask index, tiled sweep, IdOrder::Tiled"),
        tiled,
        "parry3d Bvh",
        None,
    ));
    if !build {
        return;
    }
    let ours = measure(c, &format!("slicemask-columns-build/{label}"), || {
        let cp = ColumnPairs::new(boxes).expect("finite boxes");
        count_pairs(|s| column_pairs(&cp, s));
    });
    let peer = measure(c, &format!("parry-build/{label}"), || {
        let mut fresh = peers::parry_bvh();
        drop(fresh.build(&sc));
        let mut s = PairSink::counting();
        fresh.pairs(boxes, &mut s);
        black_box(s.count);
    });
    rows.push(Row {
        scenario: format!("{label}: build + pairs"),
        p,
        pairs: n,
        ours_name: "slicemask ColumnPairs::new + pairs".into(),
        ours,
        peer_name: "parry3d Bvh".into(),
        peer,
        target: Some(2.0),
    });
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// 2D: pairs against broccoli (its tree prebuilt, as its crate keeps one).
fn compare_2d(c: &mut Criterion, label: &str, sc: &Scene<2>, rows: &mut Vec<Row>) {
    let boxes = &sc.boxes;
    let grid = pair_grid(boxes, 1024);
    let ix = bm_build(grid, boxes);
    let mut broc = peers::broccoli();
    drop(broc.build(sc));
    let (mut ours_sink, mut peer_sink) = (PairSink::collecting(), PairSink::collecting());
    bm_pairs(&ix, boxes, &mut ours_sink);
    broc.pairs(boxes, &mut peer_sink);
    let truth = sorted(&peer_sink);
    assert_eq!(
        sorted(&ours_sink),
        truth,
        "{label}: slicemask and broccoli disagree"
    );
    let cp = ColumnPairs::new(boxes).expect("finite boxes");
    let mut col = PairSink::collecting();
    column_pairs(&cp, &mut col);
    assert_eq!(sorted(&col), truth, "{label}: column pairs disagree");
    let columns = measure(c, &format!("slicemask-columns/{label}"), || {
        count_pairs(|s| column_pairs(&cp, s))
    });
    let ours = measure(c, &format!("slicemask-masks-tiled/{label}"), || {
        count_pairs(|s| bm_pairs(&ix, boxes, s))
    });
    let peer = measure(c, &format!("broccoli/{label}"), || {
        count_pairs(|s| broc.pairs(boxes, s))
    });
    for (scenario, ours_name, ours, target) in [
        (
            "structure prebuilt",
            "slicemask ColumnPairs",
            columns,
            Some(2.0),
        ),
        (
            "mask index (previous path)",
            "slicemask mask index, tiled sweep, IdOrder::Tiled",
            ours,
            None,
        ),
    ] {
        rows.push(Row {
            scenario: format!("{label}: pairs, {scenario}"),
            p: boxes.len(),
            pairs: truth.len(),
            ours_name: ours_name.into(),
            ours,
            peer_name: "broccoli find_colliding_pairs".into(),
            peer,
            target,
        });
    }
}

/// The per-frame loop: 10% of the objects move by up to half a box width, then the pair
/// events (slicemask) or the refit and the whole pair set again (parry). One timed
/// iteration is two frames: there and back.
fn compare_frames(c: &mut Criterion, p: usize, rows: &mut Vec<Row>) {
    let boxes = two_overlaps::<3>(p, 99);
    let label = format!("frame-uniform-p{p}");
    let sc = scene_of(&label, boxes.clone());
    let mut rng = SplitMix64::new(5);
    let count = p / 10;
    let mut ids: Vec<u32> = Vec::new();
    let mut taken = vec![false; p];
    while ids.len() < count {
        let id = rng.below(p as u64) as usize;
        if !std::mem::replace(&mut taken[id], true) {
            ids.push(id as u32);
        }
    }
    ids.sort_unstable();
    let mut moved = boxes.clone();
    for &id in &ids {
        let b = &mut moved[id as usize];
        for a in 0..3 {
            let d = (rng.next_f32() - 0.5) * (b.hi[a] - b.lo[a]);
            b.lo[a] = (b.lo[a] + d).clamp(0.0, 1.0);
            b.hi[a] = (b.hi[a] + d).max(b.lo[a]);
        }
    }
    let there: Vec<(ObjectId, Aabb<3>)> = ids.iter().map(|&i| (i, moved[i as usize])).collect();
    let back: Vec<(ObjectId, Aabb<3>)> = ids.iter().map(|&i| (i, boxes[i as usize])).collect();
    let options = Options::PLAIN
        .with_summaries(true)
        .with_id_order(IdOrder::Tiled);
    // The unit domain: moved boxes stay in it (partly outside is clamped).
    let slices = pair_grid(&boxes, 256).slices().map(|m| m as usize);
    let grid = Grid::new(unit_domain(), slices).expect("grid");
    let mut world = BroadPhase::new(grid, options, &boxes).expect("broad phase");
    let mut parry = peers::parry_bvh();
    drop(parry.build(&sc));
    // Check: one frame there, the pair sets agree and the events are their difference.
    let before: std::collections::BTreeSet<_> = world.pairs().into_iter().collect();
    let events = world.step(&there).expect("moves");
    parry.move_objects(&ids, &boxes, &moved);
    let mut sink = PairSink::collecting();
    parry.pairs(&moved, &mut sink);
    let after: std::collections::BTreeSet<_> = sink.sorted().into_iter().collect();
    assert_eq!(
        world
            .pairs()
            .into_iter()
            .collect::<std::collections::BTreeSet<_>>(),
        after
    );
    let started: std::collections::BTreeSet<_> = events.started.iter().copied().collect();
    assert_eq!(started, after.difference(&before).copied().collect());
    let stopped: std::collections::BTreeSet<_> = events.stopped.iter().copied().collect();
    assert_eq!(stopped, before.difference(&after).copied().collect());
    world.step(&back).expect("moves");
    parry.move_objects(&ids, &moved, &boxes);
    // The grid broad phase: the same frame, the same events.
    let mut cells = GridBroadPhase::new(&boxes).expect("finite boxes");
    let grid_events = cells.step(&there).expect("moves");
    let sorted =
        |v: &[(ObjectId, ObjectId)]| v.iter().copied().collect::<std::collections::BTreeSet<_>>();
    assert_eq!(sorted(&cells.pairs()), after);
    assert_eq!(sorted(&grid_events.started), started);
    assert_eq!(sorted(&grid_events.stopped), stopped);
    cells.step(&back).expect("moves");
    let ours = measure(c, &format!("slicemask-grid-frame/{label}"), || {
        black_box(cells.step(&there).expect("moves").started.len());
        black_box(cells.step(&back).expect("moves").started.len());
    }) / 2.0;
    let masks = measure(c, &format!("slicemask-frame/{label}"), || {
        black_box(world.step(&there).expect("moves").started.len());
        black_box(world.step(&back).expect("moves").started.len());
    }) / 2.0;
    let peer = measure(c, &format!("parry-frame/{label}"), || {
        parry.move_objects(&ids, &boxes, &moved);
        let mut s = PairSink::counting();
        parry.pairs(&moved, &mut s);
        parry.move_objects(&ids, &moved, &boxes);
        let mut s2 = PairSink::counting();
        parry.pairs(&boxes, &mut s2);
        black_box(s.count + s2.count);
    }) / 2.0;
    let scenario =
        format!("per frame, {count} of {p} moved: move + pair events vs refit + traversal");
    rows.push(Row {
        scenario: scenario.clone(),
        p,
        pairs: after.len(),
        ours_name: "slicemask GridBroadPhase::step".into(),
        ours,
        peer_name: "parry3d refit + traversal".into(),
        peer,
        target: Some(3.0),
    });
    rows.push(Row {
        scenario: format!("{scenario}, mask index (previous path)"),
        p,
        pairs: after.len(),
        ours_name: "slicemask BroadPhase::step (mask index)".into(),
        ours: masks,
        peer_name: "parry3d refit + traversal".into(),
        peer,
        target: None,
    });
}

/// Time per (pair + object) for `ColumnPairs`, the mask index's tiled sweep (the previous
/// path, boxes in tiled order) and parry, from 10^3 to 10^6 boxes.
fn scaling(c: &mut Criterion, sizes: &[usize]) -> Vec<(usize, f64, f64, f64)> {
    let mut out = Vec::new();
    for &p in sizes {
        let boxes = two_overlaps::<3>(p, 7 + p as u64);
        let label = format!("scaling-uniform-p{p}");
        let sc = scene_of(&label, boxes.clone());
        let grid = pair_grid(&boxes, 256);
        let pre = Presorted::new(grid, &boxes);
        let cp = ColumnPairs::new(&boxes).expect("finite boxes");
        let mut parry = peers::parry_bvh();
        drop(parry.build(&sc));
        let mut s = PairSink::counting();
        column_pairs(&cp, &mut s);
        let mut t = PairSink::counting();
        parry.pairs(&boxes, &mut t);
        assert_eq!(s.count, t.count, "{label}: pair counts differ");
        let mut u = PairSink::counting();
        pre.pairs(&mut u);
        assert_eq!(u.count, t.count, "{label}: mask index pair count differs");
        let ours = measure(c, &format!("slicemask-columns/{label}"), || {
            count_pairs(|s| column_pairs(&cp, s))
        });
        let sweep = measure(c, &format!("slicemask-masks-tiled/{label}"), || {
            count_pairs(|s| pre.pairs(s))
        });
        let peer = measure(c, &format!("parry/{label}"), || {
            count_pairs(|s| parry.pairs(&boxes, s))
        });
        let items = (s.count + p) as f64;
        out.push((
            p,
            ours / items * 1e9,
            sweep / items * 1e9,
            peer / items * 1e9,
        ));
    }
    out
}

fn main() {
    let mode = RunMode::from_args();
    let mut c = harness::criterion();
    let mut rows = Vec::new();
    let sizes_3d: &[usize] = if mode.quick {
        &[1000]
    } else {
        &[10_000, 100_000]
    };
    for &p in sizes_3d {
        let boxes = two_overlaps::<3>(p, p as u64);
        compare_3d(&mut c, &format!("uniform3d-p{p}"), &boxes, &mut rows, true);
    }
    let n2 = if mode.quick { 1000 } else { 10_000 };
    let uniform2 = scene_of(&format!("uniform2d-p{n2}"), two_overlaps::<2>(n2, 3));
    compare_2d(&mut c, &uniform2.name.clone(), &uniform2, &mut rows);
    let flower = scene::sunflower(n2);
    compare_2d(&mut c, &flower.name.clone(), &flower, &mut rows);
    compare_frames(&mut c, if mode.quick { 1000 } else { 10_000 }, &mut rows);
    let real: &[(&str, &str, &str)] = &[
        ("dragon-res4", "mesh", "meshes/dragon_vrip_res4.ply.gz"),
        ("dragon-res2", "mesh", "meshes/dragon_vrip_res2.ply.gz"),
        ("gears_default", "spd", "spd/gears_default.nff"),
        ("tetra_s6", "spd", "spd/tetra_s6.nff"),
    ];
    match scene::data_dir() {
        Some(dir) => {
            for &(name, family, file) in real {
                if mode.quick && name != "dragon-res4" {
                    continue;
                }
                match scene::real(&dir, name, family, file) {
                    Ok(sc) => compare_3d(&mut c, name, &sc.boxes, &mut rows, false),
                    Err(e) => println!("pairs bench: skipping {name}: {e}"),
                }
            }
        }
        None => println!("pairs bench: no data folder, skipping the real scenes"),
    }
    let sizes: &[usize] = if mode.quick {
        &[1000]
    } else {
        &[1000, 10_000, 100_000, 1_000_000]
    };
    let curve = scaling(&mut c, sizes);
    c.final_summary();
    if mode.quick {
        return;
    }
    if rows.iter().any(|r| r.ours == 0.0 || r.peer == 0.0) {
        println!("pairs bench: a filtered run (some functions not measured): tables not written");
        return;
    }
    let root = scene::workspace_root();
    let table = render_table(&rows, &curve);
    std::fs::create_dir_all(root.join("benches/results")).expect("results folder");
    std::fs::write(root.join("benches/results/pairs.md"), table).expect("write pairs.md");
    std::fs::create_dir_all(root.join("benches/plots")).expect("plots folder");
    plot(&root.join("benches/plots/pairs_time_per_item.svg"), &curve).expect("plot");
}

fn format_time(s: f64) -> String {
    if s >= 1e-3 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{:.1} µs", s * 1e6)
    }
}

fn render_table(rows: &[Row], curve: &[(usize, f64, f64, f64)]) -> String {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    let mut out = String::new();
    out.push_str("## Broad phase (`pairs` bench)\n\n");
    out.push_str(&format!(
        "Generated by `cargo bench -p slicemask-benches --bench pairs` on {} ({} threads), {}, \
         load average {}. Times are criterion means measured side by side in one run; every \
         answer was checked equal to the peer's first. Ratio = peer time / slicemask time \
         (above 1: slicemask is faster). Criterion with the harness's short settings (10 samples, \
         0.2 s warm-up, 0.6 s measurement per function; the large scenes run fewer iterations \
         within that), on a machine shared with other jobs: ratios, not absolute times, are \
         the result.\n\n",
        record::cpu_model().unwrap_or_else(|| "an unknown CPU".into()),
        rayon_threads(),
        record::utc_date(record::unix_now()),
        load.join(" "),
    ));
    out.push_str(
        "| scenario | p | pairs | slicemask | time | peer | time | ratio | target | met |\n",
    );
    out.push_str("|---|---:|---:|---|---:|---|---:|---:|---:|---|\n");
    for r in rows {
        let ratio = r.peer / r.ours;
        let (target, met) = match r.target {
            Some(t) => (format!("≥ {t}×"), if ratio >= t { "yes" } else { "no" }),
            None => ("–".into(), "–"),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2}× | {} | {} |\n",
            r.scenario,
            r.p,
            r.pairs,
            r.ours_name,
            format_time(r.ours),
            r.peer_name,
            format_time(r.peer),
            ratio,
            target,
            met
        ));
    }
    out.push_str(
        "\nReal scenes have no target ratio in the table's sense beyond \"never slower than \
         parry\" (ratio ≥ 1).\n\n### Time per (pair + object), 3D uniform, two overlaps per box\n\n",
    );
    out.push_str(
        "| p | slicemask ColumnPairs ns | slicemask mask index, tiled sweep (previous path) ns | parry ns |\n\
         |---:|---:|---:|---:|\n",
    );
    for &(p, ours, sweep, peer) in curve {
        let sweep = if sweep.is_nan() {
            "not measured".to_string()
        } else {
            format!("{sweep:.1}")
        };
        out.push_str(&format!("| {p} | {ours:.1} | {sweep} | {peer:.1} |\n"));
    }
    if let (Some(lo), Some(hi)) = (
        curve.iter().map(|c| c.1).reduce(f64::min),
        curve.iter().map(|c| c.1).reduce(f64::max),
    ) {
        out.push_str(&format!(
            "\nColumnPairs' spread over the range: {:.2}× (target: within 2×). \
             Plot: [pairs_time_per_item.svg](../plots/pairs_time_per_item.svg)\n",
            hi / lo
        ));
    }
    out
}

fn plot(
    path: &std::path::Path,
    curve: &[(usize, f64, f64, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let x0 = curve.first().map_or(1e3, |c| c.0 as f64);
    let x1 = curve.last().map_or(1e6, |c| c.0 as f64);
    let ys = curve
        .iter()
        .flat_map(|c| [c.1, c.2, c.3])
        .filter(|y| y.is_finite());
    let y1 = ys.clone().fold(1.0f64, f64::max);
    let y0 = ys.fold(f64::INFINITY, f64::min).min(y1);
    let mut chart = ChartBuilder::on(&root)
        .caption("Self pairs: time per (pair + object)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (x0 / 1.3..x1 * 1.3).log_scale(),
            (y0 / 2.0..y1 * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("boxes p")
        .y_desc("ns per (pair + object)")
        .draw()?;
    for (name, color, pick) in [
        ("slicemask ColumnPairs", BLUE, 0usize),
        (
            "slicemask mask index, tiled sweep (previous)",
            GREEN,
            1usize,
        ),
        ("parry3d Bvh", RED, 2usize),
    ] {
        let points: Vec<(f64, f64)> = curve
            .iter()
            .map(|c| (c.0 as f64, [c.1, c.2, c.3][pick]))
            .filter(|p| p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    root.present()?;
    Ok(())
}
