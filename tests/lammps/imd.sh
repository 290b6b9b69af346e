#!/usr/bin/env bash
# osao-imd against LAMMPS fix imd (IMD version 2), three ways:
#   match:  one run with fix osao and fix imd at the same steps; osao-imd --all draws every frame
#           fix imd sends, and its pictures are fix osao's, byte for byte
#   live:   Debian's lmp with fix imd; osao-imd keeps the newest frame and ends cleanly (status 0,
#           a valid manifest) when the run ends
#   ctrl-c: osao-imd stopped by SIGINT mid-run: it leaves with IMD_DISCONNECT, the run goes on to
#           its end (`nowait on`: without it LAMMPS waits for the next client when one leaves)
# Usage: imd.sh match|live|ctrl-c OSAO_IMD OSAO_LAMMPS LMP WORKDIR
set -euo pipefail
mode=$1 imd=$2 osao_lammps=$3 lmp=$4 work=$5
rm -rf "$work" && mkdir -p "$work" && cd "$work"
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')

deck() {  # deck STEPS EXTRA_FIX_LINE [FIX_IMD_OPTIONS]
  cat <<DECK
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 6 0 6 0 6
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 3.0 87287 loop geom
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
neighbor 0.3 bin
fix 1 all nve
write_data melt.data
fix 2 all imd $port trate 10 ${3:-}
$2
run $1
DECK
}

fail() { echo "FAIL: $*"; tail -20 lammps.log 2>/dev/null || true; exit 1; }
# A LAMMPS without `nowait` waits for a client for ever: none is left behind, whatever happens.
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT

case $mode in
  match)
    deck 100 "fix viz all osao 10 fix/f.*.png size 240 180 color 1 red box no" > in.deck
    "$osao_lammps" -in in.deck > lammps.log 2>&1 &
    lammps=$!
    timeout 120 "$imd" "127.0.0.1:$port" --wait 60 --topology melt.data --rate 10 --all \
      output "imd/f.*.png" size 240 180 color 1 red || fail "osao-imd"
    wait $lammps || fail "LAMMPS"
    n=0
    for step in 010 020 030 040 050 060 070 080 090 100; do
      cmp "fix/f.000000$step.png" "imd/f.000000$step.png" || fail "step $step differs"
      n=$((n + 1))
    done
    echo "$n frames of osao-imd identical to fix osao's"
    ;;
  live)
    deck 300 "" "nowait on" > in.deck
    "$lmp" -in in.deck > lammps.log 2>&1 &
    lammps=$!
    timeout 120 "$imd" "127.0.0.1:$port" --wait 60 --topology melt.data --rate 10 \
      output "imd/f.*.png" size 240 180 > imd.log 2>&1 || { cat imd.log; fail "osao-imd"; }
    wait $lammps || fail "LAMMPS"
    grep -q "Total wall time" lammps.log || fail "the run did not end"
    drawn=$(ls imd/*.png | wc -l)
    lines=$(wc -l < imd/f.jsonl)
    [ "$drawn" -ge 1 ] && [ "$lines" -eq "$drawn" ] || fail "$drawn pictures, $lines manifest lines"
    grep " drawn, " imd.log
    ;;
  ctrl-c)
    deck 20000 "" "nowait on" > in.deck
    "$lmp" -in in.deck > lammps.log 2>&1 &
    lammps=$!
    timeout 120 "$imd" "127.0.0.1:$port" --wait 60 --topology melt.data --rate 10 \
      output "imd/f.*.png" size 240 180 > imd.log 2>&1 &
    client=$!
    for _ in $(seq 600); do  # until it has drawn two frames
      [ "$(ls imd/*.png 2>/dev/null | wc -l)" -ge 2 ] && break
      sleep 0.1
    done
    kill -INT $client
    wait $client || { cat imd.log; fail "osao-imd stopped by SIGINT did not exit 0"; }
    wait $lammps || fail "LAMMPS"
    grep -q "Total wall time" lammps.log || fail "the run did not go on to its end"
    grep -q "IMD client detached" lammps.log || fail "LAMMPS was not told the client left"
    echo "the run went on after osao-imd left: $(grep ' drawn, ' imd.log)"
    ;;
  *) echo "usage: imd.sh match|live|ctrl-c OSAO_IMD OSAO_LAMMPS LMP WORKDIR" >&2; exit 2 ;;
esac
