/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/stable_deref_trait-e42e283ffded7ea0.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/stable_deref_trait-1.2.1/src/lib.rs

/work/wt/simd/simd/size-probe/target/thumbv7em-none-eabihf/release/deps/libstable_deref_trait-e42e283ffded7ea0.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/stable_deref_trait-1.2.1/src/lib.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/stable_deref_trait-1.2.1/src/lib.rs:
