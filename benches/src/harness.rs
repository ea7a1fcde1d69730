//! The criterion side: for each scene, build every contender (measuring its heap bytes),
//! check every answer against the first BM variant's (and BM's against brute force), write
//! the scene's record, then run one group per question with one function per contender.
//!
//! Criterion ids are `question/contender/scene`, e.g. `box_small/rstar/uniform-p4096`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, SamplingMode};
use serde_json::{json, Value};
use slicemask::{Aabb, CellRange};
use slicemask_std::baseline::PaperFormulas;

use crate::alloc::heap_delta;
use crate::contender::{bm_variants, rm, ss, BmFacts, Contender, Kind, PairSink, Question, Sink};
use crate::peers;
use crate::record;
use crate::scene::{Scene, MOVE_SHARES, QUERY_CELLS};

/// How a run is set up.
#[derive(Clone, Copy, Debug)]
pub struct RunMode {
    /// `--test`: every bench once, on the quick scene list; no records written.
    pub quick: bool,
}

impl RunMode {
    /// From the command line (criterion's `--test` flag).
    pub fn from_args() -> Self {
        Self {
            quick: std::env::args().any(|a| a == "--test"),
        }
    }
}

/// Warm-up per function, unless the command line says otherwise.
pub const WARM_UP: Duration = Duration::from_millis(200);
/// Measurement per function, unless the command line says otherwise.
pub const MEASUREMENT: Duration = Duration::from_millis(600);
/// Samples per function (criterion's minimum), flat sampling.
pub const SAMPLES: usize = 10;

/// Criterion with the short defaults of these benches ([`SAMPLES`] flat samples,
/// [`WARM_UP`], [`MEASUREMENT`]); the command line (`--measurement-time` etc.) overrides
/// them.
pub fn criterion() -> Criterion {
    Criterion::default()
        .sample_size(SAMPLES)
        .warm_up_time(WARM_UP)
        .measurement_time(MEASUREMENT)
        .configure_from_args()
}

/// The contenders of a 3D scene: the BM variants, SS, RM, rstar, parry3d, bvh.
pub fn contenders_3d() -> Vec<Box<dyn Contender<3>>> {
    let mut v = bm_variants::<3>();
    v.extend([
        ss(),
        rm(),
        peers::rstar(),
        peers::parry_bvh(),
        peers::sah_bvh(),
    ]);
    v
}

/// The contenders of a 2D scene: the BM variants, SS, RM, rstar, flat_spatial, broccoli,
/// static_aabb2d_index.
pub fn contenders_2d() -> Vec<Box<dyn Contender<2>>> {
    let mut v = bm_variants::<2>();
    v.extend([
        ss(),
        rm(),
        peers::rstar(),
        peers::flat_spatial(),
        peers::broccoli(),
        peers::static_aabb2d(),
    ]);
    v
}

/// One contender's measured memory.
struct Built {
    bytes: Option<usize>,
}

/// Sets up, checks, records and benches one scene.
pub fn run_scene<const D: usize>(
    c: &mut Criterion,
    mode: RunMode,
    scene: &Scene<D>,
    all: Vec<Box<dyn Contender<D>>>,
) {
    let p = scene.len();
    println!(
        "scene {}: p = {p}, k = {D}, M = {}, {} cells ({})",
        scene.name,
        scene.m,
        scene.grid.cell_count(),
        scene.source
    );
    let mut cs: Vec<Box<dyn Contender<D>>> = Vec::new();
    let mut built = Vec::new();
    let mut skipped = Vec::new();
    for mut ctd in all {
        if !ctd.offers(Question::Build, scene) {
            skipped.push(ctd.name());
            continue;
        }
        // What the build replaced (nothing, here) is dropped inside the measurement.
        let ((), bytes) = heap_delta(|| drop(ctd.build(scene)));
        built.push(Built { bytes });
        cs.push(ctd);
    }
    if !skipped.is_empty() {
        println!(
            "  not run on this scene (too large for them): {}",
            skipped.join(", ")
        );
    }
    assert_eq!(
        cs[0].kind(),
        Kind::Bm,
        "the first contender is the BM reference"
    );
    let answers = check(scene, &mut cs);
    println!("  every answer checked against {}: equal", cs[0].name());

    if !mode.quick {
        let record = scene_record(scene, &cs, &built, &answers, &skipped);
        match record::write_json(&format!("scene-{}", scene.name), &record) {
            Ok(path) => println!("  record: {}", path.display()),
            Err(e) => println!("  could not write the scene record: {e}"),
        }
    }

    let mut move_only: Vec<(String, &'static str, u64)> = Vec::new();
    for q in Question::ALL {
        let offering: Vec<usize> = (0..cs.len()).filter(|&i| cs[i].offers(q, scene)).collect();
        if offering.is_empty() {
            continue;
        }
        let mut group = c.benchmark_group(q.group());
        group.sampling_mode(SamplingMode::Flat);
        for i in offering {
            let ctd = &mut cs[i];
            let id = BenchmarkId::new(ctd.name(), &scene.name);
            match q {
                Question::Build => {
                    group.bench_function(id, |b| b.iter_with_large_drop(|| ctd.build(scene)));
                }
                Question::Cells => {
                    group.bench_function(id, |b| {
                        b.iter(|| {
                            let mut sink = Sink::counting();
                            ctd.all_cells(&mut sink);
                            sink.count
                        })
                    });
                }
                Question::Box(k) => {
                    let queries = &scene.queries[k];
                    group.bench_function(id, |b| {
                        b.iter(|| {
                            let mut sink = Sink::counting();
                            ctd.box_queries(queries, &scene.boxes, &mut sink);
                            sink.count
                        })
                    });
                }
                Question::Q1 => {
                    let mut out: Vec<CellRange<D>> = Vec::with_capacity(scene.q1_ids.len());
                    group.bench_function(id, |b| {
                        b.iter(|| {
                            out.clear();
                            ctd.cells_of(&scene.q1_ids, &mut out);
                            out.len()
                        })
                    });
                }
                Question::Pairs => {
                    group.bench_function(id, |b| {
                        b.iter(|| {
                            let mut sink = PairSink::counting();
                            ctd.pairs(&scene.boxes, &mut sink);
                            sink.count
                        })
                    });
                }
                Question::Move(k) => {
                    let set = &scene.moves[k];
                    let mut there = false;
                    // Criterion times the whole step; the move part alone is timed here
                    // too, per iteration, and its median recorded beside criterion's.
                    let mut move_ns: Vec<u64> = Vec::new();
                    group.bench_function(id, |b| {
                        b.iter_custom(|iters| {
                            let mut total = Duration::ZERO;
                            for _ in 0..iters {
                                let (from, to) = if there {
                                    (&set.moved, &scene.boxes)
                                } else {
                                    (&scene.boxes, &set.moved)
                                };
                                let t0 = Instant::now();
                                ctd.move_objects(&set.ids, from, to);
                                let t1 = Instant::now();
                                there = !there;
                                let mut sink = Sink::counting();
                                ctd.box_queries(&scene.queries[0], to, &mut sink);
                                black_box(sink.count);
                                let t2 = Instant::now();
                                total += t2 - t0;
                                if move_ns.len() < 1 << 20 {
                                    move_ns.push((t1 - t0).as_nanos() as u64);
                                }
                            }
                            total
                        })
                    });
                    if there {
                        ctd.move_objects(&set.ids, &set.moved, &scene.boxes);
                    }
                    if !move_ns.is_empty() {
                        let mid = move_ns.len() / 2;
                        let median = *move_ns.select_nth_unstable(mid).1;
                        move_only.push((q.group(), ctd.name(), median));
                    }
                }
            }
        }
        group.finish();
    }
    if !mode.quick && !move_only.is_empty() {
        let rows: Vec<Value> = move_only
            .iter()
            .map(|(g, who, ns)| json!({ "group": g, "contender": who, "median_ns": ns }))
            .collect();
        let record = json!({ "scene": scene.name, "move_only": rows });
        if let Err(e) = record::write_json(&format!("moves-{}", scene.name), &record) {
            println!("  could not write the move record: {e}");
        }
    }
}

/// Total answers per question of the reference, for the record.
#[derive(Debug, Default)]
struct Answers {
    totals: Vec<(String, usize)>,
}

fn mismatch(what: &str, scene: &str, reference: &str, other: &str, detail: String) -> ! {
    panic!("answer check failed on {scene}, {what}: {other} differs from {reference}: {detail}")
}

fn first_diff(a: &[Vec<u32>], b: &[Vec<u32>]) -> String {
    if a.len() != b.len() {
        return format!("{} groups against {}", b.len(), a.len());
    }
    match (0..a.len()).find(|&i| a[i] != b[i]) {
        Some(i) => format!(
            "group {i}: {} answers against {} ({:?}... against {:?}...)",
            b[i].len(),
            a[i].len(),
            &b[i][..b[i].len().min(8)],
            &a[i][..a[i].len().min(8)]
        ),
        None => "equal".into(),
    }
}

fn collect_boxes<const D: usize>(
    ctd: &mut Box<dyn Contender<D>>,
    queries: &[Aabb<D>],
    boxes: &[Aabb<D>],
) -> Vec<Vec<u32>> {
    let mut sink = Sink::collecting();
    ctd.box_queries(queries, boxes, &mut sink);
    sink.groups()
}

/// Brute force: the objects whose boxes meet `q`.
fn brute_box<const D: usize>(q: &Aabb<D>, boxes: &[Aabb<D>]) -> Vec<u32> {
    (0..boxes.len() as u32)
        .filter(|&i| boxes[i as usize].intersects(q))
        .collect()
}

/// Checks every contender's answers to every question it offers against the first
/// contender's (a BM variant), and BM's box answers and pairs against brute force.
/// Panics with the first difference.
fn check<const D: usize>(scene: &Scene<D>, cs: &mut [Box<dyn Contender<D>>]) -> Answers {
    let (reference, others) = cs.split_first_mut().expect("contenders");
    let rname = reference.name();
    let name = scene.name.as_str();
    let mut answers = Answers::default();

    // Box queries.
    for (k, queries) in scene.queries.iter().enumerate() {
        let q = Question::Box(k);
        let want = collect_boxes(reference, queries, &scene.boxes);
        for (i, query) in queries.iter().enumerate().take(32) {
            let brute = brute_box(query, &scene.boxes);
            if want[i] != brute {
                mismatch(
                    &q.group(),
                    name,
                    "brute force",
                    rname,
                    first_diff(std::slice::from_ref(&brute), std::slice::from_ref(&want[i])),
                );
            }
        }
        for other in others.iter_mut().filter(|o| o.offers(q, scene)) {
            let got = collect_boxes(other, queries, &scene.boxes);
            if got != want {
                mismatch(
                    &q.group(),
                    name,
                    rname,
                    other.name(),
                    first_diff(&want, &got),
                );
            }
        }
        answers
            .totals
            .push((q.group(), want.iter().map(Vec::len).sum()));
    }

    // Cells.
    let mut sink = Sink::collecting();
    reference.all_cells(&mut sink);
    let want = sink.groups();
    for other in others
        .iter_mut()
        .filter(|o| o.offers(Question::Cells, scene))
    {
        let mut sink = Sink::collecting();
        other.all_cells(&mut sink);
        let got = sink.groups();
        if got != want {
            mismatch("cells", name, rname, other.name(), first_diff(&want, &got));
        }
    }
    answers
        .totals
        .push(("cells".into(), want.iter().map(Vec::len).sum()));

    // Q1.
    let mut want = Vec::new();
    reference.cells_of(&scene.q1_ids, &mut want);
    for other in others.iter_mut().filter(|o| o.offers(Question::Q1, scene)) {
        let mut got = Vec::new();
        other.cells_of(&scene.q1_ids, &mut got);
        if got != want {
            let i = (0..want.len()).find(|&i| got.get(i) != Some(&want[i]));
            mismatch("q1", name, rname, other.name(), format!("first at {i:?}"));
        }
    }
    answers.totals.push((
        "q1".into(),
        want.iter().map(|r| r.cell_count() as usize).sum(),
    ));

    // Pairs.
    let mut sink = PairSink::collecting();
    reference.pairs(&scene.boxes, &mut sink);
    let want = sink.sorted();
    if scene.len() <= 20_000 {
        let b = &scene.boxes;
        let brute: Vec<(u32, u32)> = (0..b.len())
            .flat_map(|i| (i + 1..b.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| b[i].intersects(&b[j]))
            .map(|(i, j)| (i as u32, j as u32))
            .collect();
        if brute != want {
            mismatch(
                "pairs",
                name,
                "brute force",
                rname,
                format!("{} pairs against {}", want.len(), brute.len()),
            );
        }
    }
    for other in others
        .iter_mut()
        .filter(|o| o.offers(Question::Pairs, scene))
    {
        let mut sink = PairSink::collecting();
        other.pairs(&scene.boxes, &mut sink);
        let got = sink.sorted();
        if got != want {
            let extra = got.iter().find(|p| want.binary_search(p).is_err());
            let missing = want.iter().find(|p| got.binary_search(p).is_err());
            mismatch(
                "pairs",
                name,
                rname,
                other.name(),
                format!(
                    "{} pairs against {} (extra {extra:?}, missing {missing:?})",
                    got.len(),
                    want.len()
                ),
            );
        }
    }
    answers.totals.push(("pairs".into(), want.len()));

    // Moves: there and back, the small queries answered alike after each step.
    let small = &scene.queries[0];
    let before = collect_boxes(reference, small, &scene.boxes);
    for (k, set) in scene.moves.iter().enumerate() {
        let q = Question::Move(k);
        reference.move_objects(&set.ids, &scene.boxes, &set.moved);
        let after = collect_boxes(reference, small, &set.moved);
        for (i, query) in small.iter().enumerate().take(32) {
            if after[i] != brute_box(query, &set.moved) {
                mismatch(&q.group(), name, "brute force", rname, format!("query {i}"));
            }
        }
        reference.move_objects(&set.ids, &set.moved, &scene.boxes);
        if collect_boxes(reference, small, &scene.boxes) != before {
            mismatch(
                &q.group(),
                name,
                "itself before moving",
                rname,
                "after moving back".into(),
            );
        }
        for other in others.iter_mut().filter(|o| o.offers(q, scene)) {
            other.move_objects(&set.ids, &scene.boxes, &set.moved);
            let got = collect_boxes(other, small, &set.moved);
            if got != after {
                mismatch(
                    &q.group(),
                    name,
                    rname,
                    other.name(),
                    first_diff(&after, &got),
                );
            }
            other.move_objects(&set.ids, &set.moved, &scene.boxes);
            let got = collect_boxes(other, small, &scene.boxes);
            if got != before {
                mismatch(
                    &q.group(),
                    name,
                    rname,
                    other.name(),
                    format!("after moving back: {}", first_diff(&before, &got)),
                );
            }
        }
        answers
            .totals
            .push((q.group(), after.iter().map(Vec::len).sum()));
    }
    answers
}

fn bm_json(f: &BmFacts) -> Value {
    let r = &f.report;
    let formulas = PaperFormulas::of(r);
    json!({
        "masks": f.masks,
        "words_per_mask": f.words_per_mask,
        "mask_bytes": r.bm_mask_bytes,
        "live_bytes": r.bm_live_bytes,
        "summary_bytes": r.bm_summary_bytes,
        "id_map_bytes": r.bm_id_map_bytes,
        "self_reported": f.self_reported,
        "objects_per_cell": r.objects_per_cell(),
        "formula_bm": formulas.bm,
        "formula_ss": formulas.ss,
        "formula_rm": formulas.rm,
    })
}

fn scene_record<const D: usize>(
    scene: &Scene<D>,
    cs: &[Box<dyn Contender<D>>],
    built: &[Built],
    answers: &Answers,
    skipped: &[&str],
) -> Value {
    let contenders: Vec<Value> = cs
        .iter()
        .zip(built)
        .map(|(ctd, b)| {
            let offers: Vec<String> = Question::ALL
                .iter()
                .filter(|&&q| ctd.offers(q, scene))
                .map(|q| q.group())
                .collect();
            json!({
                "name": ctd.name(),
                "kind": ctd.kind().name(),
                "bytes": b.bytes,
                "self_reported_bytes": ctd.self_reported_bytes(),
                "bm": ctd.bm_facts().as_ref().map(bm_json),
                "offers": offers,
            })
        })
        .collect();
    let totals: serde_json::Map<String, Value> = answers
        .totals
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    json!({
        "scene": scene.name,
        "family": scene.family,
        "source": scene.source,
        "dims": D,
        "p": scene.len(),
        "m": scene.m,
        "cells": scene.grid.cell_count(),
        "queries_per_batch": scene.queries.iter().map(Vec::len).collect::<Vec<_>>(),
        "query_cells": QUERY_CELLS.iter().map(|q| q.1).collect::<Vec<_>>(),
        "q1_ids": scene.q1_ids.len(),
        "move_counts": scene.moves.iter().map(|m| m.ids.len()).collect::<Vec<_>>(),
        "move_shares": MOVE_SHARES.iter().map(|m| m.1).collect::<Vec<_>>(),
        "answers": totals,
        "contenders": contenders,
        "not_run": skipped,
    })
}

/// The memory-vs-M sweep on one scene: heap bytes of BM, SS and RM (measured) beside the
/// paper's formulas for each `M` of `ms`, and the build time of each at the `timed` ones.
pub fn sweep<const D: usize>(
    c: &mut Criterion,
    mode: RunMode,
    scene: &Scene<D>,
    ms: &[usize],
    timed: &[usize],
) {
    println!("memory-vs-M sweep on {}: M = {ms:?}", scene.name);
    let mut rows = Vec::new();
    for &m in ms {
        let grid = scene.regridded(m);
        let mut regridded = scene.clone();
        regridded.grid = grid;
        regridded.m = m;
        let mut row = serde_json::Map::new();
        row.insert("m".into(), json!(m));
        row.insert("cells".into(), json!(grid.cell_count()));
        let mut makers: Vec<Box<dyn Contender<D>>> = bm_variants::<D>();
        makers.truncate(1);
        makers.push(ss());
        makers.push(rm());
        for mut ctd in makers {
            if !ctd.offers(Question::Build, &regridded) {
                continue;
            }
            let ((), bytes) = heap_delta(|| drop(ctd.build(&regridded)));
            let key = ctd.name().to_lowercase();
            row.insert(format!("{key}_bytes"), json!(bytes));
            row.insert(
                format!("{key}_self_reported"),
                json!(ctd.self_reported_bytes()),
            );
            if let Some(f) = ctd.bm_facts() {
                row.insert("bm".into(), bm_json(&f));
            }
        }
        rows.push(Value::Object(row));
    }
    if !mode.quick {
        let record = json!({ "scene": scene.name, "dims": D, "p": scene.len(), "rows": rows });
        if let Err(e) = record::write_json(&format!("sweep-{}", scene.name), &record) {
            println!("  could not write the sweep record: {e}");
        }
    }

    let mut group = c.benchmark_group("build_vs_m");
    group.sampling_mode(SamplingMode::Flat);
    for &m in timed {
        let mut regridded = scene.clone();
        regridded.grid = scene.regridded(m);
        regridded.m = m;
        let mut makers = bm_variants::<D>();
        makers.push(ss());
        makers.push(rm());
        for mut ctd in makers {
            if !ctd.offers(Question::Build, &regridded) {
                continue;
            }
            let id = BenchmarkId::new(ctd.name(), format!("{}-M{m}", scene.name));
            group.bench_function(id, |b| b.iter_with_large_drop(|| ctd.build(&regridded)));
        }
    }
    group.finish();
}

/// What the run was: CPU, date, kernel backend; written once per full run.
pub fn write_run_record(mode: RunMode) {
    if mode.quick {
        return;
    }
    let record = json!({
        "cpu": record::cpu_model(),
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "unix_time": record::unix_now(),
        "backend": slicemask_simd::Dispatched::backend().name(),
        "samples": SAMPLES,
        "warm_up_s": WARM_UP.as_secs_f64(),
        "measurement_s": MEASUREMENT.as_secs_f64(),
        "args": std::env::args().skip(1).collect::<Vec<_>>(),
    });
    if let Err(e) = record::write_json("run", &record) {
        println!("could not write the run record: {e}");
    }
}
