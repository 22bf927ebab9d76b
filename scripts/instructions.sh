#!/usr/bin/env bash
# Instructions per Method A 9D update (f64, with the quaternion output), as in docs/speed.md:
# valgrind's callgrind counts the `update_loop` example (the `update` bench's loop) over the bench's
# record once and three times; the difference divided by the 20,000 extra updates leaves out the
# record's construction. Needs valgrind. For another instruction set, set RUSTFLAGS, e.g.
#   RUSTFLAGS="-C target-cpu=x86-64-v3" scripts/instructions.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --example update_loop -p dlkf
bin="${CARGO_TARGET_DIR:-target}/release/examples/update_loop"
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 |
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for preset in paper default; do
  one=$(count 1 "$preset")
  three=$(count 3 "$preset")
  echo "$preset: $(( (three - one) / 20000 )) instructions per 9D update"
done
