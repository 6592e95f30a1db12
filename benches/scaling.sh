#!/usr/bin/env bash
# Thread scaling of the render phase: each SPD standard scene rendered at 1 and at 2 threads in
# interleaved pairs, the render phase read from glint's own --stats-json; per scene the median
# of each and their ratio. Usage: benches/scaling.sh [SPD_DIR] [PAIRS]
set -euo pipefail
cd "$(dirname "$0")/.."
spd=$(realpath "${1:-scenes/spd}")
pairs=${2:-9}
[ -d "$spd" ] || { echo "no SPD scenes at $spd: skipped" >&2; exit 0; }
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mid() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "| scene | 1 thread s | 2 threads s | speed-up |"
echo "|---|---|---|---|"
for s in balls_std gears_std mount_std rings_std teapot_12 tetra_std tree_std; do
  : > "$tmp/1"; : > "$tmp/2"
  for _ in $(seq "$pairs"); do
    for t in 1 2; do
      ./target/release/glint render "$spd/$s.nff" -o "$tmp/o.png" --threads $t --quiet --stats-json "$tmp/s.json"
      awk -F'[:,]' '/"render"/ {print $2}' "$tmp/s.json" >> "$tmp/$t"
    done
  done
  a=$(mid < "$tmp/1"); b=$(mid < "$tmp/2")
  echo "| $s | $a | $b | $(awk -v a="$a" -v b="$b" 'BEGIN {printf "%.2f", a / b}') |"
done
