#!/bin/bash
# Submits a light pass as a Slurm job array of SHARDS tasks and a merge-and-render job that
# runs once all of them have succeeded:
#
#   tools/slurm/submit.sh SCENE.toml OUT_DIR SHARDS PHOTONS [SEED [IMAGE]]
#
# ARVO may name the binary (default: arvo on PATH). Extra sbatch options (partition, time,
# account) go in SBATCH_ARGS, e.g. SBATCH_ARGS="--partition=cpu --time=01:00:00".
set -euo pipefail
if (($# < 4)); then
    sed -n '2,9p' "$0" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
export ARVO=${ARVO:-arvo} SCENE=$1 OUT=$2 PHOTONS=$4 SEED=${5:-0} IMAGE=${6:-image.exr}
shards=$3
mkdir -p "$OUT"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --export=ALL --array=0-$((shards - 1)) \
    "$here/light-array.sbatch")
# shellcheck disable=SC2086
sbatch --parsable ${SBATCH_ARGS:-} --export=ALL --dependency=afterok:"${array%%;*}" \
    "$here/merge-render.sbatch"
