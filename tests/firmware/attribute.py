#!/usr/bin/env python3
"""Which source the bytes of a firmware binary's .text come from.

Every instruction (and literal pool) of .text is resolved with addr2line through its
inlining chain, and its bytes go to the innermost frame that is this repository's code:
`core/src/` is the slicemask core, `tests/firmware/` the test program (scene, brute force,
checks, output). Bytes with no repository frame at all are named by their function:
soft-float `f64` (`__aeabi_d*`, `__*df*`), other compiler builtins (memcpy, 64-bit
division, ...), and the runtime (cortex-m-rt, semihosting). With LTO the core's code is
inlined into the test program's functions; this attribution follows the line table, not
the symbol, so it counts the core's code wherever it was inlined.

Usage: attribute.py ELF...  (prints one markdown table row per binary, after a header)
"""

import re
import subprocess
import sys

INSN = re.compile(r"^\s*([0-9a-f]+):")
FUNC = re.compile(r"^([0-9a-f]+) <(.*)>:$")
FLOAT = re.compile(r"^(__aeabi_[dfl]|__aeabi_ui2d|__aeabi_i2d|__aeabi_ul2d|__aeabi_l2d|__(add|sub|mul|div)df3|__(eq|ne|lt|le|gt|ge|un)df2|__extendsfdf2|__truncdfsf2|__fix.*df|__float.*df|compiler_builtins::float::)")
COLUMNS = ["slicemask core", "test program", "soft-float f64", "other builtins", "runtime"]


def text_range(elf):
    out = subprocess.run(["arm-none-eabi-objdump", "-h", elf], capture_output=True, text=True, check=True)
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[1] == ".text":
            size, start = int(parts[2], 16), int(parts[3], 16)
            return start, start + size
    raise SystemExit(f"{elf}: no .text")


def instructions(elf):
    """(address, function) for every disassembled item of .text, in order."""
    out = subprocess.run(["arm-none-eabi-objdump", "-d", "-C", "--no-show-raw-insn", "-j", ".text", elf],
                         capture_output=True, text=True, check=True)
    fn = ""
    items = []
    for line in out.stdout.splitlines():
        m = FUNC.match(line)
        if m:
            fn = m.group(2)
            continue
        m = INSN.match(line)
        if m:
            items.append((int(m.group(1), 16), fn))
    return items


def frames(elf, addresses):
    """The inlining chain (innermost first) of each address."""
    query = "\n".join(f"0x{a:x}" for a in addresses) + "\n"
    out = subprocess.run(["arm-none-eabi-addr2line", "-i", "-a", "-e", elf], input=query,
                         capture_output=True, text=True, check=True)
    chains, current = [], None
    for line in out.stdout.splitlines():
        if line.startswith("0x"):
            if current is not None:
                chains.append(current)
            current = []
        elif current is not None:
            current.append(line)
    if current is not None:
        chains.append(current)
    return chains


def ours(path):
    if "/rustc/" in path or "/.cargo/" in path or "/library/" in path or "/rustlib/" in path:
        return None
    if "/core/src/" in path:
        return "slicemask core"
    if "/tests/firmware/" in path:
        return "test program"
    return None


def classify(chain, function):
    for path in chain:
        kind = ours(path)
        if kind:
            return kind
    if FLOAT.match(function):
        return "soft-float f64"
    if function.startswith(("compiler_builtins", "__aeabi", "__udiv", "__div", "__mod", "__umod")):
        return "other builtins"
    return "runtime"


def attribute(elf):
    start, end = text_range(elf)
    items = [(a, f) for a, f in instructions(elf) if start <= a < end]
    chains = frames(elf, [a for a, _ in items])
    sizes = {c: 0 for c in COLUMNS}
    for i, ((address, function), chain) in enumerate(zip(items, chains)):
        following = items[i + 1][0] if i + 1 < len(items) else end
        sizes[classify(chain, function)] += following - address
    return sizes, end - start


def main():
    print("| binary | .text (B) | " + " | ".join(f"{c} (B)" for c in COLUMNS) + " |")
    print("|---|---:|" + "---:|" * len(COLUMNS))
    for elf in sys.argv[1:]:
        sizes, total = attribute(elf)
        name = elf.rsplit("/", 1)[-1]
        print(f"| {name} | {total} | " + " | ".join(str(sizes[c]) for c in COLUMNS) + " |")


if __name__ == "__main__":
    main()
