#!/usr/bin/env bash
# CI's run of the AO suite (label bench): the indent deck at 160x120, scored with 8 rays per
# pixel, then scored again from the cached reference. Fails if the generator or the scorer
# fails or the scene's row (with LAMMPS's ssao scored) is missing. No timings are checked.
# Usage: tiny.sh AO_SUITE_BINARY OUTDIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
scorer=$1 out=$2
rm -rf "$out"
SIZE="160 120" JOBS=1 "$here/../ao_suite.sh" "$out/data" indent
for run in first cached; do
  "$scorer" --data "$out/data" --samples 8 --no-generated --pictures "$out/pictures" \
    --mode "frag=ao fragment" --mode "frag_strength2=ao fragment strength 2" indent | tee "$out/$run.txt"
  grep -Eq '^\| indent \| 420 \| (-?[0-9.]+ \| ){6}' "$out/$run.txt" ||
    { echo "tiny.sh: no scored row for indent in the $run run" >&2; exit 1; }
done
[ -f "$out/pictures/indent.png" ] || { echo "tiny.sh: no picture written" >&2; exit 1; }
