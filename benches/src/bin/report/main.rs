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

mod format;
mod load;
mod plot;
mod prose;
mod tables;

use std::path::PathBuf;

use slicemask_benches::record::criterion_home;
use slicemask_benches::scene::workspace_root;

use load::{load_extra, load_results, read_json, Extra};
use prose::Report;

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
    let Extra {
        scenes,
        sweeps,
        move_only,
    } = load_extra(&extra, since)?;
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
        results_dir: root.join("benches").join("results"),
    };
    r.write_all()?;
    std::fs::write(&out, &r.md).map_err(|e| format!("{}: {e}", out.display()))?;
    println!("wrote {} and {}", out.display(), r.plots_dir.display());
    Ok(())
}
