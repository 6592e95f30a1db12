#!/bin/bash
# One task of a Slurm job array: renders frame $SLURM_ARRAY_TASK_ID of the animated $SCENE to
# frame_<index, 4 digits>.png in the submission directory. Submit with
#   sbatch --array=0-$((FRAMES-1)) --export=ALL,SCENE=scenes/orbit.toml render-frames.sbatch
# (FRAMES: the scene's [animation] frames). A restarted task whose frame exists skips it.
#SBATCH --job-name=glint-frames
#SBATCH --cpus-per-task=1
#SBATCH --output=glint-frame-%A_%a.log
set -eu
: "${SCENE:?set SCENE to the scene file}"
GLINT=${GLINT:-glint}
exec "$GLINT" render "$SCENE" --frame auto --threads "${SLURM_CPUS_PER_TASK:-1}" \
  -o "frame_{frame:04}.png" --no-overwrite --quiet ${GLINT_ARGS:-}
