/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/slicemask-1b223b991ccbcdf6.d: /work/wt/simd/core/src/lib.rs /work/wt/simd/core/src/cost.rs /work/wt/simd/core/src/error.rs /work/wt/simd/core/src/geom.rs /work/wt/simd/core/src/grid.rs /work/wt/simd/core/src/index.rs /work/wt/simd/core/src/kernel.rs /work/wt/simd/core/src/layout.rs /work/wt/simd/core/src/query/mod.rs /work/wt/simd/core/src/query/cell.rs /work/wt/simd/core/src/query/cells_of.rs /work/wt/simd/core/src/query/pairs.rs /work/wt/simd/core/src/query/plan.rs /work/wt/simd/core/src/query/ray.rs /work/wt/simd/core/src/query/region.rs /work/wt/simd/core/src/ray.rs /work/wt/simd/core/src/spatial.rs /work/wt/simd/core/src/storage.rs /work/wt/simd/core/src/validate.rs

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libslicemask-1b223b991ccbcdf6.rmeta: /work/wt/simd/core/src/lib.rs /work/wt/simd/core/src/cost.rs /work/wt/simd/core/src/error.rs /work/wt/simd/core/src/geom.rs /work/wt/simd/core/src/grid.rs /work/wt/simd/core/src/index.rs /work/wt/simd/core/src/kernel.rs /work/wt/simd/core/src/layout.rs /work/wt/simd/core/src/query/mod.rs /work/wt/simd/core/src/query/cell.rs /work/wt/simd/core/src/query/cells_of.rs /work/wt/simd/core/src/query/pairs.rs /work/wt/simd/core/src/query/plan.rs /work/wt/simd/core/src/query/ray.rs /work/wt/simd/core/src/query/region.rs /work/wt/simd/core/src/ray.rs /work/wt/simd/core/src/spatial.rs /work/wt/simd/core/src/storage.rs /work/wt/simd/core/src/validate.rs

/work/wt/simd/core/src/lib.rs:
/work/wt/simd/core/src/cost.rs:
/work/wt/simd/core/src/error.rs:
/work/wt/simd/core/src/geom.rs:
/work/wt/simd/core/src/grid.rs:
/work/wt/simd/core/src/index.rs:
/work/wt/simd/core/src/kernel.rs:
/work/wt/simd/core/src/layout.rs:
/work/wt/simd/core/src/query/mod.rs:
/work/wt/simd/core/src/query/cell.rs:
/work/wt/simd/core/src/query/cells_of.rs:
/work/wt/simd/core/src/query/pairs.rs:
/work/wt/simd/core/src/query/plan.rs:
/work/wt/simd/core/src/query/ray.rs:
/work/wt/simd/core/src/query/region.rs:
/work/wt/simd/core/src/ray.rs:
/work/wt/simd/core/src/spatial.rs:
/work/wt/simd/core/src/storage.rs:
/work/wt/simd/core/src/validate.rs:
