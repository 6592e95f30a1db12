#!/usr/bin/env bash
# Whole-process wall time of two glint binaries on the SPD scenes, in interleaved rounds (old,
# new, old, new, ...) so that the host's drift falls on both: per scene the median of ROUNDS,
# and the sum of the medians over the six scenes. For a change that should not cost time.
# Usage: benches/compare_time.sh OLD_GLINT NEW_GLINT [ROUNDS] [SPD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
old=$(realpath "${1:?usage: compare_time.sh OLD NEW [ROUNDS] [SPD_DIR]}")
new=$(realpath "${2:?usage: compare_time.sh OLD NEW [ROUNDS] [SPD_DIR]}")
rounds=${3:-11}
spd=$(realpath "${4:-scenes/spd}")
[ -d "$spd" ] || { echo "no SPD scenes at $spd: skipped" >&2; exit 0; }
export LC_ALL=C
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
wall() {
  local t0 t1
  t0=$EPOCHREALTIME; "$@" >/dev/null 2>&1; t1=$EPOCHREALTIME
  awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.5f\n", b - a}'
}
mid() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
scenes="balls_std gears_std rings_std teapot_12 tetra_std tree_std"
for r in $(seq "$rounds"); do
  for s in $scenes; do
    wall "$old" render "$spd/$s.nff" -o "$tmp/o.png" --quiet >> "$tmp/$s.old"
    wall "$new" render "$spd/$s.nff" -o "$tmp/n.png" --quiet >> "$tmp/$s.new"
  done
done
echo "| scene | old s | new s | new / old | old spread | new spread |"
echo "|---|---|---|---|---|---|"
so=0; sn=0
for s in $scenes; do
  o=$(mid < "$tmp/$s.old"); n=$(mid < "$tmp/$s.new")
  spread() { sort -g "$1" | awk '{a[NR]=$1} END {printf "%.4f-%.4f", a[1], a[NR]}'; }
  echo "| $s | $o | $n | $(awk -v a="$o" -v b="$n" 'BEGIN {printf "%.3f", b / a}') | $(spread "$tmp/$s.old") | $(spread "$tmp/$s.new") |"
  so=$(awk -v a="$so" -v b="$o" 'BEGIN {print a + b}'); sn=$(awk -v a="$sn" -v b="$n" 'BEGIN {print a + b}')
done
echo "| sum | $so | $sn | $(awk -v a="$so" -v b="$sn" 'BEGIN {printf "%.3f", b / a}') | | |"
