#!/bin/bash
# How close `arvo render --seconds T` lands to T: every example scene (or those named),
# RUNS runs each, the median wall time and the choice of the last run.
#
#   tools/time_budget.sh [T] [scene.toml ...]      (T default 2; RUNS default 3)
#
# Run on an idle machine: other work changes both the probes and the render.
set -euo pipefail
cd "$(dirname "$0")/.."
T=${1:-2}
shift || true
scenes=("$@")
((${#scenes[@]})) || scenes=(scenes/*.toml)
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-20s %8s %8s  %s\n' scene "T (s)" "wall (s)" "chosen"
for scene in "${scenes[@]}"; do
    times=()
    for _ in $(seq "${RUNS:-3}"); do
        start=$(date +%s.%N)
        chose=$(target/release/arvo render "$scene" --seconds "$T" -o "$out/x.png" 2>&1 |
            grep -E '^--seconds|^warning' | tr '\n' ' ')
        times+=("$(echo "$(date +%s.%N) - $start" | bc)")
    done
    median=$(printf '%s\n' "${times[@]}" | sort -n | sed -n "$(((${#times[@]} + 1) / 2))p")
    printf '%-20s %8s %8.2f  %s\n' "$(basename "$scene" .toml)" "$T" "$median" "${chose#--seconds $T: chose }"
done
