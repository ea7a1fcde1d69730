/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/slicemask_simd-f1e07f7a3fedc727.d: /work/wt/simd/simd/src/lib.rs /work/wt/simd/simd/src/arch/mod.rs /work/wt/simd/simd/src/arch/kernel_macro.rs /work/wt/simd/simd/src/arch/portable.rs /work/wt/simd/simd/src/backend.rs /work/wt/simd/simd/src/dispatch.rs /work/wt/simd/simd/src/generic.rs /work/wt/simd/simd/src/operations.rs /work/wt/simd/simd/src/table.rs /work/wt/simd/simd/src/vector.rs

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libslicemask_simd-f1e07f7a3fedc727.rmeta: /work/wt/simd/simd/src/lib.rs /work/wt/simd/simd/src/arch/mod.rs /work/wt/simd/simd/src/arch/kernel_macro.rs /work/wt/simd/simd/src/arch/portable.rs /work/wt/simd/simd/src/backend.rs /work/wt/simd/simd/src/dispatch.rs /work/wt/simd/simd/src/generic.rs /work/wt/simd/simd/src/operations.rs /work/wt/simd/simd/src/table.rs /work/wt/simd/simd/src/vector.rs

/work/wt/simd/simd/src/lib.rs:
/work/wt/simd/simd/src/arch/mod.rs:
/work/wt/simd/simd/src/arch/kernel_macro.rs:
/work/wt/simd/simd/src/arch/portable.rs:
/work/wt/simd/simd/src/backend.rs:
/work/wt/simd/simd/src/dispatch.rs:
/work/wt/simd/simd/src/generic.rs:
/work/wt/simd/simd/src/operations.rs:
/work/wt/simd/simd/src/table.rs:
/work/wt/simd/simd/src/vector.rs:
