#!/usr/bin/env bash
# Renders every scene in scenes/ small, in every mode, with one arvo binary, into DIR: two-pass
# with fixed and adaptive texels, forward-only, light tracing, path tracing, `light` (fixed and
# adaptive, whole and as two merged shards) then `render --lightmaps`, `inspect --json`, AOVs,
# `compare`'s images and one rung of every `sweep` curve (errors, budgets, references). Run it
# with the binaries from before and after a change and `diff -r` the two folders: a change that
# claims no change of behaviour must leave every file identical.
#
#   tools/render_modes.sh target/release/arvo /tmp/after
#   tools/render_modes.sh --check /tmp/before /tmp/after   # diff -r, one line per difference
#
# Lightmap EXRs are compared byte for byte, and through what they hold (inspect --json, the
# images rendered from them).
set -euo pipefail
if [ "${1:-}" = "--check" ]; then
  diff -r -q "$2" "$3" && echo "identical: $(find "$2" -type f | wc -l) files"
  exit
fi
bin=$(realpath "$1")
out=$2
mkdir -p "$out"
cd "$(dirname "$0")/.."
small=(--width 48 --spp 2 --seed 7 --quiet)
for scene in scenes/*.toml; do
  name=$(basename "$scene" .toml)
  d="$out/$name"
  mkdir -p "$d"
  "$bin" render "$scene" -o "$d/fixed.exr" "${small[@]}" --photons 20000 --fixed-texels
  "$bin" render "$scene" -o "$d/adaptive.exr" "${small[@]}" --photons 20000 --adaptive
  "$bin" render "$scene" -o "$d/forward.exr" "${small[@]}" --forward-only --aov "$d/aov"
  "$bin" render "$scene" -o "$d/forward.png" "${small[@]}" --forward-only
  "$bin" render "$scene" -o "$d/lighttrace.exr" "${small[@]}" --photons 20000 --integrator lighttrace
  "$bin" render "$scene" -o "$d/lighttrace_d1.exr" "${small[@]}" --photons 20000 --integrator lighttrace --diffuse-depth 1
  "$bin" render "$scene" -o "$d/pathtrace.exr" "${small[@]}" --integrator pathtrace
  for kind in fixed-texels adaptive; do
    lm="$d/lm_$kind"
    "$bin" light "$scene" -o "$lm.exr" --photons 20000 --seed 3 --"$kind" --quiet
    "$bin" light "$scene" -o "${lm}_s0.exr" --photons 20000 --seed 3 --"$kind" --shard 0/2 --quiet
    "$bin" light "$scene" -o "${lm}_s1.exr" --photons 20000 --seed 3 --"$kind" --shard 1/2 --quiet
    "$bin" merge "${lm}_s1.exr" "${lm}_s0.exr" -o "${lm}_merged.exr" --quiet
    "$bin" render "$scene" -o "${lm}_render.exr" "${small[@]}" --lightmaps "$lm.exr"
    "$bin" render "$scene" -o "${lm}_merged_render.exr" "${small[@]}" --lightmaps "${lm}_merged.exr"
    for f in "$lm" "${lm}_merged"; do
      "$bin" inspect "$f.exr" --json | grep -v '"file"' >"$f.json"
    done
    rm "${lm}_s0.exr" "${lm}_s1.exr"
  done
  "$bin" compare "$scene" --out "$d/compare" --width 32 --photons 20000 --reference-photons 40000 --quiet
  rm "$d/compare/metrics.json" "$d/compare/index.html" # they hold timings
done
# one rung of every sweep curve; timings (and the times to error computed from them) dropped
"$bin" sweep scenes/ring.toml --out "$out/sweep" --width 40 --max-seconds 0 --reference-photons 200000 --quiet
python3 - "$out/sweep" <<'PY'
import json, os, sys
d = json.load(open(os.path.join(sys.argv[1], "sweep.json")))
for r in d["runs"]:
    r.pop("seconds")
for k in ("time_to_error", "caustic_time_to_error", "reference_seconds"):
    d.pop(k)
json.dump(d, open(os.path.join(sys.argv[1], "sweep_untimed.json"), "w"), sort_keys=True, indent=1)
PY
rm "$out"/sweep/sweep.{json,csv} "$out"/sweep/chart*
echo "wrote $(find "$out" -type f | wc -l) files to $out"
