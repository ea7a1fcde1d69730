//! SPD render sweep (issue 13, flat scenes): for every scene in `../shared/data/spd`, the
//! time of `slicemask render` with its default grid (the configuration chooser's) against
//! the best `-m` of a sweep, side by side in one run.
//!
//! - `cargo bench -p slicemask-benches --bench spd_render`: writes
//!   `benches/results/spd-render.md`.
//! - `... --bench spd_render -- --test` (CI): one scene, two grids, one round, nothing
//!   written.
//!
//! Every render runs on one rayon thread (the machine is shared: one thread is the least
//! disturbed measurement) at a small image size, and its time is the whole `render::run`
//! (reading the scene, building the index, tracing primary and shadow rays, writing the
//! PNG), the minimum over rounds.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use slicemask_benches::record;
use slicemask_benches::scene::{data_dir, workspace_root};
use slicemask_cli::render::{run, LimitArgs, RenderArgs};
use slicemask_std::scene::Limits;

fn quick() -> bool {
    std::env::args().any(|a| a == "--test")
}

/// The image size of every render: small, so the sweep stays short.
const WIDTH: u32 = 160;
const HEIGHT: u32 = 120;

/// The `-m` values tried (slices on the longest axis; the others by the aspect).
fn sweep() -> &'static [u32] {
    if quick() {
        &[16]
    } else {
        &[4, 8, 16, 24, 32, 48, 64, 96, 128, 192, 256, 400]
    }
}

fn rounds() -> usize {
    if quick() {
        1
    } else {
        3
    }
}

fn limits() -> LimitArgs {
    let l = Limits::default();
    LimitArgs {
        max_line_bytes: l.max_line_bytes,
        max_primitives: l.max_primitives,
        max_vertices: l.max_vertices,
        max_face_vertices: l.max_face_vertices,
        max_decompressed_bytes: l.max_decompressed_bytes,
    }
}

/// Seconds of the fastest of [`rounds`] renders of `scene` with `slices` (None: default
/// grid), and the render's summary line.
fn render(pool: &rayon::ThreadPool, scene: &Path, slices: Option<u32>) -> (f64, String) {
    let output =
        std::env::temp_dir().join(format!("slicemask-spd-render-{}.png", std::process::id()));
    let args = RenderArgs {
        scene: Some(scene.to_path_buf()),
        output: output.clone(),
        width: Some(WIDTH),
        height: Some(HEIGHT),
        slices,
        depth: 4,
        no_shadows: false,
        limits: limits(),
    };
    let mut best = (f64::INFINITY, String::new());
    for _ in 0..rounds() {
        let start = Instant::now();
        let line = pool
            .install(|| run(&args))
            .unwrap_or_else(|e| panic!("render {}: {e}", scene.display()));
        let took = start.elapsed().as_secs_f64();
        let slow = took > 2.0;
        if took < best.0 {
            best = (took, line);
        }
        if slow {
            break; // a grid this slow is not the best one: one round is enough to say so
        }
    }
    let _ = std::fs::remove_file(&output);
    best
}

/// The grid a summary line names (`grid AxBxC`).
fn grid_of(line: &str) -> String {
    line.split("grid ")
        .nth(1)
        .and_then(|rest| rest.split([',', ' ']).next())
        .unwrap_or("?")
        .to_string()
}

struct Row {
    scene: String,
    objects: String,
    default_grid: String,
    default_s: f64,
    best_m: u32,
    best_grid: String,
    best_s: f64,
}

fn scenes(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("spd"))
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "nff"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    if quick() {
        files.truncate(1);
    }
    files
}

fn main() {
    let Some(dir) = data_dir() else {
        eprintln!("spd_render: no ../shared/data: nothing to sweep");
        return;
    };
    let files = scenes(&dir);
    if files.is_empty() {
        eprintln!("spd_render: no .nff scenes under {}/spd", dir.display());
        return;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split_whitespace().take(3).collect();
    let started = Instant::now();
    let mut rows = Vec::new();
    for file in &files {
        let name = file
            .file_stem()
            .map_or("?".into(), |s| s.to_string_lossy().into_owned());
        let (default_s, default_line) = render(&pool, file, None);
        let mut timed: Vec<(f64, u32, String)> = Vec::new();
        for &m in sweep() {
            let (s, line) = render(&pool, file, Some(m));
            eprintln!("spd_render {name} -m {m}: {s:.3} s ({})", grid_of(&line));
            timed.push((s, m, grid_of(&line)));
        }
        // On a shared machine the fastest of a dozen one-off timings is partly luck: the
        // sweep's two fastest and the default are rendered again, alternately, each
        // keeping its fastest, so both sides of the ratio get the same chances.
        timed.sort_by(|a, b| a.0.total_cmp(&b.0));
        timed.truncate(2);
        let mut default_s = default_s;
        for _ in 0..if quick() { 0 } else { 2 } {
            default_s = default_s.min(render(&pool, file, None).0);
            for t in timed.iter_mut() {
                t.0 = t.0.min(render(&pool, file, Some(t.1)).0);
            }
        }
        let best = timed
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap_or((f64::INFINITY, 0, String::new()));
        let objects = default_line
            .split(" objects")
            .next()
            .and_then(|s| s.rsplit('(').next())
            .unwrap_or("?")
            .to_string();
        eprintln!(
            "spd_render {name}: default {} {default_s:.3} s, best -m {} {:.3} s ({:.2}×)",
            grid_of(&default_line),
            best.1,
            best.0,
            default_s / best.0
        );
        rows.push(Row {
            scene: name,
            objects,
            default_grid: grid_of(&default_line),
            default_s,
            best_m: best.1,
            best_grid: best.2,
            best_s: best.0,
        });
    }
    let cpu = record::cpu_model().unwrap_or_else(|| "unknown CPU".into());
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# SPD render: default grid vs the best `-m`\n\nGenerated by `cargo bench -p \
         slicemask-benches --bench spd_render`; do not edit by hand. CPU: {cpu}; {}; load \
         average {} at the start; {:.0} s in all.\n\nEach scene of `../shared/data/spd` \
         rendered by `slicemask render` ({WIDTH}×{HEIGHT}, primary and shadow rays, one rayon \
         thread; time of the whole run: read, build, trace, write the PNG; fastest of {} \
         rounds, one when a render takes over 2 s; the sweep's two fastest and the default \
         then rendered again twice, alternately, each keeping its fastest) with its default grid (the configuration chooser's for the render's rays, \
         `Workload::render(lights)`: a camera ray a pixel and a shadow ray to each light) and with \
         each `-m` of {:?} (slices on the longest axis, the others by the aspect). Target: \
         default within 1.5× of the best.\n\n| scene | objects | default grid | default | best \
         `-m` | its grid | best | default/best |\n|---|---:|---|---:|---:|---|---:|---:|",
        record::utc_date(record::unix_now()),
        load.join(" "),
        started.elapsed().as_secs_f64(),
        rounds(),
        sweep()
    );
    for r in &rows {
        let ratio = r.default_s / r.best_s;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} s | {} | {} | {:.3} s | {}{ratio:.2}{} |",
            r.scene,
            r.objects,
            r.default_grid,
            r.default_s,
            r.best_m,
            r.best_grid,
            r.best_s,
            if ratio > 1.5 { "**" } else { "" },
            if ratio > 1.5 { "**" } else { "" }
        );
    }
    print!("{out}");
    if !quick() {
        let path = workspace_root().join("benches/results/spd-render.md");
        std::fs::write(&path, &out).expect("write benches/results/spd-render.md");
        eprintln!("wrote {}", path.display());
    }
}
