//! Writes `BENCHMARKS.md` and `benches/plots/*.svg` from criterion's results and the extra
//! records the `compare` bench leaves beside them.
//!
//! ```text
//! cargo bench -p slicemask-benches --bench compare
//! cargo run --release -p slicemask-benches --bin report [-- --criterion DIR --out FILE]
//! ```
//!
//! Times are criterion's median per iteration, divided by the operations in one iteration
//! (queries in a batch, cells, objects) where the table says "per query" and so on. Only
//! results written by the last full run (not older than its run record) are used.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use plotters::prelude::*;
use serde_json::Value;
use slicemask_benches::record::{cpu_model, criterion_home, unix_now, utc_date};
use slicemask_benches::scene::workspace_root;

/// The reference every ratio is taken against.
const REFERENCE: &str = "BM";
/// The trees whose crossover with BM is reported.
const TREES: [&str; 3] = ["rstar", "parry Bvh", "bvh"];

/// One criterion estimate, nanoseconds per iteration.
#[derive(Clone, Copy, Debug)]
struct Est {
    median: f64,
    lo: f64,
    hi: f64,
}

/// `(group, function, parameter)` → estimate.
type Results = BTreeMap<(String, String, String), Est>;

fn main() {
    if let Err(e) = run() {
        eprintln!("report: {e}");
        std::process::exit(1);
    }
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn mtime(path: &Path) -> u64 {
    std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_secs())
}

/// Every `*/new/benchmark.json` under `dir` with its `estimates.json`, not older than
/// `since` (Unix seconds).
fn load_results(dir: &Path, since: u64) -> Results {
    let mut out = Results::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.file_name().is_none_or(|n| n != "benchmark.json")
                || path
                    .parent()
                    .and_then(|p| p.file_name())
                    .is_none_or(|n| n != "new")
            {
                continue;
            }
            let estimates = path.with_file_name("estimates.json");
            if mtime(&estimates) + 5 < since {
                continue;
            }
            let (Ok(b), Ok(e)) = (read_json(&path), read_json(&estimates)) else {
                continue;
            };
            let s = |v: &Value, k: &str| v[k].as_str().unwrap_or("").to_string();
            let m = &e["median"];
            let (Some(median), Some(lo), Some(hi)) = (
                m["point_estimate"].as_f64(),
                m["confidence_interval"]["lower_bound"].as_f64(),
                m["confidence_interval"]["upper_bound"].as_f64(),
            ) else {
                continue;
            };
            out.insert(
                (s(&b, "group_id"), s(&b, "function_id"), s(&b, "value_str")),
                Est { median, lo, hi },
            );
        }
    }
    out
}

fn family_rank(f: &str) -> usize {
    ["uniform", "clustered", "sunflower", "mesh", "spd"]
        .iter()
        .position(|x| *x == f)
        .unwrap_or(9)
}

/// A scene record, with the fields the report reads often.
struct SceneRec {
    v: Value,
    name: String,
    family: String,
    p: u64,
}

impl SceneRec {
    fn contender(&self, name: &str) -> Option<&Value> {
        self.v["contenders"]
            .as_array()?
            .iter()
            .find(|c| c["name"] == name)
    }
    fn names(&self) -> Vec<String> {
        self.v["contenders"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|c| c["name"].as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    }
    fn kind(&self, name: &str) -> &str {
        self.contender(name)
            .and_then(|c| c["kind"].as_str())
            .unwrap_or("")
    }
}

/// How a group's iteration divides into operations, and what one operation is.
fn per_op(group: &str, s: &SceneRec) -> (f64, &'static str) {
    let v = &s.v;
    let n = |x: &Value| x.as_f64().unwrap_or(1.0);
    match group {
        "build" => (1.0, "per build"),
        "cells" => (n(&v["cells"]), "per cell"),
        "box_small" => (n(&v["queries_per_batch"][0]), "per query"),
        "box_medium" => (n(&v["queries_per_batch"][1]), "per query"),
        "box_large" => (n(&v["queries_per_batch"][2]), "per query"),
        "q1" => (n(&v["q1_ids"]), "per object"),
        "pairs" => (1.0, "per sweep of all pairs"),
        _ => (1.0, "per step"),
    }
}

fn fmt_ns(ns: f64) -> String {
    let (v, unit) = if ns < 1e3 {
        (ns, "ns")
    } else if ns < 1e6 {
        (ns / 1e3, "µs")
    } else if ns < 1e9 {
        (ns / 1e6, "ms")
    } else {
        (ns / 1e9, "s")
    };
    if v >= 100.0 {
        format!("{v:.0} {unit}")
    } else if v >= 10.0 {
        format!("{v:.1} {unit}")
    } else {
        format!("{v:.2} {unit}")
    }
}

fn fmt_bytes(b: f64) -> String {
    if b < 1024.0 {
        format!("{b:.0} B")
    } else if b < 1024.0 * 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else if b < 1024.0 * 1024.0 * 1024.0 {
        format!("{:.1} MiB", b / 1024.0 / 1024.0)
    } else {
        format!("{:.2} GiB", b / 1024.0 / 1024.0 / 1024.0)
    }
}

/// Whether a ratio `other / bm` says BM loses: below 1 once printed to two decimals (a
/// ratio that prints as 1.00× is a tie).
fn loses(r: f64) -> bool {
    r < 0.995
}

/// `other / bm`: above 1 BM is faster (or smaller); bold where BM loses.
fn fmt_ratio(r: f64) -> String {
    let s = if r >= 100.0 {
        format!("{r:.0}×")
    } else if r >= 10.0 {
        format!("{r:.1}×")
    } else {
        format!("{r:.2}×")
    };
    if loses(r) {
        format!("**{s}**")
    } else {
        s
    }
}

fn fmt_p(p: f64) -> String {
    if p >= 1e4 {
        format!("{:.1e}", p).replace("e", "·10^")
    } else {
        format!("{p:.0}")
    }
}

struct Report {
    results: Results,
    /// `(group, contender, scene)` → median ns of the move part of one move step.
    move_only: BTreeMap<(String, String, String), f64>,
    scenes: Vec<SceneRec>,
    sweeps: Vec<Value>,
    run: Value,
    order: Vec<String>,
    md: String,
    plots_dir: PathBuf,
}

fn run() -> Result<(), String> {
    let crit = arg("--criterion")
        .map(PathBuf::from)
        .unwrap_or_else(criterion_home);
    let root = workspace_root();
    let out = arg("--out")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("BENCHMARKS.md"));
    let plots_dir = root.join("benches").join("plots");
    let extra = crit.join("slicemask-extra");
    let run = read_json(&extra.join("run.json")).map_err(|e| {
        format!("{e}\n(run `cargo bench -p slicemask-benches --bench compare` first)")
    })?;
    let since = run["unix_time"].as_u64().unwrap_or(0);
    let results = load_results(&crit, since);
    let mut scenes = Vec::new();
    let mut sweeps = Vec::new();
    let mut move_only = BTreeMap::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&extra)
        .map_err(|e| format!("{}: {e}", extra.display()))?
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    for f in files {
        let name = f
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        if mtime(&f) + 5 < since {
            continue;
        }
        if name.starts_with("scene-") {
            let v = read_json(&f)?;
            scenes.push(SceneRec {
                name: v["scene"].as_str().unwrap_or("").to_string(),
                family: v["family"].as_str().unwrap_or("").to_string(),
                p: v["p"].as_u64().unwrap_or(0),
                v,
            });
        } else if name.starts_with("sweep-") {
            sweeps.push(read_json(&f)?);
        } else if name.starts_with("moves-") {
            let v = read_json(&f)?;
            let scene = v["scene"].as_str().unwrap_or("").to_string();
            for row in v["move_only"].as_array().into_iter().flatten() {
                if let (Some(g), Some(c), Some(ns)) = (
                    row["group"].as_str(),
                    row["contender"].as_str(),
                    row["median_ns"].as_f64(),
                ) {
                    move_only.insert((g.to_string(), c.to_string(), scene.clone()), ns);
                }
            }
        }
    }
    scenes.sort_by(|a, b| {
        (family_rank(&a.family), a.p, a.name.clone()).cmp(&(
            family_rank(&b.family),
            b.p,
            b.name.clone(),
        ))
    });
    if scenes.is_empty() {
        return Err("no scene records: run the compare bench first".into());
    }
    let mut order: Vec<String> = Vec::new();
    for s in &scenes {
        for n in s.names() {
            if !order.contains(&n) {
                order.push(n);
            }
        }
    }
    std::fs::create_dir_all(&plots_dir).map_err(|e| e.to_string())?;
    let mut r = Report {
        results,
        move_only,
        scenes,
        sweeps,
        run,
        order,
        md: String::new(),
        plots_dir,
    };
    r.write_all()?;
    std::fs::write(&out, &r.md).map_err(|e| format!("{}: {e}", out.display()))?;
    println!("wrote {} and {}", out.display(), r.plots_dir.display());
    Ok(())
}

const GROUPS: [(&str, &str); 9] = [
    ("build", "Build (from nothing, allocation included)"),
    (
        "cells",
        "Cell queries: the candidates of every cell of the grid (Q2)",
    ),
    (
        "box_small",
        "Small box queries (edge ½ cell), exact test included",
    ),
    (
        "box_medium",
        "Medium box queries (edge 2 cells), exact test included",
    ),
    (
        "box_large",
        "Large box queries (edge 8 cells), exact test included",
    ),
    ("q1", "Q1: the cells of one object"),
    (
        "pairs",
        "Self candidate pairs (broad phase), exact test included",
    ),
    (
        "move_1pct",
        "Move 1% of the objects, then run the 256 small box queries again",
    ),
    (
        "move_10pct",
        "Move 10% of the objects, then run the 256 small box queries again",
    ),
];

impl Report {
    fn est(&self, group: &str, who: &str, scene: &str) -> Option<Est> {
        self.results
            .get(&(group.to_string(), who.to_string(), scene.to_string()))
            .copied()
    }

    /// Time per operation of `who` on `scene` in `group`, in ns.
    fn per_op(&self, group: &str, who: &str, s: &SceneRec) -> Option<f64> {
        let (n, _) = per_op(group, s);
        self.est(group, who, &s.name).map(|e| e.median / n)
    }

    fn ratio(&self, group: &str, who: &str, s: &SceneRec) -> Option<f64> {
        Some(self.per_op(group, who, s)? / self.per_op(group, REFERENCE, s)?)
    }

    fn uniform(&self) -> Vec<&SceneRec> {
        self.scenes
            .iter()
            .filter(|s| s.family == "uniform")
            .collect()
    }

    fn write_all(&mut self) -> Result<(), String> {
        let cpu = self.run["cpu"]
            .as_str()
            .map(String::from)
            .or_else(cpu_model)
            .unwrap_or_else(|| "unknown CPU".into());
        let cores = self.run["cores"].as_u64().unwrap_or(0);
        let when = utc_date(self.run["unix_time"].as_u64().unwrap_or(0));
        let backend = self.run["backend"].as_str().unwrap_or("?").to_string();
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Benchmarks: BM beside SS, RM and the Rust indexes users pick today\n"
        );
        let _ = writeln!(
            md,
            "Generated by `cargo run --release -p slicemask-benches --bin report` from the \
             criterion results of `cargo bench -p slicemask-benches --bench compare`; do not \
             edit by hand.\n"
        );
        let _ = writeln!(
            md,
            "- CPU: {cpu} ({cores} logical cores); dispatched SIMD kernel: `{backend}`"
        );
        let _ = writeln!(
            md,
            "- benchmarks run: {when}; report written: {}",
            utc_date(unix_now())
        );
        let args = self.run["args"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str())
                    .filter(|x| *x != "--bench")
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default();
        let _ = writeln!(
            md,
            "- criterion: {} flat samples, {} s warm-up, {} s measurement per function{}; times \
             are medians. The machine is a shared 2-core one on which other jobs ran too: \
             compare ratios measured in the same run, not absolute times across runs.",
            self.run["samples"],
            self.run["warm_up_s"],
            self.run["measurement_s"],
            if args.is_empty() {
                String::new()
            } else {
                format!(" (command line: `{args}`)")
            }
        );
        let mut widths: Vec<f64> = self
            .results
            .values()
            .filter(|e| e.median > 0.0)
            .map(|e| (e.hi - e.lo) / 2.0 / e.median)
            .collect();
        widths.sort_by(f64::total_cmp);
        if let Some(w) = widths.get(widths.len() / 2) {
            let _ = writeln!(
                md,
                "- noise: the median of the 95% confidence half-widths of the medians is {:.1}% \
                 ({} results); ratios within about twice that of 1× are a tie.",
                100.0 * w,
                widths.len()
            );
        }
        let _ = writeln!(
            md,
            "- every answer of every index was checked against BM's in the set-up (and BM's box \
             answers and pairs against brute force), after the same exact box test on the same \
             boxes: all are equal sets, so each row compares equal work."
        );
        let _ = writeln!(
            md,
            "- ratios are *index time / BM time* (BM = the core index over `Vec` storage, scalar \
             kernel); above 1× BM is faster; **bold** below 1×: BM loses, and the last column \
             names who beats it. `BM simd` is the same index with the dispatched SIMD kernel, \
             `BM growable` is `slicemask_std::GrowableMasks`.\n"
        );
        self.md = md;
        self.targets();
        self.crossover();
        self.plots_time_vs_p()?;
        self.scene_list();
        for (group, title) in GROUPS {
            self.group_table(group, title);
        }
        self.memory_tables();
        self.sweep_section()?;
        self.notes();
        Ok(())
    }

    fn targets(&mut self) {
        let mut md =
            String::from("## Targets of issue 5\n\n| target | measured | met? |\n|---|---|---|\n");
        // Box queries vs rstar, p ≤ 4096.
        let mut worst: Option<(f64, String)> = None;
        let mut best: Option<(f64, String)> = None;
        for s in self.uniform().into_iter().filter(|s| s.p <= 4096) {
            for g in ["box_small", "box_medium", "box_large"] {
                if let Some(r) = self.ratio(g, "rstar", s) {
                    let at = format!("{g}, p = {}", s.p);
                    if worst.as_ref().is_none_or(|w| r < w.0) {
                        worst = Some((r, at.clone()));
                    }
                    if best.as_ref().is_none_or(|b| r > b.0) {
                        best = Some((r, at));
                    }
                }
            }
        }
        match (&worst, &best) {
            (Some(w), Some(b)) => {
                let _ = writeln!(
                    md,
                    "| box queries ≥ 5× faster than rstar for p ≤ 4,096 small boxes (uniform scenes, all three sizes) | rstar/BM from {} ({}) to {} ({}) | {} |",
                    fmt_ratio(w.0),
                    w.1,
                    fmt_ratio(b.0),
                    b.1,
                    if w.0 >= 5.0 { "met" } else if b.0 >= 5.0 { "**partly** (not at every size)" } else { "**missed**" }
                );
            }
            _ => {
                let _ = writeln!(
                    md,
                    "| box queries ≥ 5× faster than rstar for p ≤ 4,096 | not measured | — |"
                );
            }
        }
        // Moving 10 % of 10^4.
        if let Some(s) = self.scenes.iter().find(|s| s.name == "uniform-p10000") {
            for peer in ["rstar", "bvh"] {
                let what = if peer == "rstar" {
                    "rstar's remove + insert"
                } else {
                    "bvh's `update_shapes`"
                };
                let part = |who: &str| self.move_part("move_10pct", who, s);
                match (part(peer), part(REFERENCE)) {
                    (Some(t), Some(b)) => {
                        let r = t / b;
                        let step = self
                            .ratio("move_10pct", peer, s)
                            .map(|r| {
                                format!(
                                    "; the whole step with the 256 queries after it: {}",
                                    fmt_ratio(r)
                                )
                            })
                            .unwrap_or_default();
                        let _ = writeln!(
                            md,
                            "| moving 10% of 10^4 objects ≥ 10× faster than {what} | 1,000 moves: {peer}/BM = {} ({} against {}){step} | {} |",
                            fmt_ratio(r),
                            fmt_ns(t),
                            fmt_ns(b),
                            if r >= 10.0 { "met" } else { "**missed**" }
                        );
                    }
                    _ => {
                        let _ = writeln!(
                            md,
                            "| moving 10% of 10^4 objects vs {what} | not measured | — |"
                        );
                    }
                }
            }
        }
        // Bytes.
        let (mut ok, mut total) = (0, 0);
        let mut bad = Vec::new();
        for s in &self.scenes {
            for name in s.names() {
                let Some(c) = s.contender(&name) else {
                    continue;
                };
                let bm = &c["bm"];
                if bm.is_null() {
                    continue;
                }
                total += 1;
                let k = s.v["dims"].as_u64().unwrap_or(0);
                let m = s.v["m"].as_u64().unwrap_or(0);
                let w = bm["words_per_mask"].as_u64().unwrap_or(0);
                let exact = bm["mask_bytes"].as_u64() == Some(k * m * w * 8)
                    && bm["masks"].as_u64() == Some(k * m);
                let heap = c["bytes"].as_u64();
                let parts = bm["mask_bytes"].as_u64().unwrap_or(0)
                    + bm["live_bytes"].as_u64().unwrap_or(0)
                    + bm["summary_bytes"].as_u64().unwrap_or(0)
                    + bm["id_map_bytes"].as_u64().unwrap_or(0);
                if exact && heap == Some(parts) {
                    ok += 1;
                } else {
                    bad.push(format!("{name} on {}", s.name));
                }
            }
        }
        let _ = writeln!(
            md,
            "| BM bytes = k·M·W·8 exactly | slice masks = k·M·W·8 and measured heap = masks + live mask (W·8) for {ok} of {total} BM indexes{} | {} |\n",
            if bad.is_empty() { String::new() } else { format!(" (not: {})", bad.join(", ")) },
            if ok == total && total > 0 { "met" } else { "**missed**" }
        );
        self.md.push_str(&md);
    }

    fn crossover(&mut self) {
        let uni = self.uniform();
        if uni.len() < 2 {
            return;
        }
        let mut md = String::from(
            "## Where a tree overtakes BM on box queries (uniform scenes)\n\n\
             Ratio tree/BM per query at each p; the crossover p is where the ratio falls \
             through 1× for good (below 1× at every larger p measured), interpolated in log-log \
             between the two measured p around it.\n\n",
        );
        let _ = write!(md, "| tree | query |");
        for s in &uni {
            let _ = write!(md, " p = {} |", s.p);
        }
        let _ = writeln!(md, " crossover p |");
        let _ = writeln!(md, "|---|---|{}---|", "---|".repeat(uni.len()));
        for tree in TREES {
            for g in ["box_small", "box_medium", "box_large"] {
                let pts: Vec<(f64, f64)> = uni
                    .iter()
                    .filter_map(|s| self.ratio(g, tree, s).map(|r| (s.p as f64, r)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let _ = write!(md, "| {tree} | {g} |");
                for s in &uni {
                    match self.ratio(g, tree, s) {
                        Some(r) => {
                            let _ = write!(md, " {} |", fmt_ratio(r));
                        }
                        None => md.push_str(" — |"),
                    }
                }
                let _ = writeln!(md, " {} |", crossing(&pts));
            }
        }
        md.push('\n');
        self.md.push_str(&md);
    }

    fn scene_list(&mut self) {
        let mut md = String::from(
            "## Scenes\n\nM = round(p^(1/k)) slices per axis, so objects per cell stay about \
             constant as p grows; query edges are in cells of that grid; queries are centred on \
             random objects (fixed seeds). Real scenes are the triangle AABBs of the meshes and \
             the primitive AABBs of the SPD scenes in `../shared/data`.\n\n\
             | scene | source | k | p | M | cells | objects per cell (p·q/M^k) | hits per small / medium / large query | overlapping pairs |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
        for s in &self.scenes {
            let v = &s.v;
            let a = &v["answers"];
            let q = |k: usize, g: &str| {
                a[g].as_f64().unwrap_or(0.0) / v["queries_per_batch"][k].as_f64().unwrap_or(1.0)
            };
            let opc = s
                .contender(REFERENCE)
                .and_then(|c| c["bm"]["objects_per_cell"].as_f64())
                .unwrap_or(0.0);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {:.2} | {:.1} / {:.1} / {:.1} | {} |",
                s.name,
                v["source"].as_str().unwrap_or(""),
                v["dims"],
                s.p,
                v["m"],
                v["cells"],
                opc,
                q(0, "box_small"),
                q(1, "box_medium"),
                q(2, "box_large"),
                a["pairs"]
            );
        }
        let skipped: Vec<String> = self
            .scenes
            .iter()
            .filter_map(|s| {
                let n = s.v["not_run"].as_array()?;
                (!n.is_empty()).then(|| {
                    format!(
                        "{} ({})",
                        s.name,
                        n.iter()
                            .filter_map(|x| x.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })
            })
            .collect();
        if !skipped.is_empty() {
            let _ = writeln!(
                md,
                "\nNot built where they do not fit (RM needs `p·M^k/8` bytes; limit 64 MiB): {}.",
                skipped.join("; ")
            );
        }
        md.push('\n');
        self.md.push_str(&md);
    }

    fn group_table(&mut self, group: &str, title: &str) {
        let unit = self
            .scenes
            .first()
            .map(|s| per_op(group, s).1)
            .unwrap_or("");
        let step = if group.starts_with("move") {
            " (the moves and the 256 small queries after them)"
        } else {
            ""
        };
        let intro = format!("Time {unit}{step}, and the ratio to BM.");
        let table = self.table(&intro, |who, s| self.per_op(group, who, s));
        let Some(table) = table else { return };
        let mut md = format!("### {title}\n\n{table}");
        if group.starts_with("move") {
            let intro = "The move part of the same step alone (median of per-step timings taken \
                         inside the criterion loop), and its ratio to BM's:";
            if let Some(t) = self.table(intro, |who, s| self.move_part(group, who, s)) {
                md.push('\n');
                md.push_str(&t);
            }
        }
        if self.uniform().len() >= 2 {
            let _ = writeln!(
                md,
                "\n![{group}: time vs p](benches/plots/time_vs_p_{group}.svg)"
            );
        }
        md.push('\n');
        self.md.push_str(&md);
    }

    /// Median ns of the move part of a move step.
    fn move_part(&self, group: &str, who: &str, s: &SceneRec) -> Option<f64> {
        self.move_only
            .get(&(group.to_string(), who.to_string(), s.name.clone()))
            .copied()
    }

    /// A table of `value` (ns) per scene and contender, with ratios to BM and a column
    /// naming whoever beats BM; `None` when there is no value at all.
    fn table(&self, intro: &str, value: impl Fn(&str, &SceneRec) -> Option<f64>) -> Option<String> {
        let cols: Vec<String> = self
            .order
            .iter()
            .filter(|n| self.scenes.iter().any(|s| value(n, s).is_some()))
            .cloned()
            .collect();
        if cols.is_empty() {
            return None;
        }
        let mut md = format!("{intro}\n\n| scene |");
        for c in &cols {
            let _ = write!(md, " {c} |");
        }
        md.push_str(" BM loses to |\n|---|");
        md.push_str(&"---|".repeat(cols.len() + 1));
        md.push('\n');
        for s in &self.scenes {
            if !cols.iter().any(|c| value(c, s).is_some()) {
                continue;
            }
            let bm = value(REFERENCE, s);
            let _ = write!(md, "| {} |", s.name);
            let mut losses = Vec::new();
            for c in &cols {
                match (value(c, s), bm) {
                    (Some(t), Some(b)) if c != REFERENCE && b > 0.0 => {
                        let r = t / b;
                        let _ = write!(md, " {} ({}) |", fmt_ns(t), fmt_ratio(r));
                        if loses(r) && s.kind(c) != "bm" {
                            losses.push(format!("{c} ({:.2}× faster)", 1.0 / r));
                        }
                    }
                    (Some(t), _) => {
                        let _ = write!(md, " {} |", fmt_ns(t));
                    }
                    (None, _) => md.push_str(" — |"),
                }
            }
            if losses.is_empty() {
                md.push_str(" — |\n");
            } else {
                let _ = writeln!(md, " **{}** |", losses.join(", "));
            }
        }
        Some(md)
    }

    fn memory_tables(&mut self) {
        let mut md = String::from(
            "## Memory after build (heap bytes, measured)\n\nMeasured with a counting global \
             allocator around each build, the same way for every index. The trees keep a copy \
             of every box; BM, SS and RM do not (the exact test reads the caller's boxes, \
             `p·2·k·4` bytes, not counted for anyone). Ratio = index bytes / BM bytes.\n\n| scene |",
        );
        let cols = self.order.clone();
        for c in &cols {
            let _ = write!(md, " {c} |");
        }
        md.push_str("\n|---|");
        md.push_str(&"---|".repeat(cols.len()));
        md.push('\n');
        for s in &self.scenes {
            let bm = s
                .contender(REFERENCE)
                .and_then(|c| c["bytes"].as_f64())
                .unwrap_or(0.0);
            let _ = write!(md, "| {} |", s.name);
            for c in &cols {
                match s.contender(c).and_then(|x| x["bytes"].as_f64()) {
                    Some(b) if c != REFERENCE && bm > 0.0 => {
                        let _ = write!(md, " {} ({}) |", fmt_bytes(b), fmt_ratio(b / bm));
                    }
                    Some(b) => {
                        let _ = write!(md, " {} |", fmt_bytes(b));
                    }
                    None => md.push_str(" — |"),
                }
            }
            md.push('\n');
        }
        md.push_str(
            "\n### BM's bytes, exactly\n\n| scene | k·M masks | W = ceil(p/64) | slice masks (bytes) | k·M·W·8 | equal | live mask W·8 | measured heap | masks + live | paper's M_BM = k·M·p/8 |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for s in &self.scenes {
            let Some(c) = s.contender(REFERENCE) else {
                continue;
            };
            let bm = &c["bm"];
            let k = s.v["dims"].as_u64().unwrap_or(0);
            let m = s.v["m"].as_u64().unwrap_or(0);
            let w = bm["words_per_mask"].as_u64().unwrap_or(0);
            let mask = bm["mask_bytes"].as_u64().unwrap_or(0);
            let live = bm["live_bytes"].as_u64().unwrap_or(0);
            let heap = c["bytes"].as_u64().unwrap_or(0);
            let _ = writeln!(
                md,
                "| {} | {} | {w} | {mask} | {} | {} | {live} | {heap} | {} | {:.0} |",
                s.name,
                k * m,
                k * m * w * 8,
                if mask == k * m * w * 8 {
                    "yes"
                } else {
                    "**no**"
                },
                mask + live,
                bm["formula_bm"].as_f64().unwrap_or(0.0)
            );
        }
        md.push('\n');
        self.md.push_str(&md);
    }

    fn sweep_section(&mut self) -> Result<(), String> {
        let sweeps = self.sweeps.clone();
        for sw in &sweeps {
            let scene = sw["scene"].as_str().unwrap_or("?").to_string();
            let rows = sw["rows"].as_array().cloned().unwrap_or_default();
            let mut md = format!(
                "## Memory and build time against M ({scene})\n\nThe same boxes on grids of M \
                 slices per axis: measured heap bytes beside the paper's formulas \
                 M_SS = 4·M^k·(p·q + 2), M_RM = p·M^k/8, M_BM = k·M·p/8 (p·q: objects per cell \
                 times cells, from BM's memory report). RM is built where its rows fit in 64 MiB.\n\n\
                 | M | cells | p·q/M^k | BM measured | M_BM | SS measured | M_SS | RM measured | M_RM |\n\
                 |---|---|---|---|---|---|---|---|---|\n"
            );
            for r in &rows {
                let f = |k: &str| r["bm"][k].as_f64().unwrap_or(0.0);
                let b = |k: &str| r[k].as_f64().map(fmt_bytes).unwrap_or_else(|| "—".into());
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.2} | {} | {} | {} | {} | {} | {} |",
                    r["m"],
                    r["cells"],
                    f("objects_per_cell"),
                    b("bm_bytes"),
                    fmt_bytes(f("formula_bm")),
                    b("ss_bytes"),
                    fmt_bytes(f("formula_ss")),
                    b("rm_bytes"),
                    fmt_bytes(f("formula_rm")),
                );
            }
            // Build times.
            let params: BTreeSet<String> = self
                .results
                .keys()
                .filter(|(g, _, p)| g == "build_vs_m" && p.starts_with(&format!("{scene}-M")))
                .map(|(_, _, p)| p.clone())
                .collect();
            if !params.is_empty() {
                let mut ms: Vec<(u64, String)> = params
                    .iter()
                    .filter_map(|p| p.rsplit("-M").next()?.parse().ok().map(|m| (m, p.clone())))
                    .collect();
                ms.sort();
                let who: Vec<String> = self
                    .order
                    .iter()
                    .filter(|n| {
                        ms.iter()
                            .any(|(_, p)| self.est("build_vs_m", n, p).is_some())
                    })
                    .cloned()
                    .collect();
                md.push_str("\nBuild time against M:\n\n| M |");
                for w in &who {
                    let _ = write!(md, " {w} |");
                }
                md.push_str("\n|---|");
                md.push_str(&"---|".repeat(who.len()));
                md.push('\n');
                for (m, p) in &ms {
                    let _ = write!(md, "| {m} |");
                    let bm = self.est("build_vs_m", REFERENCE, p).map(|e| e.median);
                    for w in &who {
                        match (self.est("build_vs_m", w, p), bm) {
                            (Some(e), Some(b)) if w != REFERENCE => {
                                let _ = write!(
                                    md,
                                    " {} ({}) |",
                                    fmt_ns(e.median),
                                    fmt_ratio(e.median / b)
                                );
                            }
                            (Some(e), _) => {
                                let _ = write!(md, " {} |", fmt_ns(e.median));
                            }
                            (None, _) => md.push_str(" — |"),
                        }
                    }
                    md.push('\n');
                }
            }
            let file = format!("memory_vs_m_{scene}.svg");
            plot_memory(&self.plots_dir.join(&file), &scene, &rows)?;
            let _ = writeln!(
                md,
                "\n![memory vs M]({})\n",
                format_args!("benches/plots/{file}")
            );
            self.md.push_str(&md);
        }
        Ok(())
    }

    fn plots_time_vs_p(&mut self) -> Result<(), String> {
        let uni: Vec<&SceneRec> = self.uniform();
        if uni.len() < 2 {
            return Ok(());
        }
        for (group, title) in GROUPS {
            let mut series = Vec::new();
            for who in &self.order {
                let pts: Vec<(f64, f64)> = uni
                    .iter()
                    .filter_map(|s| self.per_op(group, who, s).map(|t| (s.p as f64, t)))
                    .collect();
                if pts.len() >= 2 {
                    series.push((who.clone(), pts));
                }
            }
            if series.is_empty() {
                continue;
            }
            let unit = per_op(group, uni[0]).1;
            let path = self.plots_dir.join(format!("time_vs_p_{group}.svg"));
            plot_lines(
                &path,
                &format!("{title}: uniform scenes"),
                "p (objects)",
                &format!("time {unit}"),
                &series,
                &[],
            )?;
        }
        Ok(())
    }

    fn notes(&mut self) {
        self.md.push_str(
            "## How to reproduce\n\n```sh\ncargo bench -p slicemask-benches --bench compare              # ~20 min on 2 cores\n\
             cargo run --release -p slicemask-benches --bin report         # this file and benches/plots/\n\
             cargo bench -p slicemask-benches --bench compare -- --test    # every bench once (CI)\n\
             SLICEMASK_SCENES=uniform,bunny cargo bench -p slicemask-benches --bench compare  # some scenes\n```\n\n\
             The real scenes are read from `$SLICEMASK_DATA` or `../shared/data` and skipped with \
             a message when absent. What each peer is asked: rstar `bulk_load`, \
             `locate_in_envelope_intersecting`, a self join with \
             `intersection_candidates_with_other_tree` (it reports each pair twice), `remove` + \
             `insert`; parry3d `Bvh::from_leaves` (binned), `intersect_aabb`, \
             `traverse_bvtt_single_tree`, `insert_or_update_partially` + `refit`; bvh \
             `Bvh::build`, `traverse_iterator`, `update_shapes`; flat_spatial `AABBGrid` \
             (`insert`, `query_broad_visitor`, `set_aabb`); broccoli `Tree::new` and \
             `find_colliding_pairs` (tree re-formed from its `TreeData` per sweep); \
             static_aabb2d_index builder and `visit_query_with_stack`. Every candidate goes \
             through the same exact box test as BM's.\n",
        );
    }
}

/// The p from which on the tree stays faster (`ratio` < 1 at every larger measured p),
/// log-log interpolated between the two measured p around the last fall through 1×; or
/// why there is none. Dips below 1× that recover are named, since noise can cause them.
fn crossing(pts: &[(f64, f64)]) -> String {
    let dips: Vec<String> = pts
        .iter()
        .filter(|&&(_, r)| loses(r))
        .map(|&(p, _)| fmt_p(p))
        .collect();
    let last = pts[pts.len() - 1];
    if !loses(last.1) {
        let mut out = format!("none up to p = {}", fmt_p(last.0));
        if !dips.is_empty() {
            let _ = write!(out, " (below 1× only at p = {})", dips.join(", "));
        }
        return out;
    }
    // The last i with ratio >= 1: the tree is faster at every p after it.
    match pts.iter().rposition(|&(_, r)| !loses(r)) {
        None => format!("below p = {} (the tree is faster already)", fmt_p(pts[0].0)),
        Some(i) => {
            let ((p0, r0), (p1, r1)) = (pts[i], pts[i + 1]);
            let t = r0.ln() / (r0.ln() - r1.ln());
            let p = (p0.ln() + t * (p1.ln() - p0.ln())).exp();
            let earlier: Vec<&String> = dips.iter().take_while(|d| **d != fmt_p(p1)).collect();
            let mut out = format!("**≈ {}**", fmt_p(p));
            if !earlier.is_empty() {
                let _ = write!(
                    out,
                    " (also below 1× at p = {})",
                    earlier
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            out
        }
    }
}

fn draw_err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// A log-log line plot: `series` solid with points, `dashed` dashed.
fn plot_lines(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
    dashed: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let all = series.iter().chain(dashed).flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        if x > 0.0 && y > 0.0 {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 >= x1 {
        x1 = x0 * 2.0;
    }
    if y0 >= y1 {
        y1 = y0 * 2.0;
    }
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 1.3..x1 * 1.3).log_scale(),
            (y0 / 1.5..y1 * 1.5).log_scale(),
        )
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .y_label_formatter(&|y| fmt_ns(*y))
        .x_label_formatter(&|x| fmt_p(*x))
        .draw()
        .map_err(draw_err)?;
    for (i, (name, pts)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(draw_err)?;
    }
    for (i, (name, pts)) in dashed.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(DashedLineSeries::new(
                pts.iter().copied(),
                6,
                4,
                color.stroke_width(1),
            ))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    root.present().map_err(draw_err)?;
    Ok(())
}

/// Memory against M: measured BM, SS, RM beside the paper's formulas (dashed).
fn plot_memory(path: &Path, scene: &str, rows: &[Value]) -> Result<(), String> {
    let pick = |k: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["m"].as_f64()?, r[k].as_f64()?)))
            .collect()
    };
    let formula = |k: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["m"].as_f64()?, r["bm"][k].as_f64()?)))
            .collect()
    };
    let measured = vec![
        ("BM measured".to_string(), pick("bm_bytes")),
        ("SS measured".to_string(), pick("ss_bytes")),
        ("RM measured".to_string(), pick("rm_bytes")),
    ];
    let formulas = vec![
        ("M_BM = k·M·p/8".to_string(), formula("formula_bm")),
        ("M_SS = 4·M^k·(pq+2)".to_string(), formula("formula_ss")),
        ("M_RM = p·M^k/8".to_string(), formula("formula_rm")),
    ];
    plot_bytes(
        path,
        &format!("Memory vs M ({scene})"),
        &measured,
        &formulas,
    )
}

fn plot_bytes(
    path: &Path,
    title: &str,
    series: &[(String, Vec<(f64, f64)>)],
    dashed: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let all = series.iter().chain(dashed).flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        if x > 0.0 && y > 0.0 {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 >= x1 || y0 >= y1 {
        return Ok(());
    }
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0 / 1.2..x1 * 1.2).log_scale(),
            (y0 / 2.0..y1 * 2.0).log_scale(),
        )
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("M (slices per axis)")
        .y_desc("bytes")
        .y_label_formatter(&|y| fmt_bytes(*y))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .draw()
        .map_err(draw_err)?;
    for (i, (name, pts)) in series.iter().enumerate() {
        if pts.is_empty() {
            continue;
        }
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(draw_err)?;
    }
    for (i, (name, pts)) in dashed.iter().enumerate() {
        if pts.is_empty() {
            continue;
        }
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(DashedLineSeries::new(
                pts.iter().copied(),
                6,
                4,
                color.stroke_width(1),
            ))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    root.present().map_err(draw_err)?;
    Ok(())
}
