#!/bin/bash
# Farms a render out as a Slurm job array of N tiles, waits for it, and merges the tiles:
#   scenes/farm/slurm/run.sh SCENE N OUT.exr [extra glint render arguments]
# Run it in the directory the tiles should go to; GLINT may name the binary (default: glint).
set -eu
scene=$(realpath "$1"); tiles=$2; out=$3; shift 3
here=$(dirname "$(realpath "$0")")
glint=${GLINT:-glint}
sbatch --wait --array="0-$((tiles - 1))" \
  --export="ALL,SCENE=$scene,TILES=$tiles,GLINT=$glint,GLINT_ARGS=$*" "$here/render-tiles.sbatch"
parts=()
for i in $(seq 0 $((tiles - 1))); do parts+=("tile_$i.exr"); done
"$glint" merge "${parts[@]}" -o "$out"
