#!/usr/bin/env bash
# osao against LAMMPS `dump image`, the same atoms, picture size and cores: LAMMPS reads a dump
# file and draws it with `dump image` with and without `ssao yes`, on 1 and 2 ranks;
# osao-render draws the same file with fragment AO on 1 and 2 cores. Seconds per frame:
# LAMMPS's own Output timer; osao's whole frame (pack, volume, cull, upload, draw, read back,
# PNG write; the dump's parsing left out as in LAMMPS), the median after the first frame.
# LAMMPS reads the file with `read_dump` and draws it every step of a `run` without fixes (the
# atoms stay put): `rerun` would draw the same, but this LAMMPS (29 Sep 2021) prints no timing
# breakdown for rerun, only a loop time that includes parsing the file.
#
# Usage: bench/dump_image_compare.sh [--tiny] [--picture]
#   SIZES="32000 500000 2000000" IMAGES="1280x720 1920x1080" CORES="1 2" (environment;
#   SIZES= with --picture makes the picture alone)
#   --tiny: 2,000 atoms at 320x180 on 1 core, 2 frames (CI's run).
#   --picture: also the two pictures of one case, the laser plume of 560,000 atoms at
#   1280x720, side by side in docs/images/dump_image_vs_osao.png.
# BUILD (default build) holds write_scene and osao-render; WORK (default a fresh /tmp dir)
# keeps the dumps and frames.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
sizes=${SIZES-32000 500000 2000000}
images=${IMAGES:-1280x720 1920x1080}
cores=${CORES:-1 2}
picture=no
tiny=no
for a in "$@"; do
  case $a in
    --tiny) tiny=yes sizes=2000 images=320x180 cores=1 ;;
    --picture) picture=yes ;;
    *) echo "dump_image_compare.sh: unknown argument '$a' (--tiny, --picture)" >&2; exit 2 ;;
  esac
done
lmp=$(command -v lmp || true)
[ -n "$lmp" ] || { echo "dump_image_compare.sh: lmp not found (Debian package lammps; scripts/setup installs it)" >&2; exit 1; }
for tool in "$build/bench/write_scene" "$build/adaptor/osao-render"; do
  [ -x "$tool" ] || { echo "dump_image_compare.sh: $tool not built (run scripts/build)" >&2; exit 1; }
done
work=${WORK:-$(mktemp -d /tmp/osao-dump-image.XXXX)}
mkdir -p "$work"
view="view 60 30 zoom 1.7"  # the fcc box fills the picture

# write_scene's dump, repeated as frames 0..F-1 (rerun draws each snapshot).
make_dump() {  # kind atoms frames file
  local one="$work/one.dump"
  "$build/bench/write_scene" "$1" "$2" "$one"
  : >"$4"
  for ((f = 0; f < $3; ++f)); do sed "2s/.*/$f/" "$one" >>"$4"; done
  rm -f "$one"
}

# Seconds per frame of `dump image` by LAMMPS's Output timer (average over ranks) over the
# `frames` steps of the run (the frame of the set-up, step 0, is outside the timer).
lammps_frame() {  # ranks width height ssao(yes|no) dump frames outdir
  local ssao="" deck="$work/in.rerun" boundary
  [ "$4" = yes ] && ssao="ssao yes 4321 0.6"
  # The dump's boundaries (ITEM: BOX BOUNDS ff pp pp -> f p p): read_dump sets only the bounds.
  boundary=$(sed -n 5p "$5" | awk '{ print substr($4, 1, 1), substr($5, 1, 1), substr($6, 1, 1) }')
  mkdir -p "$7"
  cat >"$deck" <<EOF
units lj
atom_style atomic
boundary $boundary
atom_modify map array
region box block 0 1 0 1 0 1
create_box 4 box
mass * 1.0
pair_style zero 1.0
pair_coeff * *
read_dump $5 0 x y z box yes add yes
dump img all image 1 $7/img.*.png type type size $2 $3 $view box no 0.0 $ssao
dump_modify img pad 9
run $6
EOF
  local out
  out=$(OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -n "$1" "$lmp" -in "$deck" \
    -log none </dev/null 2>&1) || { echo "$out" >&2; return 1; }
  echo "$out" | awk -F'|' -v n="$6" '/^Output/ {gsub(/ /, "", $3); t = $3} END {
    if (t == "") exit 1; printf "%.3f", t / n }'
}

# Seconds per frame of osao-render with fragment AO on the first `cores` cores.
osao_frame() {  # cores width height dump outdir
  local cpus=0
  [ "$1" -gt 1 ] && cpus="0-$(($1 - 1))"
  mkdir -p "$5"
  OMP_NUM_THREADS=$1 LP_NUM_THREADS=$1 taskset -c "$cpus" "$build/adaptor/osao-render" "$4" \
    size "$2" "$3" $view ao fragment output "$5/f.*.png" 2>/dev/null |
    awk '/^step/ {
      for (i = 1; i <= NF; ++i)
        if ($i ~ /^(pack|volume|cull|draw|read|write)$/) s += $(i + 1)
      if (n++) t[n - 1] = s / 1000
      s = 0
    } END {
      if (n < 2) exit 1
      m = n - 1; for (i = 1; i <= m; ++i) for (j = i + 1; j <= m; ++j) if (t[j] < t[i]) { x = t[i]; t[i] = t[j]; t[j] = x }
      printf "%.3f", t[int((m + 1) / 2)] }'
}

echo "# $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load: $(uptime | sed 's/.*load average: //')"
echo "| atoms | picture | cores (ranks) | dump image s | dump image ssao s | osao fragment AO s | ssao / osao | no-AO dump / osao |"
echo "|---|---|---|---|---|---|---|---|"
for n in $sizes; do
  frames=3
  [ "$n" -lt 100000 ] && frames=5
  [ $tiny = yes ] && frames=2
  dump="$work/fcc_$n.dump"
  make_dump fcc "$n" "$frames" "$dump"
  atoms=$(sed -n 4p "$dump")
  for image in $images; do
    w=${image%x*} h=${image#*x}
    for c in $cores; do
      plain=$(lammps_frame "$c" "$w" "$h" no "$dump" "$frames" "$work/lmp_${n}_${image}_$c")
      ssao=$(lammps_frame "$c" "$w" "$h" yes "$dump" "$frames" "$work/lmp_ssao_${n}_${image}_$c")
      osao=$(osao_frame "$c" "$w" "$h" "$dump" "$work/osao_${n}_${image}_$c")
      awk -v a="$atoms" -v i="$image" -v c="$c" -v p="$plain" -v s="$ssao" -v o="$osao" 'BEGIN {
        printf "| %d | %s | %d | %.3f | %.3f | %.3f | %.1f | %.1f |\n", a, i, c, p, s, o, s / o, p / o }'
    done
  done
  rm -f "$dump"
done

if [ $picture = yes ]; then
  # One case where occlusion shows structure: a plume of clusters over a cratered slab.
  dump="$work/laser.dump"
  make_dump laser 560000 1 "$dump"
  view="view 80 70 zoom 1.3"
  lammps_frame 2 1280 720 yes "$dump" 1 "$work/pic_lmp" >/dev/null
  osao_frame 2 1280 720 "$dump" "$work/pic_osao" >/dev/null || true  # one frame: no timing
  out=docs/images/dump_image_vs_osao.png
  # The part of each picture that holds the atoms, at full resolution.
  oiiotool "$work/pic_lmp/img.000000000.png" --ch R,G,B --cut 640x600+320+60 \
    "$work/pic_osao/f.000000000.png" --ch R,G,B --cut 640x600+320+60 --mosaic 2x1 -o "$out"
  echo "picture: $out (left dump image ssao, right osao fragment AO)"
fi
echo "frames: $work"
