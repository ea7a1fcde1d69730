#!/usr/bin/env bash
# Cross-target checks for `slicemask` (core) and `slicemask-simd`:
#   aarch64 Linux under qemu-user (NEON), wasm32-wasip1 under node's WASI with and without
#   simd128, a bare-metal thumbv7em build (no_std), clippy for every target, rustfmt.
# Idempotent: installs only what is missing. Honours CARGO_TARGET_DIR (default: target/).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
export CARGO_TARGET_DIR="$TARGET_DIR"
# simd128 changes RUSTFLAGS, which would rebuild everything in the shared directory.
SIMD128_TARGET_DIR="$TARGET_DIR-wasm-simd128"

AARCH64=aarch64-unknown-linux-gnu
WASM=wasm32-wasip1
THUMB=thumbv7em-none-eabihf
PKGS=(-p slicemask -p slicemask-simd)

step() { printf '\n==> %s\n' "$*"; }

# --- 1. tools -------------------------------------------------------------------------
step "installing missing targets and tools"
installed="$(rustup target list --installed)"
missing=()
for t in "$AARCH64" "$THUMB" "$WASM"; do
    grep -qx "$t" <<<"$installed" || missing+=("$t")
done
if ((${#missing[@]})); then
    rustup target add "${missing[@]}"
fi
for c in clippy rustfmt; do
    rustup component list --installed | grep -q "^$c" || rustup component add "$c"
done

apt_pkgs=()
command -v qemu-aarch64 >/dev/null || apt_pkgs+=(qemu-user)
command -v aarch64-linux-gnu-gcc >/dev/null || apt_pkgs+=(gcc-aarch64-linux-gnu)
command -v node >/dev/null || apt_pkgs+=(nodejs)
if ((${#apt_pkgs[@]})); then
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO=sudo
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get install -y "${apt_pkgs[@]}" ||
        { $SUDO apt-get update && $SUDO apt-get install -y "${apt_pkgs[@]}"; }
fi
node_major="$(node -p 'process.versions.node.split(".")[0]')"
if ((node_major < 20)); then
    echo "warning: node $(node --version) found; node:wasi is tested with node 20+" >&2
fi

export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
# Absolute path: cargo runs test binaries from each package's directory.
export CARGO_TARGET_WASM32_WASIP1_RUNNER="node --no-warnings $ROOT/.ci/wasi-run.mjs"

# --- 2. bare metal: the no_std part must build ------------------------------------------
step "build $THUMB (no default features)"
cargo build "${PKGS[@]}" --no-default-features --target "$THUMB"

# --- 3. aarch64 under qemu ------------------------------------------------------------
step "test $AARCH64 (qemu-user)"
cargo test "${PKGS[@]}" --target "$AARCH64"
cargo test -p slicemask-simd --target "$AARCH64" --test backends every_supported -- --nocapture
step "test $AARCH64 without std (compile-time NEON detection)"
cargo test -p slicemask-simd --no-default-features --target "$AARCH64" --test backends \
    every_supported -- --nocapture

# --- 4. wasm32-wasip1 under node, without and with simd128 ------------------------------
step "test $WASM (no simd128)"
cargo test "${PKGS[@]}" --target "$WASM"
cargo test -p slicemask-simd --target "$WASM" --test backends every_supported -- --nocapture

step "test $WASM with +simd128"
CARGO_TARGET_DIR="$SIMD128_TARGET_DIR" RUSTFLAGS="-C target-feature=+simd128" \
    cargo test "${PKGS[@]}" --target "$WASM"
CARGO_TARGET_DIR="$SIMD128_TARGET_DIR" RUSTFLAGS="-C target-feature=+simd128" \
    cargo test -p slicemask-simd --target "$WASM" --test backends every_supported -- --nocapture

# --- 5. native extras: the CPUID/XGETBV path ---------------------------------------------
step "test native without std (CPUID + XGETBV detection)"
cargo test -p slicemask-simd --no-default-features

# --- 6. lints: code behind cfg(target_arch) is only linted when built for it -------------
step "clippy"
cargo clippy "${PKGS[@]}" --target "$AARCH64" --all-targets -- -D warnings
cargo clippy "${PKGS[@]}" --target "$WASM" --all-targets -- -D warnings
CARGO_TARGET_DIR="$SIMD128_TARGET_DIR" RUSTFLAGS="-C target-feature=+simd128" \
    cargo clippy "${PKGS[@]}" --target "$WASM" --all-targets -- -D warnings
cargo clippy "${PKGS[@]}" --target "$THUMB" --no-default-features -- -D warnings
cargo clippy -p slicemask-simd --all-targets -- -D warnings
cargo clippy -p slicemask-simd --all-targets --no-default-features -- -D warnings

step "rustfmt"
cargo fmt -p slicemask-simd --check
rustfmt --check --edition 2021 benches/benches/kernels.rs

step "cross checks passed"
