#!/usr/bin/env bash
# Renders every scene under scenes/ and every SPD file with two glint binaries and compares the
# EXR files byte for byte: the check that a change which should not alter images did not.
# Usage: benches/same_output.sh OLD_GLINT NEW_GLINT [SPD_DIR]
# Scenes render at 128 x 96 (the SPD files at their own 512 x 512 size, corner sampling) to keep
# the run short; the comparison is of every value either binary writes.
set -uo pipefail
cd "$(dirname "$0")/.."
old=${1:?usage: same_output.sh OLD_GLINT NEW_GLINT [SPD_DIR]}
new=${2:?usage: same_output.sh OLD_GLINT NEW_GLINT [SPD_DIR]}
spd=${3:-../shared/scenes/spd}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
same=0 differ=0 failed=0
check() { # name, then glint arguments after the scene
  local name=$1; shift
  local a="$tmp/old_$name.exr" b="$tmp/new_$name.exr"
  if ! "$old" render "$@" -o "$a" --quiet 2>/dev/null || ! "$new" render "$@" -o "$b" --quiet 2>/dev/null; then
    echo "FAILED  $name"; failed=$((failed + 1)); return
  fi
  if cmp -s "$a" "$b"; then same=$((same + 1)); else echo "DIFFER  $name"; differ=$((differ + 1)); fi
  rm -f "$a" "$b"
}
for s in scenes/*.toml scenes/*.nff scenes/models/*.obj; do
  frame=()
  grep -q '^\[animation\]' "$s" 2>/dev/null && frame=(--frame 0) # one image: the first frame
  check "$(basename "$s")" "$s" --width 128 --height 96 --aov all "${frame[@]}"
done
check default-scene --width 128 --height 96 --aov all
if [ -d "$spd" ]; then
  for s in "$spd"/*.nff; do check "spd_$(basename "$s")" "$s"; done
fi
echo "$same same, $differ differ, $failed failed"
[ "$differ" = 0 ] && [ "$failed" = 0 ]
