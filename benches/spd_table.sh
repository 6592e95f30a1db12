#!/usr/bin/env bash
# Renders each SPD standard scene under the SPD procedure (the NFF default: 512 x 512, corner
# sampling, depth 5) and prints a Markdown table of ray counts and times per phase, measured
# from glint's own --stats-json. Usage: benches/spd_table.sh [SPD_DIR] [THREADS]
set -euo pipefail
cd "$(dirname "$0")/.."
spd=${1:-../shared/scenes/spd}
threads=${2:-$(nproc)}
[ -d "$spd" ] || { echo "no SPD scenes at $spd: skipped" >&2; exit 0; }
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| scene | primitives | primary | reflected | refracted | shadow | parse s | build s | render s | write s | Mrays/s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for s in balls gears mount rings teapot tetra tree; do
  f="$spd/${s}_std.nff"
  [ "$s" = teapot ] && f="$spd/teapot_12.nff"
  ./target/release/glint render "$f" -o "$tmp/$s.png" --threads "$threads" --quiet --stats-json "$tmp/$s.json"
  python3 - "$tmp/$s.json" "$(basename "$f" .nff)" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); r = j["rays"]; t = j["seconds"]; p = j["primitives"]
prims = p["spheres"] + p["triangles"] + p["cones"]
print(f"| {sys.argv[2]} | {prims} | {r['primary']} | {r['reflected']} | {r['refracted']} | {r['shadow']} "
      f"| {t['parse']:.3f} | {t['build']:.3f} | {t['render']:.3f} | {t['write']:.3f} | {r['total'] / t['render'] / 1e6:.2f} |")
PY
done
