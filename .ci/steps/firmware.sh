#!/usr/bin/env bash
# Firmware: builds tests/firmware for thumbv7em-none-eabihf (release, LTO, opt-level s)
# with a panic handler that cannot link, so linking proves the binaries have no panic
# path; runs them under qemu-system-arm (mps2-an386, Cortex-M4, semihosting), checks
# every CHECK line (index answer == brute-force answer) and prints the size/stack table.
# Cost: about 2 minutes on 2 cores (two small LTO links, two qemu runs of a few seconds).
set -euo pipefail
cd "$(dirname "$0")/../.."

rustup target add thumbv7em-none-eabihf
need=()
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v arm-none-eabi-objdump >/dev/null || need+=(binutils-arm-none-eabi)
if [ ${#need[@]} -gt 0 ]; then
  apt-get install -y "${need[@]}" || { apt-get update && apt-get install -y "${need[@]}"; }
fi

cd tests/firmware
bins=(harness minimal full)
# The link is the proof: a surviving panic path is an undefined symbol.
cargo build --release --locked --bins
elf() { echo "target/thumbv7em-none-eabihf/release/$1"; }

passed=0 failed=0
for b in "${bins[@]}"; do
  out="target/$b.qemu.txt"
  rc=0
  timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -semihosting-config enable=on,target=native -kernel "$(elf "$b")" >"$out" || rc=$?
  while read -r tag name index brute; do
    if [ "$tag" != CHECK ]; then continue; fi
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

python3 measure.py $(for b in "${bins[@]}"; do elf "$b"; done)
echo "firmware: $passed passed, $failed failed"
[ "$failed" = 0 ]
