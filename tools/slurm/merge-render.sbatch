#!/bin/bash
# After every array task of light-array.sbatch: merges the shards (byte for byte the lightmap
# one process would have shot, the indirect parts beside them too) and renders the image.
#
# Environment (from submit.sh): ARVO, SCENE, OUT, IMAGE (an .exr or .png file name).
#SBATCH --job-name=arvo-merge
#SBATCH --cpus-per-task=8
#SBATCH --output=arvo-merge-%j.log
set -euo pipefail
shopt -s nullglob
parts=("$OUT"/shards/light.*[0-9].exr)
indirect=("$OUT"/shards/light.*.indirect.exr)
"$ARVO" merge "${parts[@]}" -o "$OUT/light.exr"
if ((${#indirect[@]})); then
    "$ARVO" merge "${indirect[@]}" -o "$OUT/light.indirect.exr"
fi
exec "$ARVO" render "$SCENE" --lightmaps "$OUT/light.exr" \
    --threads "${SLURM_CPUS_PER_TASK:-0}" -o "$OUT/$IMAGE"
