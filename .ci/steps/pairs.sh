#!/usr/bin/env bash
# CI step of the broad phase (helper `pairs`). The property tests (tests/tests/pairs.rs)
# run in `cargo test --workspace` and the `pairs` bench in `cargo bench -p
# slicemask-benches -- --test` (one iteration, nothing written), both already in .ci/run.
# This step adds what those miss: slicemask-std without its `parallel` feature (the
# workspace build always unifies it on) must build and lint clean.
# Cost: one check of slicemask-std and its dependencies, about 1 minute on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
rustup component add clippy
cargo clippy -p slicemask-std --all-targets --no-default-features -- -D warnings
