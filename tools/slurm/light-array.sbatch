#!/bin/bash
# One Slurm array task per shard of a light pass: each task shoots its disjoint range of the
# run's photon batches (`arvo light --shard slurm` reads SLURM_ARRAY_TASK_ID, _MIN and _COUNT)
# into shards/NAME.ID.exr. Submit with tools/slurm/submit.sh, which adds the merge job.
#
# Environment (from submit.sh): ARVO (the binary), SCENE, OUT (a directory), PHOTONS, SEED.
#SBATCH --job-name=arvo-light
#SBATCH --cpus-per-task=8
#SBATCH --output=arvo-light-%A_%a.log
set -euo pipefail
mkdir -p "$OUT/shards"
exec "$ARVO" light "$SCENE" --shard slurm --photons "$PHOTONS" --seed "$SEED" \
    --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet \
    -o "$OUT/shards/light.$SLURM_ARRAY_TASK_ID.exr"
