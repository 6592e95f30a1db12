#!/bin/bash
# One task of a Slurm job array: renders tile $SLURM_ARRAY_TASK_ID of $TILES of $SCENE (bands of
# whole rows, 0-based) to tile_<index>.exr in the submission directory. Submit with
#   sbatch --array=0-$((TILES-1)) --export=ALL,SCENE=...,TILES=... render-tiles.sbatch
# (scenes/farm/slurm/run.sh does that, waits, and merges). A restarted task whose tile exists
# already skips the render (--no-overwrite).
#SBATCH --job-name=glint-tiles
#SBATCH --cpus-per-task=1
#SBATCH --output=glint-tile-%A_%a.log
set -eu
: "${SCENE:?set SCENE to the scene file}"
TILES=${TILES:-8}
GLINT=${GLINT:-glint}
exec "$GLINT" render "$SCENE" --tile "auto/$TILES" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  -o "tile_${SLURM_ARRAY_TASK_ID}.exr" --no-overwrite --quiet ${GLINT_ARGS:-}
