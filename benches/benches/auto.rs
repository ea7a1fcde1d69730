//! Automatic configuration (issue 13): the chooser's configuration against the best one
//! this bench finds by searching slices and options itself, on every scene of the suite,
//! for box queries, pairs and rays; box queries beside parry3d's Bvh and rstar; memory
//! beside plain BM's `k·M·W·8` and the trees' measured heap.
//!
//! Modes:
//! - `cargo bench -p slicemask-benches --bench auto`: the suite; writes
//!   `benches/results/auto.md`.
//! - `... --bench auto -- calibrate`: times box queries over M and options on uniform
//!   scenes and fits the cost model's constants (least squares, non-negative); writes
//!   `benches/results/auto-calibration.md`. The constants in `core/src/config.rs` come
//!   from this table.
//! - `... --bench auto -- calibrate-rays`: rays on every scene over configurations around
//!   the chosen one: measured time, cells walked and exact tests per ray beside the model's
//!   ray terms (`benches/results/auto-ray-calibration.md`), to check the terms' shapes.
//! - `... --bench auto -- --test` (CI): small scenes, one round, nothing written.
//!
//! Times are the minimum over rounds of a batch (the machine is shared: the minimum is the
//! least disturbed), every configuration of a scene measured in the same run. Every
//! configuration's answers are checked against the first one's before it is timed.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use slicemask::config::{self, Config, SceneSummary, Workload, CANDIDATE_OPTIONS};
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::Ray;
use slicemask::{Aabb, IdOrder, Layout, Options};
use slicemask_benches::alloc::{heap_delta, CountingAlloc};
use slicemask_benches::contender::Sink;
use slicemask_benches::scene::{self, data_dir, Scene};
use slicemask_benches::{peers, record};
use slicemask_std::synthetic::SplitMix64;
use slicemask_std::GrowableMasks;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn quick() -> bool {
    std::env::args().any(|a| a == "--test")
}

fn calibrating() -> bool {
    std::env::args().any(|a| a == "calibrate")
}

/// Rounds per measurement (the minimum is kept).
fn rounds() -> usize {
    if quick() {
        1
    } else {
        3
    }
}

/// One scene as this bench uses it: boxes, box queries of twice the median object size
/// (what [`Workload::BOXES`] assumes), rays.
struct Case<const D: usize> {
    name: String,
    boxes: Vec<Aabb<D>>,
    queries: Vec<Aabb<D>>,
    rays: Vec<Ray<D>>,
}

fn case<const D: usize>(name: &str, boxes: Vec<Aabb<D>>, queries: usize, rays: usize) -> Case<D> {
    let summary = Box::new(SceneSummary::from_boxes(&boxes));
    let bounds = summary.bounds.expect("a scene has boxes");
    let half: [f32; D] = core::array::from_fn(|a| summary.median_width(a));
    let mut rng = SplitMix64::new(boxes.len() as u64 ^ 0xA070);
    let queries = (0..queries)
        .map(|_| {
            let c = boxes[rng.below(boxes.len() as u64) as usize].center();
            let lo = core::array::from_fn(|a| (c[a] - half[a]).max(bounds.lo[a]));
            let hi = core::array::from_fn(|a| (c[a] + half[a]).min(bounds.hi[a]));
            Aabb::new(lo, hi)
        })
        .collect();
    let rays = (0..rays)
        .filter_map(|_| {
            // From a random point of the bounds in a direction uniform on the sphere (by
            // rejection from the cube), as camera and shadow rays are: not squashed by the
            // scene's aspect the way a line between two random points of a flat scene is.
            let from: [f32; D] = core::array::from_fn(|a| {
                bounds.lo[a] + rng.next_f32() * (bounds.hi[a] - bounds.lo[a])
            });
            let dir = loop {
                let d: [f32; D] = core::array::from_fn(|_| 2.0 * rng.next_f32() - 1.0);
                let len2: f32 = d.iter().map(|x| x * x).sum();
                if len2 > 1e-4 && len2 <= 1.0 {
                    break d;
                }
            };
            Ray::new(from, dir).ok()
        })
        .collect();
    Case {
        name: name.to_string(),
        boxes,
        queries,
        rays,
    }
}

fn index<const D: usize>(config: &Config<D>, boxes: &[Aabb<D>]) -> GrowableMasks<D> {
    let mut index = GrowableMasks::from_config(config, boxes.len()).expect("valid config");
    index.build(boxes).expect("boxes inside the domain");
    index
}

/// Minimum over rounds of `f`'s time, in ns, divided by `per`.
fn time(per: usize, mut f: impl FnMut() -> usize) -> f64 {
    let mut best = f64::INFINITY;
    black_box(f()); // warm
    for _ in 0..rounds() {
        let start = Instant::now();
        black_box(f());
        best = best.min(start.elapsed().as_nanos() as f64 / per.max(1) as f64);
    }
    best
}

/// Every query's exact hits, sorted (curve ids visit in slot order), then `u32::MAX`.
fn box_hits<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>) -> Vec<u32> {
    let mut hits = Vec::new();
    for q in &case.queries {
        let start = hits.len();
        if let Ok(found) = index.overlapping(q) {
            hits.extend(found.exact(index.boxes_or(&case.boxes)).iter());
        }
        hits[start..].sort_unstable();
        hits.push(u32::MAX);
    }
    hits
}

fn time_boxes<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>) -> f64 {
    time(case.queries.len(), || {
        exact_count(index, &case.boxes, &case.queries)
    })
}

/// The exact hits of `queries`, summed.
fn exact_count<const D: usize>(
    index: &GrowableMasks<D>,
    boxes: &[Aabb<D>],
    queries: &[Aabb<D>],
) -> usize {
    let mut n = 0usize;
    for q in queries {
        if let Ok(found) = index.overlapping(q) {
            n += found.exact(index.boxes_or(boxes)).count();
        }
    }
    n
}

fn pair_count<const D: usize>(index: &GrowableMasks<D>, boxes: &[Aabb<D>]) -> usize {
    let mut n = 0usize;
    n += index.pairs().exact(index.boxes_or(boxes)).count();
    n
}

fn time_pairs<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>) -> f64 {
    time(1, || pair_count(index, &case.boxes))
}

/// Closest hits of every ray (box slab test), as (id, t bits) per ray.
fn ray_hits<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>) -> Vec<Option<(u32, u32)>> {
    let mut summary = vec![0u64; RayMasks::words_needed(index.as_inner())];
    let masks = RayMasks::new(index.as_inner(), &mut summary).expect("summary buffer");
    let mut words = vec![0u64; masks.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &masks).expect("scratch");
    case.rays
        .iter()
        .map(|ray| {
            masks
                .closest_hit(ray, &mut scratch, |id, r| {
                    r.clip(&case.boxes[id as usize]).map(|(t, _)| t)
                })
                .ok()
                .flatten()
                .map(|h| (h.id, h.t.to_bits()))
        })
        .collect()
}

fn time_rays<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>) -> f64 {
    let mut summary = vec![0u64; RayMasks::words_needed(index.as_inner())];
    let masks = RayMasks::new(index.as_inner(), &mut summary).expect("summary buffer");
    let mut words = vec![0u64; masks.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &masks).expect("scratch");
    time(case.rays.len(), || {
        let mut n = 0usize;
        for ray in &case.rays {
            let hit = masks.closest_hit(ray, &mut scratch, |id, r| {
                r.clip(&case.boxes[id as usize]).map(|(t, _)| t)
            });
            n += usize::from(matches!(hit, Ok(Some(_))));
        }
        n
    })
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Question {
    Boxes,
    Pairs,
    Rays,
}

impl Question {
    fn name(self) -> &'static str {
        match self {
            Question::Boxes => "box queries",
            Question::Pairs => "pairs",
            Question::Rays => "rays",
        }
    }
    fn workload(self) -> Workload {
        match self {
            Question::Boxes => Workload::BOXES,
            Question::Pairs => Workload::PAIRS,
            Question::Rays => Workload::RAYS,
        }
    }
}

fn options_name(o: &Options) -> String {
    let mut parts = vec![match o.layout {
        Layout::Slices => "slices",
        Layout::PrefixSuffix => "prefix/suffix",
        _ => "other layout",
    }];
    if o.summaries {
        parts.push("summaries");
    }
    if o.curve_ids {
        parts.push(match o.id_order {
            IdOrder::Sweep => "sweep ids",
            _ => "curve",
        });
    }
    if o.stored_boxes {
        parts.push("boxes");
    }
    parts.join("+")
}

fn describe<const D: usize>(c: &Config<D>) -> String {
    let m: Vec<String> = c.slices.iter().map(|m| m.to_string()).collect();
    format!("M={} {}", m.join("×"), options_name(&c.options))
}

/// The configurations the hand search tries: every candidate option with M the same on
/// every axis, and with M scaled by each axis' share of the largest extent (what the CLI
/// did before), over a ladder of M.
fn hand_configs<const D: usize>(base: &Config<D>, n: usize, q: Question) -> Vec<Config<D>> {
    let ladder: &[u32] = if quick() {
        &[8, 32]
    } else if n >= 100_000 {
        &[48, 64, 96, 128, 192]
    } else {
        &[4, 8, 16, 24, 32, 48, 64, 96, 128, 192, 256]
    };
    let extents: [f64; D] =
        core::array::from_fn(|a| f64::from(base.domain.hi[a]) - f64::from(base.domain.lo[a]));
    let largest = extents.iter().copied().fold(0.0, f64::max);
    let mut out = Vec::new();
    // Stored boxes are tried where the chooser may keep them: box queries with curve ids
    // on the large scenes (the chooser keeps them from 65,536 objects).
    let stored = CANDIDATE_OPTIONS
        .iter()
        .filter(|o| q == Question::Boxes && n >= 50_000 && o.curve_ids)
        .map(|o| o.with_stored_boxes(true));
    for options in CANDIDATE_OPTIONS.into_iter().chain(stored) {
        if q == Question::Pairs && options.layout == Layout::PrefixSuffix && n > 100_000 {
            continue;
        }
        let sweep = options.curve_ids && options.id_order == IdOrder::Sweep;
        if q != Question::Pairs && sweep {
            continue; // sweep order only serves the broad phase
        }
        if q == Question::Pairs && n > 20_000 && !options.summaries && !sweep {
            // Without summaries or sweep order a pair pass reads O(p^2/64) words: seconds
            // per pass here, never the fastest (0.25-1.3 s against 22-62 ms at 16,384).
            continue;
        }
        for &m in ladder {
            let uniform = [m; D];
            let scaled: [u32; D] = core::array::from_fn(|a| {
                ((f64::from(m) * extents[a] / largest).round() as u32).max(1)
            });
            for slices in [uniform, scaled] {
                let c = Config {
                    slices,
                    options,
                    ..*base
                };
                if !out
                    .iter()
                    .any(|o: &Config<D>| o.slices == c.slices && o.options == c.options)
                {
                    out.push(c);
                }
            }
        }
    }
    out
}

/// One row of the auto-vs-hand table.
struct Row {
    scene: String,
    p: usize,
    question: Question,
    chosen: String,
    chosen_ns: f64,
    best: String,
    best_ns: f64,
    tried: usize,
    /// Configurations of `tried` left untimed after the answer check (see [`SCREEN`]).
    screened: usize,
}

/// A configuration whose answer check (one cold pass) takes over this many times the
/// fastest time so far is not timed further.
const SCREEN: f64 = 4.0;

/// Questions of one timed pass: box queries, one pair pass, rays.
fn per_question<const D: usize>(case: &Case<D>, q: Question) -> usize {
    match q {
        Question::Boxes => case.queries.len(),
        Question::Pairs => 1,
        Question::Rays => case.rays.len(),
    }
    .max(1)
}

fn measure<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>, q: Question) -> f64 {
    match q {
        Question::Boxes => time_boxes(index, case),
        Question::Pairs => time_pairs(index, case),
        Question::Rays => time_rays(index, case),
    }
}

fn answers<const D: usize>(index: &GrowableMasks<D>, case: &Case<D>, q: Question) -> String {
    match q {
        Question::Boxes => format!("{:?}", box_hits(index, case)),
        Question::Pairs => pair_count(index, &case.boxes).to_string(),
        Question::Rays => format!("{:?}", ray_hits(index, case)),
    }
}

/// `AUTO_ONLY="uniform-p16384 pairs,bunny"`: run only the rows whose "scene question"
/// contains one of the comma-separated parts (to look at one miss without the whole suite).
fn selected(scene: &str, q: Question) -> bool {
    match std::env::var("AUTO_ONLY") {
        Ok(filter) if !filter.is_empty() => {
            let row = format!("{scene} {}", q.name());
            filter.split(',').any(|part| row.contains(part.trim()))
        }
        _ => true,
    }
}

fn auto_vs_hand<const D: usize>(case: &Case<D>, q: Question, rows: &mut Vec<Row>) {
    if !selected(&case.name, q) {
        return;
    }
    let chosen = slicemask_std::auto::choose_for(&case.boxes, &q.workload());
    let reference = answers(&index(&chosen, &case.boxes), case, q);
    let chosen_ns = measure(&index(&chosen, &case.boxes), case, q);
    let configs = hand_configs(&chosen, case.boxes.len(), q);
    let mut timed: Vec<(f64, &Config<D>)> = Vec::new();
    let mut screened = 0usize;
    for c in &configs {
        if config::bytes_of(case.boxes.len() as f64, &c.slices, &c.options) > 400 << 20 {
            continue;
        }
        let idx = index(c, &case.boxes);
        let start = Instant::now();
        let answered = answers(&idx, case, q);
        let first_ns = start.elapsed().as_nanos() as f64 / per_question(case, q) as f64;
        assert_eq!(
            answered,
            reference,
            "{} {}: {} answers differently from the chosen configuration",
            case.name,
            q.name(),
            describe(c)
        );
        // The answer check is one cold pass (and does more: it collects and sorts the
        // hits). A configuration whose check took over SCREEN× the fastest time so far
        // cannot be the fastest: it keeps that time and is not timed further (what keeps
        // the large and slow questions of the suite within the hour).
        let fastest = timed.iter().map(|t| t.0).fold(chosen_ns, f64::min);
        let ns = if first_ns > SCREEN * fastest {
            screened += 1;
            first_ns
        } else {
            measure(&idx, case, q)
        };
        if std::env::var_os("AUTO_VERBOSE").is_some() {
            eprintln!("  {} {}: {} {ns:.0} ns", case.name, q.name(), describe(c));
        }
        timed.push((ns, c));
    }
    // On a shared machine the fastest of many one-off timings is partly luck, and the
    // search's three fastest are picked for that luck. So their search times are dropped
    // and they and the chosen configuration are timed afresh, alternately, each keeping
    // its fastest: both sides of the ratio get the same chances.
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    timed.truncate(3);
    let mut chosen_ns = f64::INFINITY;
    timed.iter_mut().for_each(|t| t.0 = f64::INFINITY);
    let finalists: Vec<GrowableMasks<D>> =
        timed.iter().map(|(_, c)| index(c, &case.boxes)).collect();
    let chosen_index = index(&chosen, &case.boxes);
    for _ in 0..if quick() { 1 } else { 3 } {
        chosen_ns = chosen_ns.min(measure(&chosen_index, case, q));
        for (t, idx) in timed.iter_mut().zip(&finalists) {
            t.0 = t.0.min(measure(idx, case, q));
        }
    }
    drop(finalists);
    let best = timed
        .iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or((f64::INFINITY, String::new()), |(ns, c)| (*ns, describe(c)));
    let row = Row {
        scene: case.name.clone(),
        p: case.boxes.len(),
        question: q,
        chosen: describe(&chosen),
        chosen_ns,
        best: best.1,
        best_ns: best.0,
        tried: configs.len(),
        screened,
    };
    eprintln!(
        "auto {} {} p={}: chosen {} {:.0} ns, best {} {:.0} ns ({:.2}×)",
        row.scene,
        q.name(),
        row.p,
        row.chosen,
        row.chosen_ns,
        row.best,
        row.best_ns,
        row.chosen_ns / row.best_ns
    );
    rows.push(row);
}

/// Box queries beside parry3d and rstar, and memory.
struct PeerRow {
    p: usize,
    chosen: String,
    bm_ns: f64,
    parry_ns: f64,
    rstar_ns: f64,
    bm_bytes: usize,
    plain_bytes: usize,
    parry_bytes: Option<usize>,
    rstar_bytes: Option<usize>,
}

fn peers_row(case: &Case<3>) -> PeerRow {
    let chosen = slicemask_std::auto::choose_for(&case.boxes, &Workload::BOXES);
    let (bm, bm_bytes) = heap_delta(|| index(&chosen, &case.boxes));
    let bounds = scene::bounds(&case.boxes);
    let peer_scene = Scene::with_slices(
        case.name.clone(),
        "uniform",
        "auto bench",
        case.boxes.clone(),
        bounds,
        2,
        1,
    );
    let mut parry = peers::parry_bvh();
    let mut rstar = peers::rstar();
    let (garbage, parry_bytes) = heap_delta(|| parry.build(&peer_scene));
    drop(garbage);
    let (garbage, rstar_bytes) = heap_delta(|| rstar.build(&peer_scene));
    drop(garbage);
    let reference = box_hits(&bm, case);
    for peer in [&mut parry, &mut rstar] {
        let mut sink = Sink::collecting();
        peer.box_queries(&case.queries, &case.boxes, &mut sink);
        let mut ours: Vec<Vec<u32>> = reference
            .split(|&x| x == u32::MAX)
            .map(|g| {
                let mut g = g.to_vec();
                g.sort_unstable();
                g
            })
            .collect();
        ours.pop();
        assert_eq!(sink.groups(), ours, "{} disagrees with BM", peer.name());
    }
    // Every timed round on queries of its own (`PEER_SETS` sets, each contender taking
    // them in the same order): a set timed again finds the words and nodes its first pass
    // brought into the cache, and on 10^5-10^6 objects that made both trees and BM look
    // up to 2x faster than on new queries (a smaller set more so).
    let sets: Vec<&[Aabb<3>]> = case
        .queries
        .chunks(case.queries.len().div_ceil(PEER_SETS))
        .collect();
    let fresh = |first: usize, f: &mut dyn FnMut(&[Aabb<3>]) -> usize| {
        let mut best = f64::INFINITY;
        for set in sets.iter().skip(first).take(rounds()) {
            let start = Instant::now();
            black_box(f(set));
            best = best.min(start.elapsed().as_nanos() as f64 / set.len().max(1) as f64);
        }
        best
    };
    let peer_time = |peer: &mut Box<dyn slicemask_benches::contender::Contender<3>>, first| {
        fresh(first, &mut |qs| {
            let mut sink = Sink::counting();
            peer.box_queries(qs, &case.boxes, &mut sink);
            sink.count
        })
    };
    // Alternately, three times, each keeping its fastest: a load spike during one
    // contender's turn does not decide the ratio.
    let (mut parry_ns, mut rstar_ns, mut bm_ns) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for turn in 0..if quick() { 1 } else { 3 } {
        let first = turn * rounds();
        bm_ns = bm_ns.min(fresh(first, &mut |qs| exact_count(&bm, &case.boxes, qs)));
        parry_ns = parry_ns.min(peer_time(&mut parry, first));
        rstar_ns = rstar_ns.min(peer_time(&mut rstar, first));
    }
    let w = case.boxes.len().div_ceil(64);
    let plain_bytes: usize = chosen.slices.iter().map(|&m| m as usize).sum::<usize>() * w * 8;
    let row = PeerRow {
        p: case.boxes.len(),
        chosen: describe(&chosen),
        bm_ns,
        parry_ns,
        rstar_ns,
        bm_bytes: bm_bytes.unwrap_or(0),
        plain_bytes,
        parry_bytes,
        rstar_bytes,
    };
    eprintln!(
        "peers p={}: BM {:.0} ns, parry {:.0} ns ({:.2}×), rstar {:.0} ns ({:.2}×)",
        row.p,
        row.bm_ns,
        row.parry_ns,
        row.parry_ns / row.bm_ns,
        row.rstar_ns,
        row.rstar_ns / row.bm_ns
    );
    row
}

/// Query sets of the large-scene table: one per timed round of each of the three turns.
const PEER_SETS: usize = 9;

/// The uniform scene of `p` boxes with `PEER_SETS` sets of queries for the peers table.
fn peers_case(p: usize) -> Case<3> {
    let s = scene::uniform(p);
    let per_set = if p >= 500_000 { 1000 } else { 2000 };
    case(&s.name, s.boxes, PEER_SETS * per_set, 0)
}

fn uniform_case(p: usize) -> Case<3> {
    let s = scene::uniform(p);
    case(
        &s.name,
        s.boxes,
        if p >= 500_000 { 1000 } else { 2000 },
        300,
    )
}

fn header() -> String {
    record::machine_line("kernel")
}

fn write_result(file: &str, text: &str) {
    let path = scene::workspace_root().join("benches/results").join(file);
    let _ = std::fs::create_dir_all(path.parent().expect("a parent"));
    std::fs::write(&path, text).expect("write the result table");
    eprintln!("wrote {}", path.display());
}

fn suite() {
    let started = Instant::now();
    let mut rows = Vec::new();
    let mut peer_rows = Vec::new();
    let progress = |rows: &Vec<Row>, peer_rows: &Vec<PeerRow>| {
        let out = tables(rows, peer_rows, started);
        // A filtered run is a look at a few rows, not the table.
        if !quick() && std::env::var("AUTO_ONLY").map_or(true, |f| f.is_empty()) {
            write_result("auto.md", &out);
        }
        out
    };
    let sizes: &[usize] = if quick() {
        &[64, 4096]
    } else {
        &[64, 1024, 4096, 16_384, 65_536, 262_144, 1_000_000]
    };
    for &p in sizes {
        let c = uniform_case(p);
        for q in [Question::Boxes, Question::Pairs, Question::Rays] {
            auto_vs_hand(&c, q, &mut rows);
        }
        if (p >= 4096 || quick()) && selected(&c.name, Question::Boxes) {
            peer_rows.push(peers_row(&peers_case(p)));
        }
        progress(&rows, &peer_rows);
    }
    let p = if quick() { 4096 } else { 65_536 };
    let s = scene::clustered(p);
    let c = case(&s.name, s.boxes, 2000, 300);
    for q in [Question::Boxes, Question::Pairs, Question::Rays] {
        auto_vs_hand(&c, q, &mut rows);
    }
    let s = scene::sunflower(if quick() { 2000 } else { 20_000 });
    let c = case(&s.name, s.boxes, 2000, 300);
    for q in [Question::Boxes, Question::Pairs, Question::Rays] {
        auto_vs_hand(&c, q, &mut rows);
    }
    if let Some(dir) = data_dir() {
        let mut real = vec![
            ("bunny", "meshes/bunny-3674.obj"),
            ("spd-balls", "spd/balls_s3.nff"),
            ("spd-gears", "spd/gears_default.nff"),
            ("spd-rings", "spd/rings_s3.nff"),
            ("spd-tetra", "spd/tetra_s6.nff"),
        ];
        if !quick() {
            real.extend([
                ("dragon-res4", "meshes/dragon_vrip_res4.ply.gz"),
                ("dragon-res3", "meshes/dragon_vrip_res3.ply.gz"),
                ("dragon-res2", "meshes/dragon_vrip_res2.ply.gz"),
            ]);
        }
        for (name, file) in real {
            match scene::real(&dir, name, "mesh", file) {
                Ok(s) => {
                    let c = case(name, s.boxes, 2000, 300);
                    for q in [Question::Boxes, Question::Pairs, Question::Rays] {
                        auto_vs_hand(&c, q, &mut rows);
                    }
                    progress(&rows, &peer_rows);
                }
                Err(e) => eprintln!("auto: skipping {name}: {e}"),
            }
        }
    } else {
        eprintln!("auto: no ../shared/data: real scenes skipped");
    }
    let out = progress(&rows, &peer_rows);
    print!("{out}");
}

/// `-- peers`: only the large-scene table (box queries beside parry3d and rstar, memory),
/// written to `benches/results/auto-peers.md`.
fn peers_only() {
    let started = Instant::now();
    let sizes: &[usize] = if quick() {
        &[4096]
    } else {
        &[65_536, 262_144, 1_000_000]
    };
    let rows: Vec<PeerRow> = sizes.iter().map(|&p| peers_row(&peers_case(p))).collect();
    let mut out = tables(&[], &rows, started);
    // Only the second table: the first is empty here.
    if let Some(at) = out.find("## Box queries beside") {
        out = format!(
            "# Large scenes: chosen configuration beside parry3d and rstar\n\nGenerated by \
             `cargo bench -p slicemask-benches --bench auto -- peers`; do not edit by hand. \
             {}\n\nBM, parry3d and rstar timed alternately three times, each keeping its \
             fastest (minimum of {} rounds each time, every round on new queries: 1,000 a \
             round at 10^6 objects, 2,000 below).\n\n#{}",
            header(),
            rounds(),
            &out[at..]
        );
    }
    print!("{out}");
    if !quick() {
        write_result("auto-peers.md", &out);
    }
}

fn tables(rows: &[Row], peer_rows: &[PeerRow], started: Instant) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Automatic configuration: chosen vs best hand-picked\n\nGenerated by `cargo bench -p \
         slicemask-benches --bench auto`; do not edit by hand. {}\n\nFor each scene and question \
         the bench builds the chooser's configuration (`GrowableMasks::auto_with`) and every \
         configuration of its own search, checks that all answer alike, and times them in one \
         run (minimum of {} rounds each). The search grid: every option combination of \
         `config::CANDIDATE_OPTIONS` (plain; summaries + curve ids; prefix/suffix; prefix/suffix \
         + summaries + curve ids; and, for pairs only, sweep-ordered ids) × M in \
         {{4, 8, 16, 24, 32, 48, 64, 96, 128, 192, 256}} (p < 100,000) or {{48, 64, 96, 128, \
         192}} (p ≥ 100,000; no prefix/suffix for pairs there; for pairs above 20,000 objects \
         only the options with summaries or sweep order), M the same on every axis or \
         scaled by each axis' share of the largest extent; configurations over 400 MB skipped. \
         Each configuration's answers are checked in one cold pass first; one whose check took \
         over {SCREEN}× the fastest time so far (chosen included) cannot be the fastest and keeps \
         that time untimed (\"screened\" in the tried column). The search's three fastest and the chosen configuration are then timed afresh, three times \
         alternately, each keeping its fastest of those (the search's own times are dropped: picked as the \
         fastest of many, they are biased low). Box queries: edge twice the median object size, exact \
         test included; pairs: one full self-pair pass with the exact test; rays: closest hit \
         (slab test on the boxes) of rays from random points of the scene's bounds in directions \
         uniform on the sphere. Ratio = \
         chosen / best: at most 1.25 is the target.\n",
        header(),
        rounds()
    );
    let _ = writeln!(
        out,
        "| scene | p | question | chosen | chosen time | best hand-picked | best time | tried | chosen/best |\n|---|---:|---|---|---:|---|---:|---:|---:|"
    );
    let (mut worst, mut within) = (0.0f64, 0usize);
    for r in rows {
        let ratio = r.chosen_ns / r.best_ns;
        worst = worst.max(ratio);
        within += usize::from(ratio <= 1.25);
        let unit = |ns: f64| {
            if ns >= 1e6 {
                format!("{:.2} ms", ns / 1e6)
            } else {
                format!("{ns:.0} ns")
            }
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {}{:.2}{} |",
            r.scene,
            r.p,
            r.question.name(),
            r.chosen,
            unit(r.chosen_ns),
            r.best,
            unit(r.best_ns),
            if r.screened > 0 {
                format!("{} ({} screened)", r.tried, r.screened)
            } else {
                r.tried.to_string()
            },
            if ratio > 1.25 { "**" } else { "" },
            ratio,
            if ratio > 1.25 { "**" } else { "" }
        );
    }
    let _ = writeln!(
        out,
        "\n{within} of {} rows within 1.25× of the best hand-picked configuration; worst {worst:.2}×.\n",
        rows.len()
    );
    let _ = writeln!(
        out,
        "## Box queries beside parry3d 0.31 Bvh and rstar 0.14 (chosen configuration)\n\nBox \
         queries as above on the uniform scenes (edge twice the median object size), each timed \
         round on new ones; (×) is the peer's time over BM's (above 1: BM faster). Memory: BM's \
         measured heap of the chosen configuration (masks, summaries, id map, live mask, stored \
         boxes), plain BM's `k·M·W·8` at the same M, and the trees' measured heap (counting \
         allocator).\n\n| p | chosen | BM | parry3d | rstar | BM heap | plain k·M·W·8 | parry3d heap | rstar heap |\n|---:|---|---:|---:|---:|---:|---:|---:|---:|"
    );
    let mb = |b: Option<usize>| b.map_or("?".into(), |b| format!("{:.2} MB", b as f64 / 1e6));
    for r in peer_rows {
        let _ = writeln!(
            out,
            "| {} | {} | {:.0} ns | {:.0} ns ({:.2}×) | {:.0} ns ({:.2}×) | {} | {} | {} | {} |",
            r.p,
            r.chosen,
            r.bm_ns,
            r.parry_ns,
            r.parry_ns / r.bm_ns,
            r.rstar_ns,
            r.rstar_ns / r.bm_ns,
            mb(Some(r.bm_bytes)),
            mb(Some(r.plain_bytes)),
            mb(r.parry_bytes),
            mb(r.rstar_bytes)
        );
    }
    let _ = writeln!(
        out,
        "\nRun time so far: {:.0} s.",
        started.elapsed().as_secs_f64()
    );
    out
}

/// Fits the cost model: times box queries on uniform scenes over M and options and solves
/// for the constants that best predict them (relative least squares, non-negative).
fn calibrate() {
    let mut samples: Vec<([f64; 8], f64, String)> = Vec::new();
    let sizes: &[usize] = if quick() {
        &[4096]
    } else {
        &[4096, 16_384, 65_536, 262_144]
    };
    for &p in sizes {
        let c = uniform_case(p);
        let summary = Box::new(SceneSummary::from_boxes(&c.boxes));
        let base = config::choose(&summary, &Workload::BOXES);
        for options in CANDIDATE_OPTIONS {
            for m in [4u32, 8, 16, 32, 64, 128, 256, 512, 1024] {
                if config::bytes_of(p as f64, &[m; 3], &options) > 300 << 20 {
                    continue;
                }
                let cfg = Config {
                    slices: [m; 3],
                    options,
                    ..base
                };
                let idx = index(&cfg, &c.boxes);
                let ns = time_boxes(&idx, &c);
                let t = config::terms(&summary, &Workload::BOXES, &cfg.slices, &options);
                samples.push((t.to_array(), ns, format!("p={p} {}", describe(&cfg))));
            }
        }
    }
    // Columns 0..5 (queries, words, survivors, cold survivors, candidates); bits do not
    // occur in box queries.
    let cols = 5;
    let mut x = [0.0f64; 6];
    let weight = |ns: f64| 1.0 / ns.max(1.0);
    // Projected coordinate descent on the weighted normal equations.
    let mut ata = [[0.0f64; 6]; 6];
    let mut atb = [0.0f64; 6];
    for (t, ns, _) in &samples {
        let w = weight(*ns);
        for i in 0..cols {
            atb[i] += w * w * t[i] * ns;
            for j in 0..cols {
                ata[i][j] += w * w * t[i] * t[j];
            }
        }
    }
    for _ in 0..20_000 {
        for i in 0..cols {
            if ata[i][i] <= 0.0 {
                continue;
            }
            let r: f64 = atb[i]
                - (0..cols)
                    .filter(|&j| j != i)
                    .map(|j| ata[i][j] * x[j])
                    .sum::<f64>();
            x[i] = (r / ata[i][i]).max(0.0);
        }
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Cost-model calibration\n\nGenerated by `cargo bench -p slicemask-benches --bench auto \
         -- calibrate`; do not edit by hand. {}\n\nBox queries (edge twice the median object \
         size, exact test) on uniform scenes, every candidate option × M; the constants minimise \
         the relative squared error of the model's prediction (non-negative least squares).\n\n| \
         constant | fitted (ns) |\n|---|---:|",
        header()
    );
    for (name, v) in ["query", "word", "survivor", "survivor_cold", "candidate"]
        .iter()
        .zip(x.iter())
    {
        let _ = writeln!(out, "| {name} | {v:.4} |");
    }
    let _ = writeln!(
        out,
        "\n| configuration | measured | predicted | predicted/measured |\n|---|---:|---:|---:|"
    );
    for (t, ns, name) in &samples {
        let pred: f64 = (0..cols).map(|i| t[i] * x[i]).sum();
        let _ = writeln!(
            out,
            "| {name} | {ns:.0} ns | {pred:.0} ns | {:.2} |",
            pred / ns
        );
    }
    print!("{out}");
    if !quick() {
        write_result("auto-calibration.md", &out);
    }
}

/// One ray sample: the case, the configuration, the measured time per ray and walk counts
/// per ray, and the model's terms.
struct RaySample {
    case: String,
    config: String,
    ns: f64,
    cells: f64,
    tested: f64,
    model: [f64; 8],
}

/// Rays on every scene of the suite over a spread of configurations around the chosen
/// one: measured time and walk counts (cells, exact tests) per ray against the model's
/// terms, so the ray constants can be fitted and the terms' shapes checked.
fn ray_samples<const D: usize>(c: &Case<D>, out: &mut Vec<RaySample>) {
    let summary = Box::new(SceneSummary::from_boxes(&c.boxes));
    let chosen = config::choose(&summary, &Workload::RAYS);
    let mut configs = Vec::new();
    for options in [
        chosen.options,
        Options::PLAIN,
        Options::PLAIN.with_summaries(true).with_curve_ids(true),
    ] {
        for f in [0.33f64, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0] {
            let slices: [u32; D] = core::array::from_fn(|a| {
                ((f64::from(chosen.slices[a]) * f).round() as u32).clamp(1, 512)
            });
            configs.push(Config {
                slices,
                options,
                ..chosen
            });
        }
        for m in [4u32, 8, 16, 32, 64, 128] {
            configs.push(Config {
                slices: [m; D],
                options,
                ..chosen
            });
        }
    }
    configs.dedup_by(|a, b| a.slices == b.slices && a.options == b.options);
    for cfg in configs {
        if config::bytes_of(c.boxes.len() as f64, &cfg.slices, &cfg.options) > 300 << 20 {
            continue;
        }
        let idx = index(&cfg, &c.boxes);
        let ns = time_rays(&idx, c);
        let mut summary_words = vec![0u64; RayMasks::words_needed(idx.as_inner())];
        let masks = RayMasks::new(idx.as_inner(), &mut summary_words).expect("summary buffer");
        let mut words = vec![0u64; masks.scratch_words()];
        let mut scratch = RayScratch::new(&mut words, &masks).expect("scratch");
        for ray in &c.rays {
            let _ = masks.closest_hit(ray, &mut scratch, |id, r| {
                r.clip(&c.boxes[id as usize]).map(|(t, _)| t)
            });
        }
        let stats = scratch.stats();
        let rays = stats.rays.max(1) as f64;
        let t = config::terms(&summary, &Workload::RAYS, &cfg.slices, &cfg.options);
        out.push(RaySample {
            case: c.name.clone(),
            config: describe(&cfg),
            ns,
            cells: stats.cells as f64 / rays,
            tested: stats.candidates as f64 / rays,
            model: t.to_array(),
        });
    }
}

/// `-- calibrate-rays`: the ray samples of every scene as a table (and
/// `benches/results/auto-ray-calibration.md` on a full run).
fn calibrate_rays() {
    let mut samples = Vec::new();
    let only = std::env::var("AUTO_ONLY").unwrap_or_default();
    let wanted = |name: &str| only.is_empty() || only.split(',').any(|f| name.contains(f));
    for p in [1024usize, 4096, 16_384, 65_536] {
        let c = uniform_case(p);
        if wanted(&c.name) {
            ray_samples(&c, &mut samples);
        }
    }
    let s = scene::clustered(65_536);
    if wanted(&s.name) {
        ray_samples(&case(&s.name, s.boxes, 10, 300), &mut samples);
    }
    let s = scene::sunflower(20_000);
    if wanted(&s.name) {
        ray_samples(&case(&s.name, s.boxes, 10, 300), &mut samples);
    }
    if let Some(dir) = data_dir() {
        for (name, file) in [
            ("bunny", "meshes/bunny-3674.obj"),
            ("spd-balls", "spd/balls_s3.nff"),
            ("spd-gears", "spd/gears_default.nff"),
            ("spd-rings", "spd/rings_s3.nff"),
            ("spd-tetra", "spd/tetra_s6.nff"),
            ("dragon-res4", "meshes/dragon_vrip_res4.ply.gz"),
        ] {
            if !wanted(name) {
                continue;
            }
            if let Ok(s) = scene::real(&dir, name, "mesh", file) {
                ray_samples(&case(name, s.boxes, 10, 300), &mut samples);
            }
        }
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Ray cost-model samples\n\nGenerated by `cargo bench -p slicemask-benches --bench \
         auto -- calibrate-rays`; do not edit by hand. {}\n\nClosest hits of 300 rays per scene \
         (as the auto suite casts them), per configuration: measured time, cells walked and \
         exact tests per ray, and the model's ray terms.\n\n| scene | configuration | ns/ray \
         | cells | tested | model cells | model tested |\n|---|---|---:|---:|---:|---:|---:|",
        header()
    );
    for r in &samples {
        let _ = writeln!(
            out,
            "| {} | {} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} |",
            r.case, r.config, r.ns, r.cells, r.tested, r.model[6], r.model[7]
        );
    }
    print!("{out}");
    if only.is_empty() {
        write_result("auto-ray-calibration.md", &out);
    }
}

fn criterion_group_auto(c: &mut Criterion) {
    // The criterion side of the group: the chosen configuration's box queries on one
    // uniform scene (what `--test` runs in CI); the tables come from the side-by-side
    // runs above.
    let case = uniform_case(4096);
    let chosen = slicemask_std::auto::choose_for(&case.boxes, &Workload::BOXES);
    let idx = index(&chosen, &case.boxes);
    let mut group = c.benchmark_group("auto");
    group.sample_size(10);
    group.bench_function("chosen/uniform-p4096/box", |b| {
        b.iter(|| time_boxes(&idx, &case))
    });
    group.finish();
}

criterion_group!(benches, criterion_group_auto);

fn main() {
    if calibrating() {
        calibrate();
        return;
    }
    if std::env::args().any(|a| a == "calibrate-rays") {
        calibrate_rays();
        return;
    }
    if std::env::args().any(|a| a == "peers") {
        peers_only();
        return;
    }
    suite();
    if quick() {
        benches();
    }
}
