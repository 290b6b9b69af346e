#!/usr/bin/env bash
# In-situ overhead in LAMMPS: the argon slab (examples/lammps/in.argon_slab) at ~475,000 atoms,
# 200 steps, a frame every 100 steps at 1280x720, on 1 and 2 ranks: without images, with
# `fix osao`, and with `dump image ... ssao yes` at the same size and cadence. Prints LAMMPS's
# loop time of each run. Usage: bench/lammps_overhead.sh [scale] [steps] (BUILD: the build dir)
#
# bench/lammps_overhead.sh --every-step [scale] [steps]: a frame EVERY step instead (RANKS, default
# 2): no images, `dump image ... ssao yes` and `fix osao`, each one's cost as the increase of
# LAMMPS's Loop time over the run without images, with osao's own timers (the mean of its
# per-frame log lines) and the CPU time of all ranks (user + sys), so that work another thread
# does is counted too. Prints the ratio of the two costs. `osao` writes its frames behind the
# simulation (the default `queue 2`), `osao_q0` inside each step (`queue 0`): the simulation's
# saving from the writer thread, side by side in one run (VARIANTS picks them). REPEAT=N runs
# the variants N times in turn (none, dump, osao, none, ...); each repeat's costs are against its
# own run without images, and the ratio printed last is that of the median costs (this VM's
# speed drifts by 2x within minutes: one run's loop times can be off by a second).
#
# bench/lammps_overhead.sh --interleaved [scale] [steps] [cycles]: the same three cases in ONE
# LAMMPS run, in turn: `run steps` without images, with `dump image ... ssao yes`, with
# `fix osao` (each a frame every step), then again, `cycles` times (default 5). Each cycle's
# costs are against its own run without images, seconds before; the medians over the cycles and
# their ratio are printed. The VM's speed drifts within minutes, so separate processes
# (--every-step) compare runs made at different speeds; here neighbours in time are compared.
# A fix's last queued writes (at most `queue`, 2) finish at its `unfix`, outside the loop.
set -euo pipefail
cd "$(dirname "$0")/.."
lmp=${BUILD:-build}/adaptor/lammps/osao-lammps
deck=examples/lammps/in.argon_slab
if [ "${1:-}" = "--interleaved" ]; then
  shift
  scale=${1:-2.5}
  steps=${2:-20}
  cycles=${3:-5}
  ranks=${RANKS:-2}
  work=$(mktemp -d /tmp/osao-lammps-interleaved.XXXX)
  mkdir -p "$work/dump" "$work/frames"
  # Every run starts from the deck's own start (its atoms deleted and created again, the same
  # velocities, step 0), so that the three runs of a cycle do the same MD work; a trajectory run
  # on from one case to the next would not (neighbour rebuilds vary with time: seen +-40 %).
  # (Not `clear`, which would need the whole deck read again before each run.)
  restart=$(printf 'delete_atoms group all\n%s\nreset_timestep 0' \
    "$(grep -E '^(create_atoms|velocity) ' "$deck")")
  {
    sed -e '/^fix             viz all osao/,+1d' -e '/^run /d' "$deck"
    echo "variable cycle loop $cycles"
    echo "label next_cycle"
    printf '%s\nrun %s\n' "$restart" "$steps"
    echo "$restart"
    echo "dump img all image 1 $work/dump/img.*.png type type size 1280 720 view 75 -75 zoom 2 ssao yes 4321 0.6"
    echo "run $steps"
    echo "undump img"
    echo "$restart"
    sed -n '/^fix             viz all osao/,+1p' "$deck" | sed "s|osao \${every} \${out}/|osao 1 $work/frames/c\${cycle}.|"
    echo "run $steps"
    echo "unfix viz"
    echo "next cycle"
    echo "jump SELF next_cycle"
  } > "$work/in.interleaved"
  echo "$ranks ranks, scale $scale, $cycles cycles of 3 x $steps steps, a frame every step at 1280x720; $(uptime)"
  mpiexec --allow-run-as-root --oversubscribe -n "$ranks" "$lmp" -in "$work/in.interleaved" \
    -var scale "$scale" -log none </dev/null >"$work/out" 2>&1
  sed -n 's/^Loop time of \([0-9.e+-]*\) on.*/\1/p' "$work/out" | python3 -c '
import statistics, sys
loops = [float(l) for l in sys.stdin]
steps = int(sys.argv[1])
if len(loops) % 3 or not loops:
    sys.exit("expected 3 loop times a cycle, got %d" % len(loops))
dump, osao = [], []
for c in range(len(loops) // 3):
    none, d, o = loops[3 * c:3 * c + 3]
    dump.append(d - none), osao.append(o - none)
    print("cycle %d: loop none %.2f dump %.2f osao %.2f s; cost dump %.1f, osao %.1f ms/frame, ratio %.2f"
          % (c + 1, none, d, o, 1e3 * dump[-1] / steps, 1e3 * osao[-1] / steps, dump[-1] / osao[-1]))
md, mo = statistics.median(dump), statistics.median(osao)
print("median cost: dump image ssao %.1f, fix osao %.1f ms/frame" % (1e3 * md / steps, 1e3 * mo / steps))
print("dump image ssao / fix osao, cost ratio: %.2f" % (md / mo))
' "$steps"
  echo "runs: $work"
  exit 0
fi
if [ "${1:-}" = "--every-step" ]; then
  shift
  scale=${1:-2.5}
  steps=${2:-20}
  ranks=${RANKS:-2}
  work=$(mktemp -d /tmp/osao-lammps-every.XXXX)
  strip() { sed '/^fix             viz all osao/,+1d' "$deck"; }
  strip > "$work/in.none"
  cp "$deck" "$work/in.osao"
  sed 's|zoom 2 &$|zoom 2 queue 0 \&|' "$deck" > "$work/in.osao_q0"
  grep -q 'queue 0' "$work/in.osao_q0"
  strip | sed "s|^run |dump img all image 1 $work/dump/img.*.png type type size 1280 720 view 75 -75 zoom 2 ssao yes 4321 0.6\nrun |" > "$work/in.dump"
  mkdir -p "$work/dump"
  echo "$ranks ranks, scale $scale, $steps steps, a frame every step at 1280x720; $(uptime)"
  printf "%-8s %8s %8s %10s %9s %9s %8s  %s\n" variant "loop s" "cost s" "ms/frame" \
    "Modify s" "Output s" "CPU s" "osao's own timers (mean ms per frame)"
  declare -A cost costs
  calc() { awk "BEGIN {print $1}"; }
  median() { tr ' ' '\n' | sed '/^$/d' | sort -g | awk '{v[NR] = $1} END {print NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
  for repeat in $(seq "${REPEAT:-1}"); do
  for variant in ${VARIANTS:-none dump osao_q0 osao}; do
    TIMEFORMAT='%U %S'
    cpu=$( { time mpiexec --allow-run-as-root --oversubscribe -n "$ranks" "$lmp" \
      -in "$work/in.$variant" -var scale "$scale" -var steps "$steps" -var every 1 \
      -var out "$work/frames.$variant" -log none </dev/null >"$work/out.$variant" 2>&1; } 2>&1 )
    out=$(cat "$work/out.$variant")
    loop=$(echo "$out" | sed -n 's/^Loop time of \([0-9.e+-]*\) on.*/\1/p' | tail -1)
    modify=$(echo "$out" | awk -F'|' '/^Modify/ {gsub(/ /,"",$3); print $3}' | tail -1)
    output=$(echo "$out" | awk -F'|' '/^Output/ {gsub(/ /,"",$3); print $3}' | tail -1)
    [ "$variant" = none ] && base=$loop
    cost[$variant]=$(calc "$loop - $base")
    costs[$variant]="${costs[$variant]:-} ${cost[$variant]}"
    # osao's own timers: the manifest's per-frame stages and the fix's per-frame total, over the
    # frames inside the loop (step 0 is drawn at setup).
    own=$( [ "${variant#osao}" != "$variant" ] && python3 - "$work/frames.$variant/argon.jsonl" "$work/out.$variant" <<'PY'
import json, re, sys
frames = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
frames = [f for f in frames if f["step"] > 0]
# Rank 0's progress line: its whole frame, to the end of the write's agreement.
log = [float(m.group(1)) for m in re.finditer(r"^fix osao \([^)]*\): step [1-9]\d*: .* frame ([0-9.]+) write", open(sys.argv[2]).read(), re.M)]
if frames:
    ms = lambda k: sum(f["ms"][k] for f in frames) / len(frames)
    stages = ["volume", "draw", "composite", "write", "wait", "rest"]
    print("%d frames: log frame %.1f; manifest frame %.1f = %s; parts %s" % (
        len(frames), sum(log) / max(len(log), 1), ms("frame"),
        " + ".join("%s %.1f" % (k, ms(k)) for k in stages),
        " ".join("%s %.1f" % (k, sum(f["ms"]["parts"][k] for f in frames) / len(frames))
                 for k in frames[0]["ms"].get("parts", {}))))
PY
    ) || true
    printf "%-8s %8.2f %8.2f %10.1f %9s %9s %8.1f  %s\n" "$variant" "$loop" "${cost[$variant]}" \
      "$(calc "1000 * ${cost[$variant]} / $steps")" "$modify" "$output" \
      "$(echo "$cpu" | awk '{print $1 + $2}')" "$own"
  done
  [ -n "${cost[dump]:-}" ] && [ -n "${cost[osao]:-}" ] &&
    echo "repeat $repeat: dump image ssao / fix osao, cost ratio: $(calc "${cost[dump]} / ${cost[osao]}")"
  done
  for variant in "${!costs[@]}"; do cost[$variant]=$(echo "${costs[$variant]}" | median); done
  [ "${REPEAT:-1}" -gt 1 ] && for variant in ${VARIANTS:-none dump osao_q0 osao}; do
    echo "$variant: median cost $(calc "1000 * ${cost[$variant]} / $steps") ms/frame of${costs[$variant]} s"
  done
  [ -n "${cost[dump]:-}" ] && [ -n "${cost[osao]:-}" ] &&
    echo "dump image ssao / fix osao, cost ratio: $(calc "${cost[dump]} / ${cost[osao]}")"
  [ -n "${cost[osao_q0]:-}" ] && [ -n "${cost[osao]:-}" ] &&
    echo "fix osao, writing inside the step (queue 0) / behind it (queue 2), cost ratio: $(calc "${cost[osao_q0]} / ${cost[osao]}")"
  echo "runs: $work"
  exit 0
fi
scale=${1:-2.5}
steps=${2:-200}
work=$(mktemp -d /tmp/osao-lammps-bench.XXXX)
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
    fix=$(echo "$out" | grep -o 'fix osao ([^)]*): [0-9]* frames written.*' | tail -1 || true)
    printf "%-6s %-8s %10s %10s %10s %s\n" "$ranks" "$variant" "$loop" "$modify" "$output" "$fix"
  done
done
echo "frames: $work"
