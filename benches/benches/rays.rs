//! Rays per second: BM ([`RayMasks`]), the project's SS grid with 3D-DDA and mailboxing
//! ([`GridRays`]) and the `bvh` crate (`Bvh::build` + `traverse_iterator`), on the dragon
//! at three resolutions, the bunny and the SPD scenes of `../shared/data` (each skipped with
//! a message when absent). Every method runs the same watertight exact test on the same
//! primary rays, and the set-up checks that all three find the same closest hits (object
//! and distance) before anything is timed.
//!
//! ```text
//! cargo bench -p slicemask-benches --bench rays            # table -> benches/rays-results.md, then criterion
//! cargo bench -p slicemask-benches --bench rays -- --test  # 64×64 rays, checks only (CI)
//! ```

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bvh::bvh::Bvh;
use criterion::{BenchmarkId, Criterion, Throughput};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use slicemask::query::{RayMasks, RayScratch};
use slicemask::ray::{Hit, Ray, WatertightRay};
use slicemask::Kernel;
use slicemask_benches::peers::BvhShape;
use slicemask_cli::render::{RayScene, View};
use slicemask_std::ray_grid::{GridRays, GridScratch};
use slicemask_std::scene::read_path;
use slicemask_std::{DefaultKernel, VecStorage};

/// The scenes, by path under the data folder.
const SCENES: [&str; 8] = [
    "meshes/dragon_vrip_res4.ply.gz",
    "meshes/dragon_vrip_res3.ply.gz",
    "meshes/dragon_vrip_res2.ply.gz",
    "meshes/bunny-3674.obj",
    "spd/balls_s3.nff",
    "spd/rings_s3.nff",
    "spd/tetra_s6.nff",
    "spd/gears_default.nff",
];

/// A scene with its three indexes built and its primary rays.
struct Prepared {
    name: String,
    rs: RayScene,
    bm: slicemask_std::GrowableMasks<3>,
    summary: Vec<u64>,
    ss: slicemask_std::baseline::UniformGrid<3>,
    bvh: Bvh<f32, 3>,
    shapes: Vec<BvhShape>,
    rays: Vec<Ray<3>>,
    build_ms: [f64; 3],
}

/// How a method did on one scene.
#[derive(Clone, Copy, Default)]
struct Run {
    mrays_1t: f64,
    mrays_all: f64,
    candidates: f64,
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data")
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn prepare(rel: &str, size: u32) -> Option<Prepared> {
    let path = data_dir().join(rel);
    if !path.is_file() {
        eprintln!("rays: skipping {rel}: {} not found", path.display());
        return None;
    }
    let scene = read_path(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let rs = RayScene::new(&scene.primitives, None).expect("a scene with geometry");

    let start = Instant::now();
    let bm = rs.build_bm().expect("BM build");
    let mut summary = vec![0u64; RayMasks::words_needed(bm.as_inner())];
    RayMasks::new(bm.as_inner(), &mut summary).expect("summaries");
    let bm_ms = ms(start.elapsed());

    let start = Instant::now();
    let ss = rs.build_ss().expect("SS build");
    let ss_ms = ms(start.elapsed());

    let start = Instant::now();
    let (bvh, shapes) = BvhShape::tree(&rs.boxes);
    let bvh_ms = ms(start.elapsed());

    let camera = scene
        .camera
        .unwrap_or_else(|| rs.framing_camera([size, size]));
    let view = View::new(&camera, size, size).expect("a camera");
    let rays = (0..size * size)
        .map(|i| view.ray(i % size, i / size))
        .collect();
    let name = Path::new(rel)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .trim_end_matches(".gz")
        .to_string();
    Some(Prepared {
        name,
        rs,
        bm,
        summary,
        ss,
        bvh,
        shapes,
        rays,
        build_ms: [bm_ms, ss_ms, bvh_ms],
    })
}

/// The closest hit of each method, for one ray.
struct Methods<'a> {
    p: &'a Prepared,
    bm: RayMasks<'a, 'a, 3, VecStorage, DefaultKernel>,
    ss: GridRays<'a, 3>,
}

impl Methods<'_> {
    fn bm_hit(&self, ray: &Ray<3>, scratch: &mut RayScratch<'_>) -> Option<Hit> {
        let wt = WatertightRay::new(ray);
        self.bm
            .closest_hit(ray, scratch, |id, r| self.p.rs.hit(id, r, &wt))
            .unwrap()
    }

    fn ss_hit(&self, ray: &Ray<3>, scratch: &mut GridScratch) -> Option<Hit> {
        let wt = WatertightRay::new(ray);
        self.ss
            .closest_hit(ray, scratch, |id, r| self.p.rs.hit(id, r, &wt))
            .unwrap()
    }

    fn bvh_hit(&self, ray: &Ray<3>, candidates: &mut u64) -> Option<Hit> {
        let wt = WatertightRay::new(ray);
        let query = bvh::ray::Ray::new(Point3::from(ray.origin()), Vector3::from(ray.direction()));
        let mut best = None;
        for shape in self.p.bvh.traverse_iterator(&query, &self.p.shapes) {
            *candidates += 1;
            if let Some(t) = self.p.rs.hit(shape.id, ray, &wt) {
                Hit { id: shape.id, t }.keep_closer(&mut best);
            }
        }
        best
    }
}

fn methods<'a>(p: &'a Prepared, summary: &'a mut [u64]) -> Methods<'a> {
    // The summaries were built (and timed) in `prepare`; this rebuilds them into `summary`.
    Methods {
        p,
        // The domain is the scene bounds: both walks stop there, as bvh's does.
        bm: RayMasks::new(p.bm.as_inner(), summary)
            .and_then(|r| r.with_object_bounds(*p.rs.grid.domain()))
            .expect("summaries"),
        ss: GridRays::new(&p.ss)
            .with_object_bounds(*p.rs.grid.domain())
            .expect("finite domain"),
    }
}

/// Checks that the three methods agree on every ray; returns the fraction that hit.
fn check(m: &Methods<'_>) -> f64 {
    let mut words = vec![0u64; m.bm.scratch_words()];
    let mut scratch = RayScratch::new(&mut words, &m.bm).unwrap();
    let mut ss_scratch = GridScratch::new();
    let mut hits = 0usize;
    let mut bvh_off = 0usize;
    for ray in &m.p.rays {
        let bm = m.bm_hit(ray, &mut scratch);
        let ss = m.ss_hit(ray, &mut ss_scratch);
        let bvh = m.bvh_hit(ray, &mut 0);
        assert_eq!(bm, ss, "{}: BM and SS differ on {ray:?}", m.p.name);
        if bm != bvh {
            bvh_off += 1;
        }
        hits += usize::from(bm.is_some());
    }
    assert_eq!(
        bvh_off, 0,
        "{}: bvh differs from BM on {bvh_off} rays",
        m.p.name
    );
    hits as f64 / m.p.rays.len() as f64
}

/// This thread's CPU time in seconds (Linux), so the single-thread figures do not count
/// the time other processes of a shared machine hold the core; wall time elsewhere.
fn thread_seconds(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or_else(|| wall.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median Mrays/s of `runs` single-thread passes, and of `runs` all-core passes.
fn measure(m: &Methods<'_>, runs: usize) -> [Run; 3] {
    let n = m.p.rays.len() as f64;
    let w = m.bm.scratch_words();
    let mut out = [Run::default(); 3];
    for (method, run) in out.iter_mut().enumerate() {
        let mut single = Vec::new();
        let mut all = Vec::new();
        let mut candidates = 0u64;
        for _ in 0..runs {
            candidates = 0;
            let wall = Instant::now();
            let cpu = thread_seconds(wall);
            match method {
                0 => {
                    let mut words = vec![0u64; w];
                    let mut s = RayScratch::new(&mut words, &m.bm).unwrap();
                    for ray in &m.p.rays {
                        black_box(m.bm_hit(ray, &mut s));
                    }
                    candidates = s.stats().candidates;
                }
                1 => {
                    let mut s = GridScratch::new();
                    for ray in &m.p.rays {
                        black_box(m.ss_hit(ray, &mut s));
                    }
                    candidates = s.stats().candidates;
                }
                _ => {
                    for ray in &m.p.rays {
                        black_box(m.bvh_hit(ray, &mut candidates));
                    }
                }
            }
            single.push(n / (thread_seconds(wall) - cpu) / 1e6);
            let start = Instant::now();
            match method {
                0 => m.p.rays.par_chunks(256).for_each_init(
                    || vec![0u64; w],
                    |words, chunk| {
                        let mut s = RayScratch::new(words, &m.bm).unwrap();
                        for ray in chunk {
                            black_box(m.bm_hit(ray, &mut s));
                        }
                    },
                ),
                1 => {
                    m.p.rays
                        .par_chunks(256)
                        .for_each_init(GridScratch::new, |s, chunk| {
                            for ray in chunk {
                                black_box(m.ss_hit(ray, s));
                            }
                        })
                }
                _ => m.p.rays.par_chunks(256).for_each(|chunk| {
                    let mut c = 0;
                    for ray in chunk {
                        black_box(m.bvh_hit(ray, &mut c));
                    }
                }),
            }
            all.push(n / start.elapsed().as_secs_f64() / 1e6);
        }
        *run = Run {
            mrays_1t: median(single),
            mrays_all: median(all),
            candidates: candidates as f64 / n,
        };
    }
    out
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|x| x.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn main() {
    let quick = std::env::args().any(|a| a == "--test");
    let size = if quick { 64 } else { 512 };
    let runs = if quick { 1 } else { 7 };
    let scenes: Vec<Prepared> = SCENES.iter().filter_map(|r| prepare(r, size)).collect();
    let mut table = String::new();
    let mut backend = "?";
    for p in &scenes {
        let mut summary = p.summary.clone();
        let m = methods(p, &mut summary);
        backend = Kernel::name(p.bm.as_inner().kernel());
        let hit = check(&m);
        let [bm, ss, bvh] = measure(&m, runs);
        let g = p.rs.grid.slices();
        let _ = writeln!(
            table,
            "| {} | {} | {}×{}×{} | {:.0}% | **{:.2}** | {:.2} | {:.2} | {:.2}× | {:.2}× | {:.2} / {:.2} / {:.2} | {:.1} / {:.1} / {:.1} | {:.1} / {:.1} / {:.1} |",
            p.name,
            p.rs.len(),
            g[0],
            g[1],
            g[2],
            100.0 * hit,
            bm.mrays_1t,
            ss.mrays_1t,
            bvh.mrays_1t,
            bm.mrays_1t / ss.mrays_1t,
            bm.mrays_1t / bvh.mrays_1t,
            bm.mrays_all,
            ss.mrays_all,
            bvh.mrays_all,
            p.build_ms[0],
            p.build_ms[1],
            p.build_ms[2],
            bm.candidates,
            ss.candidates,
            bvh.candidates,
        );
        eprintln!("rays: {} checked ({:.0}% hit)", p.name, 100.0 * hit);
    }
    if !quick && !scenes.is_empty() {
        let mut md = String::new();
        let _ = writeln!(md, "# Rays per second: BM vs SS (3D-DDA) vs bvh\n");
        let _ = writeln!(
            md,
            "Generated by `cargo bench -p slicemask-benches --bench rays` (benches/benches/rays.rs); \
             do not edit by hand.\n\n\
             {size}×{size} primary rays per scene from the NFF camera, or from a camera framing the \
             bounds; closest hit with the watertight ray-triangle test (ray-sphere, ray-cone for the \
             SPD scenes), the same test for every method, and every method checked to return the same \
             hits (object and distance) before timing. Single-thread figures are rays per second of the \
             thread's CPU time (the machine is shared; wall time for the all-core column). Ids in Hilbert order of the box centres; grid \
             `2·cbrt(N)` slices on the long axis, the others scaled to the bounds. Median of {runs} \
             passes. BM: `RayMasks` (packed slice sets with two summary levels, mailbox mask), kernel \
             `{backend}`; SS: `UniformGrid` + the same cell walk + ray-stamp mailboxing; bvh: \
             `bvh` 0.13 `Bvh::build` + `traverse_iterator` (every candidate tested).\n\n\
             CPU: {} ({} threads for the all-core column).\n",
            cpu_name(),
            rayon::current_num_threads()
        );
        let _ = writeln!(
            md,
            "| scene | objects | grid | hit | BM Mrays/s (1 thread) | SS | bvh | BM/SS | BM/bvh | all cores BM / SS / bvh | build ms BM / SS / bvh | candidates per ray BM / SS / bvh |"
        );
        let _ = writeln!(
            md,
            "|---|---:|---|---:|---:|---:|---:|---:|---:|---|---|---|"
        );
        md.push_str(&table);
        let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("rays-results.md");
        std::fs::write(&out, &md).expect("write rays-results.md");
        eprintln!("rays: wrote {}\n{md}", out.display());
    }

    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    for p in &scenes {
        let mut summary = p.summary.clone();
        let m = methods(p, &mut summary);
        // Every 16th ray of the image: a sample with the image's mix of hits and misses.
        let rays: Vec<Ray<3>> = p.rays.iter().step_by(16).copied().collect();
        let rays = &rays[..];
        let mut group = c.benchmark_group(format!("rays/{}", p.name));
        group.throughput(Throughput::Elements(rays.len() as u64));
        let mut words = vec![0u64; m.bm.scratch_words()];
        group.bench_function(BenchmarkId::from_parameter("BM"), |b| {
            let mut s = RayScratch::new(&mut words, &m.bm).unwrap();
            b.iter(|| {
                for ray in rays {
                    black_box(m.bm_hit(ray, &mut s));
                }
            })
        });
        group.bench_function(BenchmarkId::from_parameter("SS"), |b| {
            let mut s = GridScratch::new();
            b.iter(|| {
                for ray in rays {
                    black_box(m.ss_hit(ray, &mut s));
                }
            })
        });
        group.bench_function(BenchmarkId::from_parameter("bvh"), |b| {
            b.iter(|| {
                let mut n = 0;
                for ray in rays {
                    black_box(m.bvh_hit(ray, &mut n));
                }
            })
        });
        group.finish();
    }
    c.final_summary();
}
