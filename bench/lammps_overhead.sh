#!/usr/bin/env bash
# In-situ overhead in LAMMPS: the argon slab (examples/lammps/in.argon_slab) at ~475,000 atoms,
# 200 steps, a frame every 100 steps at 1280x720, on 1 and 2 ranks: without images, with
# `fix osao`, and with `dump image ... ssao yes` at the same size and cadence. Prints LAMMPS's
# loop time of each run. Usage: bench/lammps_overhead.sh [scale] [steps] (BUILD: the build dir)
set -euo pipefail
cd "$(dirname "$0")/.."
scale=${1:-2.5}
steps=${2:-200}
lmp=${BUILD:-build}/adaptor/lammps/osao-lammps
work=$(mktemp -d /tmp/osao-lammps-bench.XXXX)
deck=examples/lammps/in.argon_slab
# The fix line and its continuation, replaced per variant.
strip() { sed '/^fix             viz all osao/,+1d' "$deck"; }
strip > "$work/in.none"
cp "$deck" "$work/in.osao"
strip | sed "s|^run |dump img all image 100 $work/dump/img.*.png type type size 1280 720 view 75 -75 zoom 2 ssao yes 4321 0.6\nrun |" > "$work/in.dump"
mkdir -p "$work/dump"
printf "%-6s %-8s %10s %10s %10s %s\n" ranks variant "loop s" "Modify s" "Output s" "fix osao's own count"
for ranks in ${RANKS:-1 2}; do
  for variant in ${VARIANTS:-none osao dump}; do
    out=$(mpiexec --allow-run-as-root --oversubscribe -n $ranks "$lmp" -in "$work/in.$variant" \
      -var scale "$scale" -var steps "$steps" -var out "$work/osao" -log none </dev/null)
    loop=$(echo "$out" | sed -n 's/^Loop time of \([0-9.e+-]*\) on.*/\1/p' | tail -1)
    # LAMMPS's timing breakdown: fixes run in Modify, dumps in Output (average over ranks).
    modify=$(echo "$out" | awk -F'|' '/^Modify/ {gsub(/ /,"",$3); print $3}' | tail -1)
    output=$(echo "$out" | awk -F'|' '/^Output/ {gsub(/ /,"",$3); print $3}' | tail -1)
    fix=$(echo "$out" | grep -o 'fix osao: [0-9]* frames written.*' | tail -1 || true)
    printf "%-6s %-8s %10s %10s %10s %s\n" "$ranks" "$variant" "$loop" "$modify" "$output" "$fix"
  done
done
echo "frames: $work"
