#!/usr/bin/env bash
# Soak: the MD example (examples/md/md_argon) renders every step for STEPS steps. Samples its
# VmRSS and open descriptors every 2 s and compares the first sample after a tenth of the run
# with the last; compares the time per frame (the manifest's volume + draw + write) of the last
# 200 steps with the same steps rendered by a fresh process. A long run must show no growth.
# Usage: bench/soak_md.sh [STEPS] [ATOMS] [W H]   (after scripts/build)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-2000}
atoms=${2:-4000}
width=${3:-640}
height=${4:-360}
work=$(mktemp -d /tmp/osao-soak.XXXX)
printf 'size %s %s\nview 80 20\nzoom 2.8\nlog none\n' "$width" "$height" > "$work/soak.deck"
build/examples/md_argon --atoms "$atoms" --steps "$steps" --every 1 --deck "$work/soak.deck" \
  --output "$work/frames/argon.*.png" > "$work/md.log" 2>&1 &
pid=$!
manifest=$work/frames/argon.jsonl
while kill -0 $pid 2>/dev/null; do
  # VmRSS, and its anonymous part (the heap: library pages are the rest)
  rss=$(awk '/^VmRSS/ {r = $2} /^RssAnon/ {a = $2} END {if (r) print r, a}' /proc/$pid/status \
    2>/dev/null || true)
  fds=$(ls /proc/$pid/fd 2>/dev/null | wc -l || true)
  frames=$( (wc -l < "$manifest") 2>/dev/null || echo 0)
  [ -n "$rss" ] && echo "$frames ${rss% *} $fds ${rss#* }" >> "$work/samples"
  # Frames are not the point here: keep the disk use small.
  find "$work/frames" -name 'argon.*.png' -mmin +0.1 -delete 2>/dev/null || true
  sleep 2
done
wait $pid
tail -2 "$work/md.log"
echo "samples (frames written, VmRSS kB, open descriptors, RssAnon kB): $work/samples"
# Early: the first sample after 10 % of the frames; late: the last sample.
awk -v n="$steps" '$1 >= n / 10 && !e { e = 1; r0 = $2; f0 = $3; s0 = $1; a0 = $4 }
  { r1 = $2; f1 = $3; s1 = $1; a1 = $4; if ($2 > rmax) rmax = $2 }
  END { printf "VmRSS %.1f MB at frame %d, %.1f MB at frame %d (largest %.1f MB); RssAnon %.1f -> %.1f MB; descriptors %d -> %d\n",
        r0 / 1024, s0, r1 / 1024, s1, rmax / 1024, a0 / 1024, a1 / 1024, f0, f1 }' "$work/samples"
# Time per frame: the picture changes as the slab breaks up, and the machine is shared, so the
# late frames are compared with the same steps rendered by a fresh process (every 10th step).
build/examples/md_argon --atoms "$atoms" --steps "$steps" --every 10 --deck "$work/soak.deck" \
  --output "$work/control/argon.*.png" > "$work/control.log" 2>&1
ms() {  # step and volume + draw + write ms of each frame of a manifest
  awk -F'[:,}]' '{ for (i = 1; i <= NF; ++i) { if ($i ~ /"step"/) s = $(i + 1)
    if ($i ~ /"volume"/) v = $(i + 1); if ($i ~ /"draw"/) d = $(i + 1)
    if ($i ~ /"write"/) w = $(i + 1) } print s, v + d + w }' "$1"
}
ms "$work/control/argon.jsonl" > "$work/control.ms"
ms "$manifest" | awk -v n="$steps" 'NR == FNR { c[$1] = $2; next }
  ($1 in c) && $1 >= 100 && $1 < 300 { a += $2; ca += c[$1]; na++ }
  ($1 in c) && $1 > n - 200 { b += $2; cb += c[$1]; nb++ }
  END { printf "ms a frame (volume + draw + write), soak / fresh process at the same steps: steps 100-299 %.1f / %.1f (ratio %.2f), last 200 steps %.1f / %.1f (ratio %.2f)\n",
        a / na, ca / na, a / ca, b / nb, cb / nb, b / cb }' "$work/control.ms" -
# And within the soak, 200-frame windows: a cost that grows with the frame count rises here.
ms "$manifest" | awk '{ t += $2; if (NR % 200 == 0) { printf " %.1f", t / 200; t = 0 } }
  END { print " ms a frame, by 200 frames" }'
