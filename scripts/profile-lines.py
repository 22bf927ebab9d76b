#!/usr/bin/env python3
"""Instructions per update by source line of the filter (docs/speed.md), from a callgrind run
with --dump-instr=yes of a binary with line tables: each executed instruction of BINARY is
attributed, through `addr2line -i` (its chain of inlined frames), to the innermost frame in
crates/dlkf/src, so that an arithmetic operator inlined from nalgebra or core counts for the
filter's line that uses it; BINARY's instructions outside the filter's source (the bench's
record, the loop) are listed by their innermost file, and calls into other objects (the
system's libm) are left out.
    profile-lines.py CALLGRIND_OUT BINARY UPDATES [TOP]
scripts/profile.sh makes CALLGRIND_OUT and BINARY and calls it."""
import collections
import re
import subprocess
import sys


def costs(path, binary):
    """Ir per instruction address of `binary` (callgrind's format with `positions: instr line`)."""
    per_address = collections.Counter()
    obj_names, current_obj = {}, None
    instr = 0
    skip_next = False
    number = re.compile(r"^(0x[0-9a-f]+|[+-]\d+|\*|\d+)$")

    def position(token, last):
        if token == "*":
            return last
        if token[0] in "+-":
            return last + int(token)
        return int(token, 0)

    with open(path) as f:
        lines = f.read().splitlines()
    if "positions: instr line" not in lines[:40]:
        sys.exit(f"{path}: not a callgrind profile made with --dump-instr=yes")
    for text in lines:
        m = re.match(r"c?ob=\((\d+)\)(?: (.*))?", text)
        if m:
            # an object's name comes with its first mention, as `ob=` or as a call's `cob=`
            if m.group(2):
                obj_names[m.group(1)] = m.group(2)
            if text.startswith("ob="):
                current_obj = obj_names.get(m.group(1))
            continue
        if text.startswith("calls="):
            skip_next = True  # the next cost line is the call's inclusive cost
            continue
        fields = text.split()
        if len(fields) < 3 or not number.match(fields[0]):
            continue
        instr = position(fields[0], instr)  # the line, fields[1], is addr2line's to find
        if skip_next:
            skip_next = False
            continue
        if current_obj == binary:
            per_address[instr] += int(fields[2])
    if not per_address:
        sys.exit(f"{path}: no instructions of {binary} (give its path as callgrind names it)")
    return per_address


def attribute(per_address, binary):
    """Ir per `file:line` (the innermost frame in crates/dlkf/src, else the innermost frame)."""
    addresses = sorted(per_address)
    # -a prints each address before its frames (innermost first)
    out = subprocess.run(
        ["addr2line", "-a", "-i", "-e", binary], input="\n".join(hex(a) for a in addresses),
        capture_output=True, text=True, check=True).stdout.splitlines()
    frames = collections.defaultdict(list)
    current = None
    for text in out:
        if text.startswith("0x"):
            current = int(text, 16)
        else:
            frames[current].append(re.sub(r" \(discriminator \d+\)", "", text))
    per_line = collections.Counter()
    for address in addresses:
        chain = frames.get(address) or ["??"]
        ours = [f for f in chain if "crates/dlkf/src/" in f]
        where = ours[0] if ours else chain[0]
        per_line[where.split("crates/dlkf/")[-1]] += per_address[address]
    return per_line


def main():
    path, binary, updates = sys.argv[1], sys.argv[2], int(sys.argv[3])
    top = int(sys.argv[4]) if len(sys.argv) > 4 else 40
    per_line = attribute(costs(path, binary), binary)
    total = sum(per_line.values())
    by_file = collections.Counter()
    for where, n in per_line.items():
        by_file[where.rsplit(":", 1)[0]] += n
    print(f"{total / updates:8.1f}  instructions per update in {binary.rsplit('/', 1)[-1]}")
    print("\nby file:")
    for where, n in by_file.most_common(15):
        print(f"{n / updates:8.1f}  {where}")
    print(f"\nby line (top {top}):")
    for where, n in per_line.most_common(top):
        print(f"{n / updates:8.1f}  {where}")


if __name__ == "__main__":
    main()
