#!/usr/bin/env bash
# glint against the Embree 3 harness: the same primitives and rays, single-ray traversal on one
# thread, primary rays (closest hit) and one shadow ray per hit (occlusion). Needs Debian's
# libembree-dev and g++; prints the ratios glint/Embree.
#   benches/embree.sh
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! g++ -O3 -std=c++17 benches/embree/harness.cpp -lembree3 -o "$work/harness" 2>"$work/cc.log"; then
  echo "embree.sh: cannot build the harness (is libembree-dev installed?)" >&2
  cat "$work/cc.log" >&2
  exit 1
fi
cargo bench --bench embree_dump -- "$work" > "$work/glint.txt"
printf "%-10s %12s %12s %8s %12s %12s %8s\n" scene glint_prim embree_prim ratio glint_shadow embree_shadow ratio
tail -n +2 "$work/glint.txt" | while read -r name gp go np ns; do
  read -r ep eo < <("$work/harness" "$work/$name.rays")
  printf "%-10s %12s %12s %8.2f %12s %12s %8.2f\n" "$name" "$gp" "$ep" "$(awk "BEGIN{print $gp/$ep}")" "$go" "$eo" "$(awk "BEGIN{print $go/$eo}")"
done
echo "(Mrays/s, median of 7 passes, 1 thread, 1024x1024 primary rays and one shadow ray per hit)"
