#!/usr/bin/env bash
# Renders every picture listed in scenes/images/pictures.txt into place with the current code.
# Usage: scenes/images/render.sh   (SPD=DIR for the SPD files, default scenes/spd)
set -euo pipefail
cd "$(dirname "$0")/../.."
spd=${SPD:-scenes/spd}
cargo build --release --quiet
while read -r picture scene options; do
  case "$picture" in ''|'#'*) continue ;; esac
  case "$scene" in
    -) scene_arg=() ;;
    spd:*)
      [ -f "$spd/${scene#spd:}" ] || { echo "skipped $picture: no $spd/${scene#spd:}" >&2; continue; }
      scene_arg=("$spd/${scene#spd:}") ;;
    *) scene_arg=("$scene") ;;
  esac
  # shellcheck disable=SC2086 # the options are words
  ./target/release/glint render "${scene_arg[@]}" $options -o "scenes/images/$picture" --quiet
  echo "rendered scenes/images/$picture"
done < scenes/images/pictures.txt
