#!/usr/bin/env bash
# Lists the call sites that still branch to a panic in each firmware binary (the ones
# that make the link check fail), by linking with the `locate-panics` feature and
# resolving every such branch, through inlining, to its source line.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --features locate-panics --bins -q
bins=("$@")
[ ${#bins[@]} -gt 0 ] || bins=(minimal full)
for b in "${bins[@]}"; do
  elf=target/thumbv7em-none-eabihf/release/$b
  [ -f "$elf" ] || continue
  echo "== $b"
  (arm-none-eabi-objdump -d -C --no-show-raw-insn "$elf" |
    grep -E $'\tb[a-z.]*\t[0-9a-f]+ <core::(panicking|slice::index|option::unwrap_failed|result::unwrap_failed|option::expect_failed|cell::panic|str::slice_error)' |
    awk '{ sub(/:$/, "", $1); print $1 }' || true) |
    while read -r addr; do
      # The innermost frame in this repository's code (not the standard library's).
      arm-none-eabi-addr2line -i -f -C -e "$elf" "0x$addr" | paste - - |
        { grep -v -E '/(rustc|rustlib|\.cargo)/' || true; } | head -1 | sed -E 's#^.*\t.*/(core|tests)/#\1/#'
    done | sort | uniq -c | sort -rn
done
