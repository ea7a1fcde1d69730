#!/usr/bin/env bash
# Builds the npm package of slicemask-wasm:
#   1. cargo build for wasm32-unknown-unknown twice: baseline and +simd128 (own target dirs,
#      since RUSTFLAGS differ), release with LTO, one codegen unit, panic=abort;
#   2. wasm-bindgen (the CLI at exactly the version Cargo.lock pins for the crate) -> ES glue;
#   3. wasm-opt -Oz (npm's binaryen, pinned) on each .wasm;
#   4. npm pack -> target/wasm-pkg/slicemask-wasm-<version>.tgz.
# Idempotent: installs only what is missing. Prints the raw and gzipped size of each .wasm.
# Usage: std-adapters/wasm/build.sh   (from anywhere; SKIP_PACK=1 stops before npm pack)
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
NPM="$HERE/npm"
TARGET=wasm32-unknown-unknown
OUT="$ROOT/target/wasm-pkg"

step() { printf '\n==> %s\n' "$*"; }
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo

# --- tools -----------------------------------------------------------------------------
step "tools"
rustup target list --installed | grep -qx "$TARGET" || rustup target add "$TARGET"

# The version Cargo.lock pins for the wasm-bindgen crate: the CLI must be the same.
BINDGEN_VERSION="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' \
    "$ROOT/Cargo.lock")"
[ -n "$BINDGEN_VERSION" ] || { echo "wasm-bindgen is not in Cargo.lock" >&2; exit 1; }
if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$BINDGEN_VERSION" ]; then
    # --locked first, as the CLI's own lockfile pins; that lockfile names a webpki-roots
    # release the registry no longer lists, so fall back to a fresh resolution of the
    # same CLI version (the CLI's output format is what must match, and it is the same).
    cargo install --locked wasm-bindgen-cli --version "$BINDGEN_VERSION" ||
        cargo install wasm-bindgen-cli --version "$BINDGEN_VERSION"
fi
echo "wasm-bindgen $(wasm-bindgen --version | awk '{print $2}') (Cargo.lock: $BINDGEN_VERSION)"

command -v npm >/dev/null || { echo "npm is needed (node 20+)" >&2; exit 1; }
# wasm-opt from npm's binaryen, pinned: Debian bookworm's binaryen 108 exports the wrong
# table as wasm-bindgen's externref table (the module then fails to start).
BINARYEN_VERSION=132.0.0
TOOLS="$ROOT/target/wasm-tools"
WASM_OPT="$TOOLS/node_modules/.bin/wasm-opt"
if [ "$("$WASM_OPT" --version 2>/dev/null | awk '{print $3}')" != "$BINARYEN_VERSION" ]; then
    mkdir -p "$TOOLS"
    npm install --no-audit --no-fund --prefix "$TOOLS" "binaryen@$BINARYEN_VERSION"
fi
echo "$("$WASM_OPT" --version)"

# --- build both variants ---------------------------------------------------------------
# Features rustc enables by default for wasm32-unknown-unknown, which wasm-opt must accept.
OPT_FEATURES=(--enable-bulk-memory --enable-sign-ext --enable-nontrapping-float-to-int
    --enable-mutable-globals --enable-multivalue --enable-reference-types)
rm -rf "$NPM/dist"
for variant in baseline simd128; do
    step "build $variant"
    target_dir="$ROOT/target-wasm-$variant"
    flags=""
    opt_extra=()
    if [ "$variant" = simd128 ]; then
        flags="-C target-feature=+simd128"
        opt_extra=(--enable-simd)
    fi
    RUSTFLAGS="$flags" \
        CARGO_PROFILE_RELEASE_OPT_LEVEL="${WASM_OPT_LEVEL:-s}" \
        CARGO_PROFILE_RELEASE_LTO=fat \
        CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
        CARGO_PROFILE_RELEASE_PANIC=abort \
        CARGO_PROFILE_RELEASE_DEBUG=0 \
        cargo build -p slicemask-wasm --release --target "$TARGET" --target-dir "$target_dir"
    dist="$NPM/dist/$variant"
    wasm-bindgen --target web --no-typescript --out-name slicemask --out-dir "$dist" \
        "$target_dir/$TARGET/release/slicemask_wasm.wasm"
    "$WASM_OPT" -Oz "${OPT_FEATURES[@]}" "${opt_extra[@]}" --strip-debug --strip-producers \
        "$dist/slicemask_bg.wasm" -o "$dist/slicemask_bg.wasm"
    raw=$(stat -c %s "$dist/slicemask_bg.wasm")
    gz=$(gzip -9 -c "$dist/slicemask_bg.wasm" | wc -c)
    echo "size $variant: $raw bytes, $gz bytes gzipped"
done

# --- pack ------------------------------------------------------------------------------
if [ "${SKIP_PACK:-0}" = 1 ]; then
    exit 0
fi
step "npm pack"
mkdir -p "$OUT"
rm -f "$OUT"/slicemask-wasm-*.tgz
(cd "$NPM" && npm pack --pack-destination "$OUT")
ls -l "$OUT"/slicemask-wasm-*.tgz
