#!/usr/bin/env bash
# Publishing: the declared MSRV (1.89: AVX-512 intrinsics are stable from 1.89; 1.88 fails on
# them, 1.85 also on `is_multiple_of`) builds the library crates on x86_64, aarch64 and (core,
# simd without `std`) thumbv7em; every feature of the library crates builds alone; the core
# with all its features builds for thumbv7em (no alloc); the API docs of the library crates
# with all features build without a warning; `cargo publish --dry-run --workspace` packages
# and verifies every publishable crate.
# Cost: about 8 minutes on 2 cores on a fresh machine (cargo-hack install ~1.5 min, three
# MSRV checks ~2.5 min, feature checks ~1.5 min, docs ~1 min, publish verify ~2.5 min).
set -euo pipefail
cd "$(dirname "$0")/../.."

msrv=$(sed -n 's/^rust-version = "\(.*\)"$/\1/p' Cargo.toml)
libs=(-p slicemask -p slicemask-simd -p slicemask-std)

rustup toolchain install "$msrv" --profile minimal
rustup target add --toolchain "$msrv" aarch64-unknown-linux-gnu thumbv7em-none-eabihf
rustup target add thumbv7em-none-eabihf

# MSRV, with the lockfile as committed (no downgrade).
cargo +"$msrv" check --locked "${libs[@]}"
cargo +"$msrv" check --locked --target aarch64-unknown-linux-gnu "${libs[@]}"
cargo +"$msrv" check --locked --target thumbv7em-none-eabihf -p slicemask --all-features
cargo +"$msrv" check --locked --target thumbv7em-none-eabihf -p slicemask-simd --no-default-features

# Every feature alone (and none) for the library crates: features must be additive.
command -v cargo-hack >/dev/null || cargo install --locked cargo-hack
cargo hack check --locked --each-feature "${libs[@]}"

# The core with every feature on a microcontroller without an allocator.
cargo check --locked --target thumbv7em-none-eabihf -p slicemask --all-features
cargo check --locked --target thumbv7em-none-eabihf -p slicemask-simd --no-default-features

# Docs of everything a docs.rs build shows (all features), warnings as errors.
RUSTDOCFLAGS="-D warnings" cargo doc --locked --no-deps --all-features "${libs[@]}"

# Package and verify the publishable crates (slicemask, slicemask-simd, slicemask-std,
# slicemask-cli) against each other through cargo's temporary local registry.
# Earlier CI steps may leave generated files behind; those are shown, then allowed.
dirty=()
if [ -n "$(git status --porcelain)" ]; then
  git status --porcelain
  dirty=(--allow-dirty)
fi
# Cargo unpacks the crates of that registry under $CARGO_HOME/registry/src/-<hash of its path>/
# and reuses a copy already unpacked there: a later run in the same folder (CI clones into one
# fixed path) would verify against an earlier run's sources. Remove those copies first.
rm -rf "${CARGO_HOME:-$HOME/.cargo}"/registry/src/-*/slicemask*
cargo publish --dry-run --locked --workspace "${dirty[@]}"
