/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/slicemask_simd_size_probe-74325bdeecd0e637.d: src/lib.rs Cargo.toml

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libslicemask_simd_size_probe-74325bdeecd0e637.rmeta: src/lib.rs Cargo.toml

src/lib.rs:
Cargo.toml:

# env-dep:CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
# env-dep:CLIPPY_CONF_DIR
