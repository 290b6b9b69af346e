#!/usr/bin/env bash
# Soak: the MD example (examples/md/md_argon) renders every step for STEPS steps. Samples its
# VmRSS and open descriptors every 2 s and compares them, and the time per frame (the manifest's
# volume + draw + write), early in the run and at its end. A long run must show no growth.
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
manifest=$work/frames/manifest.jsonl
while kill -0 $pid 2>/dev/null; do
  rss=$(awk '/^VmRSS/ {print $2}' /proc/$pid/status 2>/dev/null || true)
  fds=$(ls /proc/$pid/fd 2>/dev/null | wc -l || true)
  frames=$( (wc -l < "$manifest") 2>/dev/null || echo 0)
  [ -n "$rss" ] && echo "$frames $rss $fds" >> "$work/samples"
  # Frames are not the point here: keep the disk use small.
  find "$work/frames" -name 'argon.*.png' -mmin +0.1 -delete 2>/dev/null || true
  sleep 2
done
wait $pid
tail -2 "$work/md.log"
echo "samples (frames written, VmRSS kB, open descriptors): $work/samples"
# Early: the first sample after 10 % of the frames; late: the last sample.
awk -v n="$steps" '$1 >= n / 10 && !e { e = 1; r0 = $2; f0 = $3; s0 = $1 }
  { r1 = $2; f1 = $3; s1 = $1; if ($2 > rmax) rmax = $2 }
  END { printf "VmRSS %.1f MB at frame %d, %.1f MB at frame %d (largest %.1f MB); descriptors %d -> %d\n",
        r0 / 1024, s0, r1 / 1024, s1, rmax / 1024, f0, f1 }' "$work/samples"
# Time per frame from the manifest: mean of frames 100-299 against the last 200.
awk -F'[:,}]' -v n="$steps" '{ for (i = 1; i <= NF; ++i) {
    if ($i ~ /"volume"/) v = $(i + 1); if ($i ~ /"draw"/) d = $(i + 1); if ($i ~ /"write"/) w = $(i + 1) }
  t = v + d + w; if (NR > 100 && NR <= 300) { a += t; na++ } if (NR > n + 1 - 200) { b += t; nb++ } }
  END { printf "ms a frame (volume + draw + write): frames 100-299 %.1f, last 200 %.1f (ratio %.3f)\n",
        a / na, b / nb, (b / nb) / (a / na) }' "$manifest"
