#!/usr/bin/env bash
# The data of bench/ao_suite: stock LAMMPS example decks (Debian's lammps-examples) run with
# Debian's `lmp`, each dumped at its last step as a text dump (`dump custom`) and as two
# `dump image` PNGs of that step from the same camera, with and without `ssao yes 4321 0.6`
# (white atoms, `box no`), plus scene.txt with the camera and what was run.
#
# Usage: bench/ao_suite.sh OUTDIR [SCENE...]
#   SCENE: names of bench/ao_suite/*.scene (default: all). Each .scene file sets
#   deck (under the examples), edits (sed script shortening runs), before (deck lines run after
#   the deck, before the dumps), view, up (2-D decks: 0 1 0, dump image's 2-D default), center,
#   zoom,
#   columns (extra dump columns: diameter).
#   SIZE="640 480" (environment) sets the picture size; LAMMPS_EXAMPLES the decks' root;
#   SCENES=DIR the directory of the .scene files (default bench/ao_suite; bench/ao_heldout holds
#   decks kept out of every calibration, to check that a change tuned on the suite carries over).
# One core per deck (OMP_NUM_THREADS=1), the scenes in parallel up to JOBS (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
scene_dir=${SCENES:-$here/ao_suite}
if [ $# -lt 1 ]; then
  names=""
  for f in "$scene_dir"/*.scene; do names+=" $(basename "$f" .scene)"; done
  echo "usage: bench/ao_suite.sh OUTDIR [SCENE...] (scenes:$names)" >&2
  exit 2
fi
out=$(mkdir -p "$1" && cd "$1" && pwd)
shift
examples=${LAMMPS_EXAMPLES:-/usr/share/lammps/examples}
size=${SIZE:-640 480}
jobs=${JOBS:-2}
lmp=$(command -v lmp || true)
[ -n "$lmp" ] || { echo "ao_suite.sh: lmp not found (Debian package lammps)" >&2; exit 1; }
[ -d "$examples" ] || { echo "ao_suite.sh: no decks in $examples (Debian package lammps-examples)" >&2; exit 1; }
if [ $# -gt 0 ]; then scenes=("$@"); else
  scenes=(); for f in "$scene_dir"/*.scene; do scenes+=("$(basename "$f" .scene)"); done
fi
for s in "${scenes[@]}"; do
  [ -f "$scene_dir/$s.scene" ] || { echo "ao_suite.sh: no scene '$s' ($scene_dir/$s.scene)" >&2; exit 2; }
done

# Runs one scene's deck and writes OUTDIR/NAME/{atoms.dump,ssao.png,plain.png,scene.txt,log.lammps}.
run_scene() {  # name
  local name=$1 deck="" edits="" before="" view="60 30" up="0 0 1" center="s 0.5 0.5 0.5" zoom=1 columns=""
  # shellcheck disable=SC1090
  source "$scene_dir/$name.scene"
  local dir="$out/$name" work
  work=$(mktemp -d "/tmp/osao-ao-suite-$name.XXXX")
  mkdir -p "$dir"
  rm -f "$dir"/atoms.dump "$dir"/ssao.png "$dir"/plain.png "$dir"/scene.txt
  cp -r "$examples/$(dirname "$deck")"/. "$work"/
  sed -e "${edits:-}" "$examples/$deck" >"$work/in.suite"
  local image="image 1 DIR/NAME.*.png type ${columns:-type} size $size view $view up $up center $center zoom $zoom box no 0.0"
  image=${image//DIR/$dir}
  cat >>"$work/in.suite" <<EOF

# --- added by bench/ao_suite.sh: dump the last step
$before
# dump image sets its camera from the box at init, before the run's set-up shrink-wraps the box
# again; a run 0 first makes the two boxes the same on shrink-wrapped (s, m) boundaries
run 0
dump ao_atoms all custom 1 $dir/atoms.dump id type x y z $columns
dump_modify ao_atoms sort id format float %.9g
dump ao_ssao all ${image//NAME/ssao} ssao yes 4321 0.6
dump_modify ao_ssao acolor * white
dump ao_plain all ${image//NAME/plain}
dump_modify ao_plain acolor * white
run 0
EOF
  local t0=$SECONDS
  if ! (cd "$work" && OMP_NUM_THREADS=1 "$lmp" -in in.suite -log "$dir/log.lammps" -screen none </dev/null); then
    echo "ao_suite.sh: $name: lmp failed, see $dir/log.lammps ($work kept)" >&2
    return 1
  fi
  local step atoms dims
  step=$(sed -n 2p "$dir/atoms.dump")
  mv "$dir/ssao.$step.png" "$dir/ssao.png"
  mv "$dir/plain.$step.png" "$dir/plain.png"
  atoms=$(sed -n 4p "$dir/atoms.dump")
  dims=$(grep -m1 -E '^\s*dimension\s+2' "$work/in.suite" >/dev/null && echo 2 || echo 3)
  cat >"$dir/scene.txt" <<EOF
name $name
deck $deck
step $step
atoms $atoms
dimension $dims
lmp_seconds $((SECONDS - t0))
diameter ${columns:-type 1.0}
camera size $size view $view up $up center $center zoom $zoom
EOF
  rm -rf "$work"
  echo "$name: $atoms atoms at step $step, $((SECONDS - t0)) s"
}

fail=0
running=0
for s in "${scenes[@]}"; do
  run_scene "$s" &
  running=$((running + 1))
  if [ $running -ge "$jobs" ]; then wait -n || fail=1; running=$((running - 1)); fi
done
while [ $running -gt 0 ]; do wait -n || fail=1; running=$((running - 1)); done
[ $fail = 0 ] || { echo "ao_suite.sh: some scenes failed" >&2; exit 1; }
echo "data in $out"
