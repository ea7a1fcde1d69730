#!/usr/bin/env bash
# Firmware: builds tests/firmware for thumbv7em-none-eabihf (release, LTO, opt-level s)
# with a panic handler that cannot link, so linking proves the binaries have no panic
# path; runs them under qemu-system-arm (mps2-an386, Cortex-M4, semihosting), checks
# every CHECK line (index answer == brute-force answer) and prints the size/stack table.
# Cost: about 2 minutes on 2 cores (four small LTO links, four qemu runs of a few seconds,
# a few seconds of addr2line).
set -euo pipefail
cd "$(dirname "$0")/../.."

rustup target add thumbv7em-none-eabihf
need=()
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v arm-none-eabi-objdump >/dev/null || need+=(binutils-arm-none-eabi)
if [ ${#need[@]} -gt 0 ]; then
  apt-get install -y "${need[@]}" || { apt-get update && apt-get install -y "${need[@]}"; }
fi

# The README's firmware example is src/bin/example.rs, verbatim (so CI compiles it).
awk '/<!-- firmware-example -->/ {on = 1; next} on && /^```rust,ignore$/ {copy = 1; next}
     copy && /^```$/ {exit} copy {print}' README.md | diff - tests/firmware/src/bin/example.rs

cd tests/firmware
mkdir -p target # fresh clones have none yet; the link logs go there
bins=(harness minimal full full_owned example)
elf() { echo "target/thumbv7em-none-eabihf/release/$1"; }

passed=0 failed=0 linked=()
for b in "${bins[@]}"; do
  # The link is the proof: a surviving panic path is an undefined symbol.
  if ! cargo build --release --locked --bin "$b" 2>"target/$b.link.txt"; then
    grep -m1 "undefined symbol" "target/$b.link.txt" || tail -5 "target/$b.link.txt"
    echo "FAIL $b: does not link; the panic sites left:"
    ./locate-panics.sh "$b" || true
    failed=$((failed + 1))
    continue
  fi
  echo "PASS $b links (no panic path)"; passed=$((passed + 1)); linked+=("$b")
  # Single-precision FPU: no binary may link soft-float `f64` (the core is built without
  # its `f64` feature; issue 14 asks for `f32` arithmetic on every firmware path).
  soft=$(arm-none-eabi-nm "$(elf "$b")" | awk '{print $NF}' |
    grep -E '^(__aeabi_d[a-z0-9]*|__aeabi_[uil]*2d|__aeabi_f2d|__[a-z]*df[0-9]|__extendsfdf2|__truncdfsf2)$' || true)
  if [ -n "$soft" ]; then
    echo "FAIL $b links soft-float f64:" $soft; failed=$((failed + 1))
  else
    echo "PASS $b links no soft-float f64"; passed=$((passed + 1))
  fi
  out="target/$b.qemu.txt"
  rc=0
  timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native -kernel "$(elf "$b")" >"$out" || rc=$?
  while read -r tag name index brute; do
    if [ "$tag" != CHECK ]; then continue; fi
    # The harness is minimal's size baseline: brute force stands in for the index there,
    # so its CHECK lines compare brute force with itself and are not counted.
    if [ "$b" = harness ]; then continue; fi
    if [ "$index" = "$brute" ]; then
      echo "PASS $b $name $index"; passed=$((passed + 1))
    else
      echo "FAIL $b $name index=$index brute=$brute"; failed=$((failed + 1))
    fi
  done <"$out"
  if [ "$rc" != 0 ] || ! grep -qx DONE "$out"; then
    echo "FAIL $b: exit $rc, last lines:"; tail -5 "$out"; failed=$((failed + 1))
  fi
done

python3 measure.py $(for b in "${linked[@]}"; do elf "$b"; done)
echo
echo ".text by source (addr2line through inlining: the core's code wherever LTO put it):"
python3 attribute.py $(for b in "${linked[@]}"; do elf "$b"; done)
echo "firmware: $passed passed, $failed failed"
[ "$failed" = 0 ]
