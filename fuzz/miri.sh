#!/usr/bin/env bash
# Runs the unsafe-free core and the unsafe SIMD plumbing under Miri (undefined-behaviour
# checker), within about ten minutes on two cores.
#
#   fuzz/miri.sh            # the subset below
#   fuzz/miri.sh --all      # also the exhaustive simd/tests/backends.rs (hours under Miri)
#
# What runs, and why this subset:
# - `slicemask` (core): every unit test and doctest. The core forbids `unsafe`, so this
#   mostly checks arithmetic overflow and slice bounds on the interpreter.
# - `slicemask-simd`: `AnyKernel` and `Dispatched::force` reach every backend Miri can run
#   (the scalar choice through the dispatch table is `Dispatched::force(Backend::Scalar)`,
#   in `forced_scalar_runs_through_the_dispatch_path`; there is no feature for it).
#   Miri reports only the compile-time target features (SSE2 on x86_64), so the backends
#   run are Scalar, Portable (`wide`) and Sse2: their raw-pointer loads and stores in
#   `generic.rs`, the `Fixed`/`Dyn` source readers and the dispatch tables are all checked.
#   AVX2/AVX-512 are unavailable under Miri, so they are covered by the fuzzer instead.
#   - tests/dispatch.rs: all of it (sizes 0..=1000 words on every backend, forcing,
#     first-call detection, concurrent first calls).
#   - tests/backends.rs: the quick tests only. The others loop over ~80 lengths x 8
#     offsets x patterns x backends and take hours under Miri (`--all` runs them).
#   - the crate's doctests. Not the unit test `detect::cpuid_agrees_with_std`: it
#     executes CPUID, which Miri cannot.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal
fi
installed="$(rustup +nightly component list --installed)"
for c in miri rust-src; do
    if ! grep -q "^$c" <<<"$installed"; then
        rustup +nightly component add "$c"
    fi
done

# Miri builds into its own subdirectory of the target dir; keep it apart from normal builds.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}/miri-run"
export MIRIFLAGS="${MIRIFLAGS:-}"
start=$SECONDS
step() { printf '\n=== %s (%ds)\n' "$1" $((SECONDS - start)); }

cargo +nightly miri setup

step "core: unit tests and doctests"
cargo +nightly miri test -p slicemask

step "simd: dispatch tests (Scalar, Portable, Sse2)"
cargo +nightly miri test -p slicemask-simd --test dispatch

step "simd: quick backend tests"
if [ "${1:-}" = "--all" ]; then
    cargo +nightly miri test -p slicemask-simd --test backends
else
    cargo +nightly miri test -p slicemask-simd --test backends -- \
        and_many_any_scans_to_the_end empty_inputs_give_empty_results \
        scalar_matches_reference_too every_supported_backend_is_tested
fi

step "simd: doctests"
cargo +nightly miri test -p slicemask-simd --doc

step "done"
