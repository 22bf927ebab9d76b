#!/usr/bin/env bash
# Same-binary A/B timing of the filter update (docs/speed.md): the working tree's `dlkf` against
# the one at REV (default HEAD), linked into one program that times both on the `update` bench's
# record in alternating rounds (best of $ROUNDS, default 60) and prints the ratio new/base for
# Method A 6D and 9D with the default and paper settings. Identical code gives 1.000 ± 0.002;
# a change that only moves the code's layout can shift a ratio by 2–5 %.
#   scripts/ab.sh [REV]      (runs on core $AB_CORE, default 1, when taskset is available)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
rev=${1:-HEAD}
work=$(mktemp -d)
trap 'git -C "$root" worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach --quiet "$work/base" "$rev"
# two packages named dlkf in one build need different versions
sed -i 's/^version\.workspace = true/version = "0.0.0-base"/' "$work/base/crates/dlkf/Cargo.toml"
mkdir -p "$work/ab/src"
cp scripts/ab/main.rs "$work/ab/src/main.rs"
cp crates/dlkf/benches/common/mod.rs "$work/ab/src/common.rs"
cat > "$work/ab/Cargo.toml" <<TOML
[package]
name = "ab"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
dlkf = { path = "$root/crates/dlkf" }
dlkf_base = { package = "dlkf", path = "$work/base/crates/dlkf" }

[profile.release]
lto = "fat"
codegen-units = 1

[workspace]
TOML
target=${CARGO_TARGET_DIR:-$work/target}
CARGO_TARGET_DIR=$target cargo build --release --quiet --manifest-path "$work/ab/Cargo.toml"
if command -v taskset >/dev/null; then
  taskset -c "${AB_CORE:-1}" "$target/release/ab"
else
  "$target/release/ab"
fi
