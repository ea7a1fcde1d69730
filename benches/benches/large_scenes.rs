//! Large scenes (issue 6): box queries whose cost should not grow with p, BM variants side
//! by side with rstar in one run.
//!
//! Scene: p uniform random boxes of edge ~0.5·p^(-1/3) in the unit cube, M ≈ p^(1/3) slices
//! per axis, 2,000 query boxes of twice the object size; every query includes the exact
//! box test, and every index must return the same hits (checked before timing).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{RTree, AABB};
use slicemask::{Aabb, Grid, Layout, Options};
use slicemask_std::synthetic::{uniform_boxes, unit_domain};
use slicemask_std::GrowableMasks;

type Entry = GeomWithData<Rectangle<[f32; 3]>, u32>;

/// The BM variants compared.
const VARIANTS: [(&str, Options); 4] = [
    ("BM plain", Options::PLAIN),
    ("BM summaries", Options::PLAIN.with_summaries(true)),
    (
        "BM summaries+curve",
        Options::PLAIN.with_summaries(true).with_curve_ids(true),
    ),
    (
        "BM prefix/suffix+summaries+curve",
        Options::PLAIN
            .with_layout(Layout::PrefixSuffix)
            .with_summaries(true)
            .with_curve_ids(true),
    ),
];

fn sizes() -> Vec<usize> {
    // `--test` (CI) runs one iteration of each: keep the scenes small there.
    if std::env::args().any(|a| a == "--test") {
        vec![4096]
    } else {
        vec![4096, 16_384, 65_536, 262_144, 1_048_576]
    }
}

struct Scene {
    boxes: Vec<Aabb<3>>,
    queries: Vec<Aabb<3>>,
    grid: Grid<3>,
}

fn scene(p: usize) -> Scene {
    let edge = 0.5 * (p as f32).powf(-1.0 / 3.0);
    let m = ((p as f64).cbrt().round() as usize).max(1);
    Scene {
        boxes: uniform_boxes::<3>(p, edge, 42),
        queries: uniform_boxes::<3>(2000, 2.0 * edge, 43),
        grid: Grid::uniform(unit_domain(), m).unwrap(),
    }
}

fn rtree(boxes: &[Aabb<3>]) -> RTree<Entry> {
    let entries = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| GeomWithData::new(Rectangle::from_corners(b.lo, b.hi), i as u32))
        .collect();
    RTree::bulk_load(entries)
}

fn bm_hits(index: &GrowableMasks<3>, boxes: &[Aabb<3>], q: &Aabb<3>) -> usize {
    index
        .overlapping(q)
        .map_or(0, |c| c.exact(index.boxes_or(boxes)).count())
}

fn rstar_hits(tree: &RTree<Entry>, q: &Aabb<3>) -> usize {
    tree.locate_in_envelope_intersecting(AABB::from_corners(q.lo, q.hi))
        .count()
}

fn box_queries(c: &mut Criterion) {
    let mut group = c.benchmark_group("large/box_query_2000");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sample_size(10);
    for p in sizes() {
        let s = scene(p);
        let tree = rtree(&s.boxes);
        let want: Vec<usize> = s.queries.iter().map(|q| rstar_hits(&tree, q)).collect();
        group.throughput(Throughput::Elements(s.queries.len() as u64));
        for (name, options) in VARIANTS {
            let mut index = GrowableMasks::with_options(s.grid, p, options).unwrap();
            index.build(&s.boxes).unwrap();
            let got: Vec<usize> = s
                .queries
                .iter()
                .map(|q| bm_hits(&index, &s.boxes, q))
                .collect();
            assert_eq!(got, want, "{name} disagrees with rstar at p = {p}");
            group.bench_with_input(BenchmarkId::new(name, p), &p, |b, _| {
                b.iter(|| {
                    s.queries
                        .iter()
                        .map(|q| bm_hits(&index, &s.boxes, black_box(q)))
                        .sum::<usize>()
                })
            });
        }
        group.bench_with_input(BenchmarkId::new("rstar", p), &p, |b, _| {
            b.iter(|| {
                s.queries
                    .iter()
                    .map(|q| rstar_hits(&tree, black_box(q)))
                    .sum::<usize>()
            })
        });
    }
    group.finish();
}

fn builds(c: &mut Criterion) {
    let mut group = c.benchmark_group("large/build");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10);
    let p = *sizes().last().unwrap();
    let s = scene(p);
    for (name, options) in VARIANTS {
        group.bench_with_input(BenchmarkId::new(name, p), &p, |b, _| {
            b.iter(|| {
                let mut index = GrowableMasks::with_options(s.grid, p, options).unwrap();
                index.build(black_box(&s.boxes)).unwrap();
                index
            })
        });
    }
    group.bench_with_input(BenchmarkId::new("rstar bulk_load", p), &p, |b, _| {
        b.iter(|| rtree(black_box(&s.boxes)))
    });
    group.finish();
}

criterion_group!(benches, box_queries, builds);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if !std::env::args().any(|a| a == "--test" || a == "--list") {
        match write_report() {
            Ok(path) => println!("wrote {path}"),
            Err(e) => eprintln!("large_scenes: no report written: {e}"),
        }
    }
}

/// Criterion's median for one function, in nanoseconds per iteration.
fn median(group: &str, function: &str, p: usize) -> Option<f64> {
    let dir = slicemask_benches::record::criterion_home()
        .join(group.replace('/', "_"))
        .join(function.replace('/', "_"))
        .join(p.to_string())
        .join("new/estimates.json");
    let text = std::fs::read_to_string(dir).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// Writes `benches/large-scenes-results.md` from this run's criterion results.
fn write_report() -> Result<String, String> {
    use std::fmt::Write;
    let mut md = String::new();
    let cpu = slicemask_benches::record::cpu_model().unwrap_or_else(|| "unknown CPU".into());
    let kernel = slicemask::Kernel::name(slicemask_simd::Dispatched);
    let _ = writeln!(md, "# Large scenes: BM variants beside rstar\n");
    let _ = writeln!(
        md,
        "Generated by `cargo bench -p slicemask-benches --bench large_scenes`; do not edit by hand. \
         CPU: {cpu}; dispatched kernel `{kernel}`; {}. Medians of criterion samples; the machine is \
         shared, so read the ratios (measured side by side in one run), not the absolute times.\n",
        slicemask_benches::record::utc_date(slicemask_benches::record::unix_now())
    );
    let _ = writeln!(
        md,
        "Scene: p uniform random boxes of edge ~0.5·p^(-1/3) in the unit cube, M = round(p^(1/3)) \
         slices per axis, 2,000 query boxes of twice the object size, exact box test included; \
         every index returned the same hits as rstar before timing.\n"
    );
    let names: Vec<&str> = VARIANTS.iter().map(|(n, _)| *n).collect();
    let _ = write!(md, "| p |");
    for n in &names {
        let _ = write!(md, " {n} |");
    }
    let _ = writeln!(md, " rstar | best BM / rstar |");
    let _ = writeln!(md, "|---:|{}---:|---|", "---:|".repeat(names.len()));
    let mut crossover = None;
    for p in sizes() {
        let rstar = median("large/box_query_2000", "rstar", p).ok_or("missing rstar result")?;
        let _ = write!(md, "| {p} |");
        let mut best = f64::MAX;
        for n in &names {
            let t = median("large/box_query_2000", n, p).ok_or("missing BM result")?;
            best = best.min(t);
            let _ = write!(md, " {:.0} ns ({:.2}×) |", t / 2000.0, rstar / t);
        }
        let ratio = rstar / best;
        if ratio < 1.0 && crossover.is_none() {
            crossover = Some(p);
        }
        let verdict = if ratio >= 1.0 {
            "BM faster"
        } else {
            "**rstar faster**"
        };
        let _ = writeln!(md, " {:.0} ns | {ratio:.2}× ({verdict}) |", rstar / 2000.0);
    }
    let _ = writeln!(
        md,
        "\nTimes are per query; (×) is rstar's time over the variant's: above 1× BM is faster. {}\n",
        match crossover {
            Some(p) => format!("rstar first beats the best BM variant at p = {p}."),
            None => "The best BM variant is faster than rstar at every p measured.".into(),
        }
    );
    let p = *sizes().last().unwrap_or(&0);
    let _ = writeln!(md, "## Build at p = {p}\n\n| index | build |\n|---|---:|");
    for n in names.iter().copied().chain(["rstar bulk_load"]) {
        if let Some(t) = median("large/build", n, p) {
            let _ = writeln!(md, "| {n} | {:.0} ms |", t / 1e6);
        }
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/large-scenes-results.md");
    std::fs::write(path, md).map_err(|e| e.to_string())?;
    Ok(path.into())
}
