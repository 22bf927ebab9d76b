#!/usr/bin/env bash
# Instructions per f32 filter update on a Cortex-M4 emulated by QEMU's MPS2-AN386 board
# (crates/dlkf-embedded-check/src/bin/count.rs; docs/speed.md). Needs: rustup target add
# thumbv7em-none-eabihf; qemu-system-arm (Debian/Ubuntu: apt install qemu-system-arm).
#   scripts/m4-instructions.sh [PROFILE]    (release = opt-level "s", default; release-o3)
set -euo pipefail
profile=${1:-release}
cd "$(dirname "$0")/../crates/dlkf-embedded-check"
cargo build -q --locked --profile "$profile" --features qemu-count --bin count
bin="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/$profile/count"
timeout 300 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -icount shift=0 \
  -semihosting-config enable=on,target=native -kernel "$bin" </dev/null
