/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/byteorder-eb10f50aa6fc2c51.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libbyteorder-eb10f50aa6fc2c51.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs:
