#!/usr/bin/env bash
# The pictures of two builds side by side: every scene (osao-render of files the stock LAMMPS
# decks write, bench/picture_audit_scenes.txt; fix osao on stock decks, 1 and 2 ranks, below)
# drawn by the build of BASE and by this build, and each picture's differing pixels counted, with
# a difference image (oiiotool --diff) for each that differs. Every difference is to be looked at:
# one the change meant, or a regression. A colour map's scale halved once passed every test and
# showed here (docs/testing.md).
# Usage: bench/picture_audit.sh BASE [REGEX]
#   BASE: a commit, built into WORK/base (a detached worktree; osao-render and osao-lammps), or
#   `none`: this build against itself (every picture the same: the script's own check, in CI).
#   REGEX: only the scenes whose names match it.
#   BUILD (default build): this build. WORK (default /tmp/osao-picture-audit): the inputs, both
#   builds' pictures (base/, this/), the differences (diff/) and report.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
base=${1:?usage: bench/picture_audit.sh BASE [REGEX] (BASE a commit, or none)}
pattern=${2:-.}
build=$(cd "${BUILD:-build}" && pwd)
work=${WORK:-/tmp/osao-picture-audit}
examples=/usr/share/lammps/examples
lmp=$(command -v lmp || true)
[ -n "$lmp" ] && [ -d "$examples/melt" ] || {
  echo "picture_audit.sh: needs Debian's lmp and lammps-examples (scripts/setup installs them)" >&2
  exit 1
}
for tool in "$build/adaptor/osao-render" "$build/adaptor/lammps/osao-lammps"; do
  [ -x "$tool" ] || { echo "picture_audit.sh: $tool not built (run scripts/build)" >&2; exit 1; }
done
mkdir -p "$work"

# The base build: a worktree of BASE, configured as scripts/build does, the two tools built.
base_build=$build
if [ "$base" != none ]; then
  git rev-parse --verify --quiet "$base^{commit}" >/dev/null ||
    { echo "picture_audit.sh: '$base' is no commit" >&2; exit 1; }
  tree=$work/base-tree
  git worktree remove --force "$tree" 2>/dev/null || rm -rf "$tree"
  git worktree add --detach --quiet "$tree" "$base"
  trap 'git -C "$root" worktree remove --force "$tree"' EXIT
  cmake -S "$tree" -B "$tree/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$work/base-build.log"
  cmake --build "$tree/build" -j2 --target osao-render osao-lammps >>"$work/base-build.log" ||
    { tail -20 "$work/base-build.log" >&2; exit 1; }
  # Formats other than PNG come from a module built beside the library (if BASE has it).
  cmake --build "$tree/build" -j2 --target osao_oiio >>"$work/base-build.log" 2>&1 || true
  base_build=$tree/build
fi

# The inputs: dumps and data files of short runs of Debian's LAMMPS (made once per WORK).
in=$work/inputs
if [ ! -f "$in/done" ]; then
  rm -rf "$in" && mkdir -p "$in"
  cat >"$in/in.melt" <<'EOF'
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 8 0 8 0 8
create_box 2 box
create_atoms 1 box
set type 1 type/fraction 2 0.3 12345
mass * 1.0
velocity all create 3.0 87287 loop geom
pair_style lj/cut 2.5
pair_coeff * * 1.0 1.0 2.5
neighbor 0.3 bin
fix 1 all nve
compute pe all pe/atom
dump d all custom 100 melt.dump id type x y z vx vy vz c_pe
run 100
undump d
change_box all triclinic
change_box all xy final 2.0 xz final 1.0 remap units box
dump t all custom 50 tri.dump id type x y z vx c_pe
run 50
EOF
  for d in peptide micelle pour; do cp -r "$examples/$d" "$in/$d" && chmod -R u+w "$in/$d"; done
  # The peptide: 20 steps, its dump and its data file (bonds); micelle's data file after its two
  # runs; pour's grains at step 8000.
  sed 's/^run.*/dump d all custom 20 pep.dump id type x y z vx\nrun 20\nwrite_data pep.data/' \
    "$in/peptide/in.peptide" >"$in/peptide/in.audit"
  awk '{ print } END { print "write_data mic.data" }' "$in/micelle/in.micelle" >"$in/micelle/in.audit"
  awk '/^run/ && !done { print "dump d all custom 8000 pour.dump id type x y z radius";
                         print "run 8000"; done = 1; exit } { print }' \
    "$in/pour/in.pour" >"$in/pour/in.audit"
  (cd "$in" && "$lmp" -in in.melt -log none >melt.log </dev/null)
  for d in peptide micelle pour; do (cd "$in/$d" && "$lmp" -in in.audit -log none >log </dev/null); done
  # Step 0 of melt with a made-up column q: values alike but for their rounding (1 and the next
  # double) and one 2 (the auto range), and the same with NaN and inf among them (grey).
  awk 'BEGIN { f = 0 } /^ITEM: TIMESTEP/ { if (++f > 1) exit }
       /^ITEM: ATOMS/ { print "ITEM: ATOMS id type x y z q"; atoms = 1; next }
       atoms { n++; print $1, $2, $3, $4, $5, (n == 7 ? "2" : (n % 2 ? "1" : "1.0000000000000002")); next }
       { print }' "$in/melt.dump" >"$in/alike.dump"
  awk '/^ITEM: ATOMS/ { atoms = 1 } atoms && NF == 6 { n++; if (n % 5 == 0) $6 = "nan"; if (n % 7 == 0) $6 = "inf" }
       { print }' "$in/alike.dump" >"$in/nan.dump"
  touch "$in/done"
fi

# A scene that this build fails is an error of the audit; the base build may refuse what it did not
# know yet (a keyword, an element), which is said and compared as a missing picture.
failures=0 side=this
failed() {
  echo "$side: $1"
  [ "$side" = this ] && failures=$((failures + 1))
  return 0
}

# osao-render's scenes: NAME|FILE (under inputs)|keywords, into OUT/NAME/.
render_scenes() {  # build out
  local name file args
  while IFS='|' read -r name file args; do
    [[ -z "$name" || "$name" == \#* || ! "$name" =~ $pattern ]] && continue
    rm -rf "$2/$name" && mkdir -p "$2/$name"
    local output="output '$2/$name/f.*.png'"
    [[ "$args" == *"output "* ]] && output="" && args=${args//output f./output $2\/$name\/f.}
    (cd "$in" && set -f && eval "\"\$1/adaptor/osao-render\" \"$file\" $args $output") >"$2/$name/log" 2>&1 ||
      failed "$name: osao-render failed (rc $?; $2/$name/log)"
  done <"$root/bench/picture_audit_scenes.txt"
}

# fix osao's scenes: a stock deck with lines before its last run, cut to STEPS.
lammps_scene() {  # build out name example deck steps ranks extra
  local name=$3 dir=$2/$3
  [[ "$name" =~ $pattern ]] || return 0
  rm -rf "$dir" && cp -r "$examples/$4" "$dir" && chmod -R u+w "$dir"
  awk -v steps="$6" -v extra="$8" '{ lines[NR] = $0; if ($1 == "run") last = NR }
    END { for (i = 1; i < last; ++i) print lines[i]; print extra; print "run " steps }' \
    "$dir/$5" >"$dir/in.audit"
  local cmd=("$1/adaptor/lammps/osao-lammps" -in in.audit -log log.lammps)
  [ "$7" -gt 1 ] && cmd=(mpirun --allow-run-as-root --oversubscribe -n "$7" "${cmd[@]}")
  (cd "$dir" && timeout 300 "${cmd[@]}" </dev/null >stdout 2>&1) ||
    failed "$name: LAMMPS failed (rc $?; $dir/log.lammps)"
}
lammps_scenes() {  # build out
  lammps_scene "$1" "$2" melt_cb melt in.melt 50 1 "compute pe all pe/atom
fix viz all osao 50 f.*.png color_by c_pe viridis auto legend yes label \"pe {step}\" at top_right"
  lammps_scene "$1" "$2" melt_label melt in.melt 50 1 "variable t equal temp
fix viz all osao 50 f.*.png label \"T = {v_t:%.3f}\" at bottom_right scalebar 3 sigma label \"bl\" at bottom_left"
  lammps_scene "$1" "$2" melt_dump_image melt in.melt 50 1 \
    "fix viz all osao 50 f.*.png axes yes 0.8 0.02 view 60 -30 adiam 1.2 acolor 1 skyblue backcolor white ssao yes 1 0.5"
  lammps_scene "$1" "$2" melt_triclinic melt in.melt 50 1 "change_box all triclinic
change_box all xy final 3.0 yz final 2.0 remap units box
fix viz all osao 50 f.*.png box yes"
  lammps_scene "$1" "$2" ellipse ellipse in.ellipse.gayberne 200 1 \
    "fix viz all osao 100 f.*.png color_by vx plasma auto legend yes"
  lammps_scene "$1" "$2" crack crack in.crack 600 1 "fix viz all osao 300 f.*.png"
  lammps_scene "$1" "$2" micelle micelle in.micelle 100 1 "group solvent type 1
fix viz all osao 100 f.*.png bond atom 0.3 opacity solvent 0.2"
  lammps_scene "$1" "$2" peptide peptide in.peptide 50 1 \
    "fix viz peptide osao 50 f.*.png size 400 300 zoom 2.2 bond atom 0.3 box no adiam * 0.8 fsaa yes color_by vx coolwarm -0.01 0.01 legend yes scalebar 5 A"
  lammps_scene "$1" "$2" peptide_water peptide in.peptide 50 1 \
    "fix clear all osao 50 t.*.png size 480 360 zoom 1.6 adiam * 0.8 bond atom 0.3 box no opacity all 0.1 opacity peptide 1"
  lammps_scene "$1" "$2" mpi_melt_cb melt in.melt 50 2 "compute pe all pe/atom
fix viz all osao 50 f.*.png color_by c_pe viridis auto legend yes"
  lammps_scene "$1" "$2" mpi_peptide_water peptide in.peptide 50 2 \
    "fix clear all osao 50 t.*.png size 480 360 zoom 1.6 adiam * 0.8 bond atom 0.3 box no opacity all 0.1 opacity peptide 1"
}

for side in base this; do
  b=$build  # `side` is failed()'s too
  [ $side = base ] && b=$base_build
  rm -rf "${work:?}/$side" && mkdir -p "$work/$side"
  render_scenes "$b" "$work/$side"
  lammps_scenes "$b" "$work/$side"
done

# Picture by picture: the pixels over 0 (oiiotool --diff), a difference image where any.
rm -rf "$work/diff" && mkdir -p "$work/diff"
report=$work/report.txt
echo "# picture audit: $base against $(git rev-parse --short HEAD)$(git diff --quiet || echo +changes), $(date -u '+%Y-%m-%d %H:%M UTC')" >"$report"
pictures=0 differing=0
while IFS= read -r picture; do
  rel=${picture#"$work/base/"} other=$work/this/${picture#"$work/base/"}
  pictures=$((pictures + 1))
  if [ ! -f "$other" ]; then
    echo "$rel: missing in this build's pictures" >>"$report" && differing=$((differing + 1))
    continue
  fi
  out=$(oiiotool --fail 0 --warn 0 "$picture" "$other" --diff 2>&1 || true)
  if ! grep -q '^PASS' <<<"$out"; then
    differing=$((differing + 1))
    over=$(sed -n 's/^ *\([0-9]*\) pixels .* over 0$/\1/p' <<<"$out" | head -1)
    echo "$rel: ${over:-?} pixels differ" >>"$report"
    oiiotool "$picture" "$other" --absdiff --mulc 8 -o "$work/diff/${rel//\//__}.png" 2>/dev/null || true
  fi
done < <(find "$work/base" -type f \( -name '*.png' -o -name '*.jpg' -o -name '*.tif' -o -name '*.exr' \) | sort)
# A picture that is all background (or one colour) in both builds differs nowhere: listed, as
# `ao_periodic yes` drew every sphere black for weeks while every audit said 0 differ.
blank=0
while IFS= read -r picture; do
  "$build/tests/image_check" nonblank "$picture" >/dev/null 2>&1 ||
    { echo "${picture#"$work/this/"}: blank in this build" >>"$report" && blank=$((blank + 1)); }
done < <(find "$work/this" -type f -name '*.png' | sort)
echo "$pictures pictures, $differing differ, $blank blank, $failures scenes failed in this build (report $report, difference images in $work/diff)" |
  tee -a "$report"
# Against itself every picture must be the same (the pictures are deterministic); against a base,
# differences are the audit's findings, to be looked at.
[ "$pictures" -gt 0 ] && [ "$failures" -eq 0 ] && { [ "$base" != none ] || [ "$differing" -eq 0 ]; }
