#!/usr/bin/env bash
# What osao-imd costs the simulation it watches: LAMMPS (Debian's lmp) runs an LJ liquid of
# 108,000 atoms with fix imd sending every 10 steps, once with a client that only reads the
# frames (bench/imd_null_client.py) and once with osao-imd drawing them (default: the newest
# frame), alternately, ROUNDS times each; prints each run's Loop time and the ratio of medians.
# On a machine whose cores the simulation uses, give osao-imd its own: here LAMMPS runs on one
# core and osao-imd (OMP_NUM_THREADS=1, LP_NUM_THREADS=0: llvmpipe draws in its own thread) on
# the other.
# Usage: bench/imd_overhead.sh OSAO_IMD [STEPS] [ROUNDS]
set -euo pipefail
imd=$(readlink -f "$1") steps=${2:-1000} rounds=${3:-3}
here=$(dirname "$(readlink -f "$0")")
work=$(mktemp -d /tmp/osao-imd-bench.XXXXXX)
cd "$work"
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT  # a LAMMPS left waiting for a client
port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
deck() {
  cat "$here/lj_fcc_108000.in"
  cat <<DECK
fix 1 all nve
write_data liquid.data
fix 2 all imd $1 trate 10
run $steps
DECK
}
loop_time() { awk '/^Loop time of/ {print $4}' "$1"; }
run_one() {  # run_one null|osao -> Loop time
  local p; p=$(port)
  deck "$p" > in.deck
  taskset -c 0 lmp -in in.deck -log none > "lmp.$1.log" 2>&1 &
  local lammps=$!
  if [ "$1" = null ]; then
    taskset -c 1 /usr/bin/python3 "$here/imd_null_client.py" "127.0.0.1:$p" > client.log 2>&1
  else
    OMP_NUM_THREADS=1 LP_NUM_THREADS=0 taskset -c 1 "$imd" "127.0.0.1:$p" --wait 120 \
      --topology liquid.data --rate 10 output "frames/f.*.png" size 640 480 > client.log 2>&1
  fi
  wait $lammps
  tail -1 client.log >&2
  loop_time "lmp.$1.log"
}
null=() osao=()
for r in $(seq "$rounds"); do
  null+=("$(run_one null)")
  osao+=("$(run_one osao)")
  echo "round $r: loop time null client ${null[-1]} s, osao-imd ${osao[-1]} s" >&2
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
mn=$(median "${null[@]}") mo=$(median "${osao[@]}")
echo "median loop time: null client $mn s, osao-imd $mo s, ratio $(awk -v a="$mo" -v b="$mn" 'BEGIN {printf "%.3f", a/b}')"
rm -rf "$work"
