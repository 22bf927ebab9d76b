#!/usr/bin/env bash
# Instructions per Method A 9D update (f64) by source line (docs/speed.md): callgrind on the
# `update_loop` example (the `update` bench's loop) built with line tables, attributed to the
# filter's source lines by scripts/profile-lines.py. Needs valgrind, binutils' addr2line and
# python3. PRESET is paper or default; the record's construction shows up as
# benches/common/mod.rs, once for the three passes; calls into the system's libm are left out.
#   scripts/profile.sh [PRESET] [TOP]
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-paper}
CARGO_PROFILE_RELEASE_DEBUG=1 cargo build --release --quiet --example update_loop -p dlkf
bin="${CARGO_TARGET_DIR:-target}/release/examples/update_loop"
out=$(mktemp)
trap 'rm -f "$out"' EXIT
valgrind -q --tool=callgrind --dump-instr=yes --callgrind-out-file="$out" "$bin" 3 "$preset" >/dev/null
python3 scripts/profile-lines.py "$out" "$(realpath "$bin")" 30000 "${2:-40}"
