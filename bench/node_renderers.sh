#!/usr/bin/env bash
# Memory and frame cost of `renderers` (issue 34): LJ fcc 108,000 atoms (lattice fcc 0.8442 in a
# 30^3 cell box), 1280x720, a frame every step, osao-lammps on 1 and RANKS (default 4, Open MPI
# --oversubscribe) ranks: LAMMPS alone, and with `fix osao` under each of VARIANTS (default
# "every_rank per_node"), in turn, REPEAT times (default 3; this VM's speed drifts within
# minutes, so neighbours in time are compared). Each process runs under /usr/bin/time -v: its
# peak RSS ("Maximum resident set size") is read per rank and summed. Prints, per case, the sum
# of the ranks' peak RSS, each rank's, and LAMMPS's loop time; then the medians: osao's memory
# over LAMMPS alone (sum and per rank) and its cost a frame (loop time over LAMMPS alone's).
# Usage: bench/node_renderers.sh [steps] (BUILD: the build dir, default build)
set -euo pipefail
cd "$(dirname "$0")/.."
lmp=$(realpath "${BUILD:-build}/adaptor/lammps/osao-lammps")
steps=${1:-20}
ranks=${RANKS:-4}
repeat=${REPEAT:-3}
variants=${VARIANTS:-every_rank per_node}
work=$(mktemp -d /tmp/osao-node-renderers.XXXX)
{
  cat bench/lj_fcc_108000.in
  printf 'neigh_modify every 20 delay 0 check no\nfix 1 all nve\nthermo 1000\n'
} >"$work/in.fcc"
# One case: N ranks, the fix line ("" for LAMMPS alone). Writes $work/CASE/{out,time.R}.
run_case() {
  local name=$1 n=$2 fix=$3 dir=$work/$1
  mkdir -p "$dir"
  { cat "$work/in.fcc"; [ -n "$fix" ] && echo "$fix"; echo "run $steps"; } >"$dir/in"
  # Each rank under its own /usr/bin/time, its report named by its rank.
  mpiexec --allow-run-as-root --oversubscribe -n "$n" sh -c \
    'exec /usr/bin/time -v -o "$0/time.${OMPI_COMM_WORLD_RANK:-0}" "$@"' "$dir" \
    "$lmp" -in "$dir/in" -log none </dev/null >"$dir/out" 2>&1
}
echo "$(date -u '+%F %H:%M UTC'), $(nproc) cores, steps $steps, ranks 1 and $ranks, variants: $variants; $(uptime)"
for r in $(seq "$repeat"); do
  for n in 1 "$ranks"; do
    run_case "r${r}_n${n}_none" "$n" ""
    for v in $variants; do
      run_case "r${r}_n${n}_$v" "$n" \
        "fix viz all osao 1 $work/r${r}_n${n}_$v/frames/f.*.png size 1280 720 renderers $v"
    done
  done
done
/usr/bin/python3 - "$work" "$steps" "$ranks" "$repeat" $variants <<'EOF'
import glob, os, re, statistics, sys
work, steps, ranks, repeat, variants = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5:]
def case(name):
    d = os.path.join(work, name)
    rss = {}
    for f in glob.glob(d + "/time.*"):
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(f).read())
        rss[int(f.rsplit(".", 1)[1])] = int(m.group(1)) / 1024
    loop = float(re.search(r"Loop time of ([0-9.e+-]+)", open(d + "/out").read()).group(1))
    ms = [float(x) for x in re.findall(r" frame ([0-9.]+) write", open(d + "/out").read())]
    return [rss[k] for k in sorted(rss)], loop, ms
for n in (1, ranks):
    base = [case("r%d_n%d_none" % (r, n)) for r in range(1, repeat + 1)]
    for v in ["none"] + variants:
        cases = [case("r%d_n%d_%s" % (r, n, v)) for r in range(1, repeat + 1)]
        for r, (rss, loop, ms) in enumerate(cases, 1):
            print("repeat %d, %d ranks, %-10s: peak RSS sum %7.1f MB (ranks %s), loop %.2f s%s" % (
                r, n, v, sum(rss), " ".join("%.1f" % x for x in rss), loop,
                ", osao frame median %.1f ms" % statistics.median(ms) if ms else ""))
        if v == "none":
            continue
        over = statistics.median(sum(c[0]) - sum(b[0]) for c, b in zip(cases, base))
        per_rank = [statistics.median(c[0][k] - b[0][k] for c, b in zip(cases, base)) for k in range(n)]
        cost = statistics.median((c[1] - b[1]) / steps * 1e3 for c, b in zip(cases, base))
        print("MEDIAN %d ranks %-10s: osao memory over LAMMPS alone %.1f MB (per rank %s), cost %.1f ms a frame" % (
            n, v, over, " ".join("%.1f" % x for x in per_rank), cost))
EOF
echo "runs: $work"
