#!/usr/bin/env bash
# osao-render's reader against MDAnalysis on one .xtc of 1,000,000 atoms, on one core each, in
# turns (three rounds). Usage: bench/xtc_read.sh [BUILD_DIR] (default build); writes the file
# into BUILD_DIR/bench once.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cmake --build "$build" --target trajectory_read >/dev/null
file="$build/bench/water1m.xtc"
/usr/bin/python3 bench/xtc_read.py "$file" >/dev/null  # written once; the first read builds MDAnalysis's offsets
ls -l "$file"
for round in 1 2 3; do
  OMP_NUM_THREADS=1 taskset -c 1 /usr/bin/python3 bench/xtc_read.py "$file"
  OMP_NUM_THREADS=1 taskset -c 1 "$build/bench/trajectory_read" "$file"
done
