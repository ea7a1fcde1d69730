/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/dispatched-d4866705e2b3e0ed.d: src/bin/dispatched.rs Cargo.toml

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libdispatched-d4866705e2b3e0ed.rmeta: src/bin/dispatched.rs Cargo.toml

src/bin/dispatched.rs:
Cargo.toml:

# env-dep:CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
# env-dep:CLIPPY_CONF_DIR
