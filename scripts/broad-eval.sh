#!/usr/bin/env bash
# Runs `dlkf filter --frame enu` and `dlkf eval --mask movement` over every BROAD trial in a folder
# (default: ../shared/data/broad next to the repository, else the trials shipped in
# crates/dlkf-cli/data/broad) for one configuration, and prints the per-trial table and the mean.
#   scripts/broad-eval.sh [default|paper|zhu|SETTINGS.toml] [DATA_DIR]
# BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
config="${1:-default}"
data="${2:-}"
if [ -z "$data" ]; then
  if [ -d "$root/../shared/data/broad" ]; then data="$root/../shared/data/broad"; else data="$root/crates/dlkf-cli/data/broad"; fi
fi
dlkf="${DLKF:-${CARGO_TARGET_DIR:-$root/target}/release/dlkf}"
[ -x "$dlkf" ] || (cd "$root" && cargo build --release -q -p dlkf-cli)
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
case "$config" in
  default) opts=() ;;
  paper) "$dlkf" settings --print-paper > "$out/paper.toml"; opts=(--settings "$out/paper.toml") ;;
  zhu) opts=(--method zhu) ;;
  *) opts=(--settings "$config") ;;
esac
pairs=()
for f in "$data"/*.csv.gz; do
  name="$(basename "$f" .csv.gz)"
  "$dlkf" filter --input "$f" --output "$out/$name.csv" --frame enu "${opts[@]}"
  pairs+=(--estimate "$out/$name.csv" --truth "$f")
done
"$dlkf" eval --mask movement "${pairs[@]}" "${@:3}"
