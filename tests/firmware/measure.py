#!/usr/bin/env python3
"""Size and stack table of the firmware binaries.

Sizes come from the section headers (arm-none-eabi-size -A). Stack frames are read from
each function's prologue: registers pushed (push/stmdb: 4 bytes each, vpush: 8 bytes per
d register) plus every `sub sp` before the first branch. Usage: measure.py ELF...
"""

import re
import subprocess
import sys

FUNC = re.compile(r"^([0-9a-f]+) <(.*)>:$")
INSN = re.compile(r"^\s*[0-9a-f]+:\s+(\S+)\s*(.*)$")
REGS = re.compile(r"\{([^}]*)\}")
IMM = re.compile(r"#(\d+)")


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], capture_output=True, text=True, check=True)
    sizes = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def reg_count(text):
    m = REGS.search(text)
    if not m:
        return 0
    n = 0
    for part in m.group(1).split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(re.sub(r"\D", "", b)) - int(re.sub(r"\D", "", a)) + 1
        elif part:
            n += 1
    return n


def frames(elf):
    out = subprocess.run(
        ["arm-none-eabi-objdump", "-d", "-C", "--no-show-raw-insn", elf],
        capture_output=True, text=True, check=True,
    )
    result = {}
    name, size, open_prologue, seen = None, 0, False, 0
    for line in out.stdout.splitlines():
        m = FUNC.match(line)
        if m:
            if name is not None:
                result[name] = max(result.get(name, 0), size)
            name, size, open_prologue, seen = m.group(2), 0, True, 0
            continue
        m = INSN.match(line)
        if not m or not open_prologue:
            continue
        op, args = m.group(1), m.group(2)
        seen += 1
        if op.startswith("push") or (op.startswith("stmdb") and args.startswith("sp!")):
            size += 4 * reg_count(args)
        elif op.startswith("vpush"):
            size += 8 * reg_count(args) if "d" in args else 4 * reg_count(args)
        elif op.startswith("sub") and args.replace(" ", "").startswith("sp,"):
            imm = IMM.search(args)
            if imm:
                size += int(imm.group(1))
        elif op.startswith("b") or seen > 16:
            open_prologue = False
    if name is not None:
        result[name] = max(result.get(name, 0), size)
    return result


def short(name, width=70):
    name = re.sub(r"::h[0-9a-f]{16}$", "", name)
    return name if len(name) <= width else name[: width - 1] + "…"


def main():
    elfs = sys.argv[1:]
    names = [elf.rsplit("/", 1)[-1] for elf in elfs]
    sizes = {n: sections(e) for n, e in zip(names, elfs)}
    base = sizes.get("harness", {}).get(".text", 0)
    print("| binary | .text (B) | .text beyond the harness (B) | .rodata (B) | .data (B) | .bss (B) |")
    print("|---|---:|---:|---:|---:|---:|")
    for n in names:
        s = sizes[n]
        beyond = s.get(".text", 0) - base if n != "harness" else 0
        print(f"| {n} | {s.get('.text', 0)} | {beyond} | {s.get('.rodata', 0)} | "
              f"{s.get('.data', 0)} | {s.get('.bss', 0)} |")
    for n, elf in zip(names, elfs):
        if n == "harness":
            continue
        f = frames(elf)
        core = sorted(((k, v) for k, v in f.items() if k.startswith(("slicemask::", "<slicemask::"))),
                      key=lambda kv: -kv[1])[:6]
        rest = sorted(((k, v) for k, v in f.items() if not k.startswith(("slicemask::", "<slicemask::"))),
                      key=lambda kv: -kv[1])[:3]
        print(f"\nTop stack frames of {n} (bytes, from prologues): the core's functions, then the test program's")
        print("| frame (B) | function |")
        print("|---:|---|")
        for fn, size in core + rest:
            print(f"| {size} | `{short(fn)}` |")


if __name__ == "__main__":
    main()
