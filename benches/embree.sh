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
# Embree at its default ISA (the widest the CPU has: BVH8 and AVX-512 on this project's Xeons)
# against glint's default tree (8-wide where the CPU has AVX); and Embree held to SSE2 (its BVH4)
# against glint's portable 4-wide tree, the like-for-like pair.
printf "%-10s %6s %12s %12s %8s %12s %12s %8s\n" scene width glint_prim embree_prim ratio glint_shadow embree_shadow ratio
ratio() { awk "BEGIN{printf \"%.2f\", $1/$2}"; }
tail -n +2 "$work/glint.txt" | while read -r name gp go np ns gp4 go4 width; do
  read -r ep eo < <("$work/harness" "$work/$name.rays")
  read -r ep4 eo4 < <("$work/harness" "$work/$name.rays" isa=sse2)
  printf "%-10s %6s %12s %12s %8s %12s %12s %8s\n" "$name" "$width" "$gp" "$ep" "$(ratio "$gp" "$ep")" "$go" "$eo" "$(ratio "$go" "$eo")"
  printf "%-10s %6s %12s %12s %8s %12s %12s %8s\n" "" "4/sse2" "$gp4" "$ep4" "$(ratio "$gp4" "$ep4")" "$go4" "$eo4" "$(ratio "$go4" "$eo4")"
done
echo "(Mrays/s, median of 7 passes, 1 thread, 1024x1024 primary rays and one shadow ray per hit;"
echo " second line of each scene: glint's 4-wide tree against Embree with isa=sse2)"
