/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/scalar-1b835c7758572c04.d: src/bin/scalar.rs Cargo.toml

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libscalar-1b835c7758572c04.rmeta: src/bin/scalar.rs Cargo.toml

src/bin/scalar.rs:
Cargo.toml:

# env-dep:CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
# env-dep:CLIPPY_CONF_DIR
