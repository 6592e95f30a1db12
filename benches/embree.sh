#!/usr/bin/env bash
# glint against the Embree 3 harness: the same primitives and rays, single-ray traversal on one
# thread, primary rays (closest hit) and one shadow ray per hit (occlusion). Needs Debian's
# libembree-dev and g++; prints the ratios glint/Embree.
#   benches/embree.sh [ROUNDS]
# Each round measures the scenes one at a time, glint straight before Embree on the same rays, so
# that the host's drift (20-40% from one minute to the next on the CI kind of machine) falls on
# both alike; the table gives each figure's median over the rounds and the median of the rounds'
# own ratios.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! g++ -O3 -std=c++17 benches/embree/harness.cpp -lembree3 -o "$work/harness" 2>"$work/cc.log"; then
  echo "embree.sh: cannot build the harness (is libembree-dev installed?)" >&2
  cat "$work/cc.log" >&2
  exit 1
fi
cargo bench --bench embree_dump --no-run 2>"$work/build.log" || { cat "$work/build.log" >&2; exit 1; }
# Embree at its default ISA (the widest the CPU has: BVH8 and AVX-512 on this project's Xeons)
# against glint's default tree (8-wide where the CPU has AVX); and Embree held to SSE2 (its BVH4)
# against glint's portable 4-wide tree, the like-for-like pair.
for round in $(seq "$rounds"); do
  for name in tetra_std teapot_12 gears_std balls_std bunny grid_1m; do
    line=$(cargo bench -q --bench embree_dump -- "$work" "$name" 2>/dev/null | tail -n +2)
    [ -n "$line" ] || continue # a scene of ../shared that is not there
    read -r _ gp go _ _ gp4 go4 width <<<"$line"
    read -r ep eo < <("$work/harness" "$work/$name.rays")
    read -r ep4 eo4 < <("$work/harness" "$work/$name.rays" isa=sse2)
    echo "$name $width $gp $ep $go $eo $gp4 $ep4 $go4 $eo4" >>"$work/all.txt"
  done
done
printf "%-10s %6s %12s %12s %8s %12s %12s %8s\n" scene width glint_prim embree_prim ratio glint_shadow embree_shadow ratio
# Per scene: the median of each column over the rounds, and the median of each round's ratio.
python3 - "$work/all.txt" <<'PY'
import sys, statistics as st
rows = {}
for line in open(sys.argv[1]):
    name, width, *v = line.split()
    rows.setdefault(name, (width, []))[1].append([float(x) for x in v])
for name, (width, rs) in rows.items():
    col = lambda i: st.median(r[i] for r in rs)
    ratio = lambda a, b: st.median(r[a] / r[b] for r in rs)
    for label, k in ((name, 0), ("", 4)):
        w = width if k == 0 else "4/sse2"
        print(f"{label:<10} {w:>6} {col(k):12.2f} {col(k+1):12.2f} {ratio(k, k+1):8.2f} "
              f"{col(k+2):12.2f} {col(k+3):12.2f} {ratio(k+2, k+3):8.2f}")
PY
echo "(Mrays/s, 1 thread, 1024x1024 primary rays and one shadow ray per hit; each figure the median"
echo " over $rounds rounds of its median of 7 passes, each ratio the median of the rounds' ratios,"
echo " glint and Embree measured straight after each other on each scene; second line of each"
echo " scene: glint's 4-wide tree against Embree with isa=sse2)"
