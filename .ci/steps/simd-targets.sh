#!/usr/bin/env bash
# slicemask-simd (and the core) without std on four small targets, clippy-clean, plus the
# microcontroller cost of `Dispatched` over `Scalar`.
#
#   thumbv6m-none-eabi           Cortex-M0: atomic load/store only, no compare-and-swap
#   riscv32imc-unknown-none-elf  no atomics extension at all (no CAS)
#   thumbv7em-none-eabihf        Cortex-M4F
#   x86_64-unknown-none          soft-float kernel target: no SSE/AVX code may exist
#
# Then builds simd/size-probe (two bare-metal binaries running every kernel operation,
# one through `Scalar`, one through `Dispatched`) for each target in release at opt-level
# s with LTO, prints their .text sizes, and fails if `Dispatched` costs more than 2 KiB.
#
# Cost: about 3-4 minutes on two cores from a cold target directory (four std-less
# builds, four clippy runs, four small LTO links); the rustup targets are ~60 MB.
# Idempotent; run from the repository root. Honours CARGO_TARGET_DIR (default target/).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
ROOT="$PWD"
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
TARGETS=(thumbv6m-none-eabi riscv32imc-unknown-none-elf thumbv7em-none-eabihf x86_64-unknown-none)
MAX_EXTRA=2048

step() { printf '\n==> %s\n' "$*"; }

step "installing missing targets and components"
installed="$(rustup target list --installed)"
missing=()
for t in "${TARGETS[@]}"; do
    grep -qx "$t" <<<"$installed" || missing+=("$t")
done
if ((${#missing[@]})); then
    rustup target add "${missing[@]}"
fi
components="$(rustup component list --installed)"
for c in clippy llvm-tools; do
    grep -q "^$c" <<<"$components" || rustup component add "$c"
done
sysroot="$(rustc --print sysroot)"
host="$(rustc -vV | sed -n 's/^host: //p')"
LLVM_SIZE="$sysroot/lib/rustlib/$host/bin/llvm-size"
[ -x "$LLVM_SIZE" ] || { echo "llvm-size not found at $LLVM_SIZE" >&2; exit 1; }

for t in "${TARGETS[@]}"; do
    step "$t: build and clippy without std"
    cargo build -p slicemask -p slicemask-simd --no-default-features --target "$t"
    cargo clippy -p slicemask -p slicemask-simd --no-default-features --target "$t" -- -D warnings
done

step "size probe: clippy"
(cd simd/size-probe &&
    CARGO_TARGET_DIR="$TARGET_DIR/size-probe" cargo clippy --release --target thumbv7em-none-eabihf -- -D warnings)

step "size probe: .text of every kernel operation through Scalar and Dispatched"
text_size() { "$LLVM_SIZE" -A "$1" | awk '$1 == ".text" { print $2 }'; }
fail=0
printf '| target | Scalar .text (B) | Dispatched .text (B) | extra (B) |\n|---|---|---|---|\n'
for t in "${TARGETS[@]}"; do
    (cd simd/size-probe &&
        CARGO_TARGET_DIR="$TARGET_DIR/size-probe" cargo build --quiet --release --target "$t")
    out="$TARGET_DIR/size-probe/$t/release"
    scalar="$(text_size "$out/scalar")"
    dispatched="$(text_size "$out/dispatched")"
    extra=$((dispatched - scalar))
    printf '| %s | %d | %d | %d |\n' "$t" "$scalar" "$dispatched" "$extra"
    if ((extra > MAX_EXTRA)); then
        echo "error: Dispatched costs $extra B over Scalar on $t (limit $MAX_EXTRA B)" >&2
        fail=1
    fi
done
exit "$fail"
