#!/usr/bin/env bash
# Builds the Cortex-M4F check program (crates/dlkf-embedded-check) with and without the filter,
# at opt-level "s" and 3, and prints the flash the f32 dual-linear filter adds (9D, default
# settings, quaternion output). Needs: rustup target add thumbv7em-none-eabihf; GNU size.
set -euo pipefail
cd "$(dirname "$0")/../crates/dlkf-embedded-check"
out="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf" # honours CARGO_TARGET_DIR
flash() { # bytes that go to flash: vector table + code + read-only data + initialised data
  size -A "$1" | awk '$1 ~ /^\.(vector_table|text|rodata|data)$/ { s += $2 } END { print s }'
}
echo "| profile | flash with filter (B) | baseline (B) | filter adds (B) |"
echo "|---|---|---|---|"
for profile in release release-o3; do
  cargo build -q --profile "$profile"
  with=$(flash "$out/$profile/dlkf-embedded-check")
  cargo build -q --profile "$profile" --no-default-features
  base=$(flash "$out/$profile/dlkf-embedded-check")
  label=$([ "$profile" = release ] && echo 'opt-level "s"' || echo "opt-level 3")
  echo "| $label | $with | $base | $((with - base)) |"
done
