/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/safe_arch-daba33ebc9157ebf.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/naming_conventions.rs

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libsafe_arch-daba33ebc9157ebf.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/naming_conventions.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/lib.rs:
/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/safe_arch-0.7.4/src/naming_conventions.rs:
