//! Side by side: BM (fixed and growable) against SS, RM and the Rust indexes users pick
//! today (rstar, parry3d's Bvh, bvh, flat_spatial, broccoli, static_aabb2d_index), on
//! synthetic and real scenes. One criterion group per question, one function per index,
//! the scene as the parameter; every answer is checked against BM's before timing.
//!
//! ```text
//! cargo bench -p slicemask-benches --bench compare            # the full run (~20 min)
//! cargo bench -p slicemask-benches --bench compare -- --test  # every bench once (CI)
//! SLICEMASK_SCENES=uniform,bunny cargo bench -p slicemask-benches --bench compare
//! cargo run --release -p slicemask-benches --bin report       # writes BENCHMARKS.md
//! ```

use slicemask_benches::alloc::CountingAlloc;
use slicemask_benches::harness::{
    contenders_2d, contenders_3d, criterion, run_scene, sweep, write_run_record, RunMode,
};
use slicemask_benches::scene::{scenes_2d, scenes_3d, uniform, SceneFilter};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn main() {
    let mode = RunMode::from_args();
    let mut c = criterion();
    let filter = SceneFilter::from_env(mode.quick);
    write_run_record(mode);
    for scene in scenes_3d(&filter) {
        run_scene(&mut c, mode, &scene, contenders_3d());
    }
    for scene in scenes_2d(&filter) {
        run_scene(&mut c, mode, &scene, contenders_2d());
    }
    let (p, ms, timed): (usize, &[usize], &[usize]) = if mode.quick {
        (1000, &[4, 8, 16], &[8])
    } else {
        (
            10_000,
            &[4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128],
            &[8, 16, 32, 64],
        )
    };
    let sweep_scene = uniform(p);
    if filter.keeps(&sweep_scene.name) || filter.keeps("sweep") {
        sweep(&mut c, mode, &sweep_scene, ms, timed);
    }
    c.final_summary();
}
