#!/usr/bin/env bash
# The GPU path checked in one prepared run (issue 35), at most 8 minutes on a 16-core GPU node
# from a clean checkout:
#   1. builds Release (everything the checks use) into build-gpu/;
#   2. runs the GL tests (ctest -L gl, -L image, the MPI render tests on 2 ranks, one stock
#      LAMMPS deck through osao-lammps) on the NVIDIA EGL device, every context on it
#      (OSAO_EGL_DEVICE: another device is an error, not a fallback);
#   3. renders a fixed set of scenes (stock LAMMPS decks through osao-lammps: melt, a triclinic
#      melt, Gay-Berne ellipsoids, the peptide's bonds, each AO mode, volume_gen gpu and cpu,
#      queue 0 and 2, opacity, fsaa) on the GPU and on Mesa's llvmpipe, and compares each pair
#      (image_check same, tolerance below), the difference images beside;
#   4. times table10 (2M and 11.8M among its scenes), wait_bench (the simulation's wait per
#      frame) and render_bench (the AO's cost against `ao off`);
#   5. writes all of it (card, driver, date, command, each check, the numbers) to one file,
#      $OUT/gpu_run.md (the device machine's tool collects $OUT), else bench/gpu_run.md; the
#      logs and difference images go to gpu_run/ beside it (gpu_run.tar.gz under $OUT).
# They run in the order 1, 3, 4, 2 (a stuck test must not cost the checks only a GPU gives),
# and the file is written wherever the run stops. On a GPU machine without osao's dependencies
# (the ones lent here), --bundle takes the place of step 1 (bench/gpu_bundle.sh).
# Without an NVIDIA device it stops, unless --allow-any: then the same flow runs on llvmpipe,
# the pairs compare llvmpipe with its CPU passes (the default there) against llvmpipe with them
# off (OSAO_CPU_PASSES=no: the GL passes a GPU takes), and the timings use smaller runs.
#
# Usage: bench/gpu.sh [--allow-any] [--tiny] [--bundle FILE | --references DIR]
#   --allow-any: run on whatever EGL gives when no NVIDIA device is listed (llvmpipe), saying so
#   --tiny:      CI's run (ctest gpu_script): no ctest inside, three scenes, the benchmarks at
#                toy sizes; seconds
#   --bundle FILE: use what bench/gpu_bundle.sh packed (a build, the libraries and files it
#                needs, llvmpipe's pictures of the scenes) on a machine that has none of osao's
#                dependencies: unpacked at /tmp/osao-gpu, its libraries used where the
#                machine's own are missing or too old, its files linked where the machine has
#                nothing at their paths; the scenes are compared with its pictures when the
#                machine has no llvmpipe (docs/benchmarks.md, "The GPU run")
#   --references DIR: draw only the scenes on llvmpipe into DIR (gpu_bundle.sh calls this)
#   BUILD=DIR:   use an existing build in DIR (with its tests) instead of building build-gpu/
#   JOBS=N:      parallel build and ctest jobs (default: the core count)
#   BUDGET_S=S:  the whole run within S seconds: a step that would start later is skipped (said
#                in the file), one that runs past it is stopped; the file is written either way
# Exit status: 0 when every check passed, 1 when one failed (the file says which), 2 on usage.
set -uo pipefail
cd "$(dirname "$0")/.."
src=$(pwd)
started=$(date +%s)
allow_any=no tiny=no bundle="" references=""
args=("$@")
while [ $# -gt 0 ]; do
  case $1 in
    --allow-any) allow_any=yes ;;
    --tiny) tiny=yes ;;
    --bundle | --references)
      [ $# -ge 2 ] || { echo "gpu.sh: $1 needs a file or folder" >&2; exit 2; }
      [ "$1" = --bundle ] && bundle=$2 || references=$2
      shift ;;
    *) echo "gpu.sh: unknown argument '$1' (--allow-any, --tiny, --bundle FILE, --references DIR)" >&2; exit 2 ;;
  esac
  shift
done
set -- "${args[@]}"
jobs=${JOBS:-$(nproc)}
# With a bundle (a GPU machine's one call) the run is bounded unless told otherwise.
budget=${BUDGET_S:-0}
[ -n "$bundle" ] && [ -z "${BUDGET_S:-}" ] && budget=480
side=""
say() {
  echo "gpu.sh: $*" >&2
  [ -n "$side" ] && [ -d "$side" ] && echo "$*" >>"$side/said.txt"
  return 0
}
# A stop before the end still writes the file (what was checked, what gpu.sh said, why it
# stopped): on a GPU machine's one call that file is all that comes back.
fail() {
  echo "gpu.sh: $*" >&2
  if [ -n "$side" ] && [ -d "$side" ]; then
    stopped=$*
    write_result
  fi
  exit 1
}

out_dir=${OUT:-bench}
mkdir -p "$out_dir" || fail "cannot create $out_dir"
out_dir=$(cd "$out_dir" && pwd)
result=$out_dir/gpu_run.md
rm -rf "$out_dir/gpu_run" && mkdir -p "$out_dir/gpu_run/logs" "$out_dir/gpu_run/diff" ||
  fail "cannot create $out_dir/gpu_run"
side=$out_dir/gpu_run
touch "$side/.started"
checks=$side/checks.txt numbers=$side/numbers.md
: >"$checks" && : >"$numbers"
stopped="" renderer_a="" renderer_b="" gpu=no bundle_note=""
# The tolerance (docs/benchmarks.md): a channel may differ by TOL (float rounding between
# drivers moves 8-bit colours by a unit or two, the AO's trilinear fetches by a little more), and
# MAX_SHARE per mille of the pixels by more (silhouette pixels that one rasterizer covers and
# the other does not).
tol=${TOL:-4} max_permille=${MAX_PERMILLE:-5}
w=320 h=240 max_pixels=$((320 * 240 * ${MAX_PERMILLE:-5} / 1000))
card=$(timeout 20 nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null | head -1)
# ---- 5. The file (written at the end, or where the run stops) --------------------------------
write_result() {
  local failed passed
  failed=$(grep -c '^FAIL' "$checks")
  passed=$(grep -c '^PASS' "$checks")
  {
    echo "## bench/gpu.sh on $(cat /proc/sys/kernel/hostname): ${card:-no nvidia-smi (no NVIDIA driver)}"
    echo
    echo "- Date: $(date -u '+%Y-%m-%d %H:%M UTC'); wall time $(($(date +%s) - started)) s; CPU: $(nproc) cores, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
    echo "- Command: \`bench/gpu.sh ${args[*]}\`; commit $commit"
    [ -n "$bundle_note" ] && echo "- Built elsewhere: $bundle_note"
    [ -n "$stopped" ] && echo "- **STOPPED before the end:** $stopped"
    local not_gpu=""
    [ $gpu = no ] && not_gpu="; NOT A GPU (--allow-any)"
    echo "- Device A (tests, scenes, timings): ${renderer_a:-none found}${not_gpu}"
    echo "- Device B (the scenes' reference): ${renderer_b:-none}"
    echo "- Every osao context of a step ran on its device: OSAO_EGL_DEVICE names it, and a"
    echo "  device that cannot be opened is an error, not a fallback."
    echo "- Pictures: A against B within $tol per channel (8-bit) on all but $max_permille per mille"
    echo "  of the pixels ($max_pixels of ${w}x${h}); every differing pixel drawn in gpu_run/diff/NAME.diff.png"
    echo "- Load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo
    echo "### Checks: $passed passed, $failed failed"
    echo
    echo "| result | check | time | note |"
    echo "|---|---|---|---|"
    sed 's/^/| /' "$checks"
    cat "$numbers"
    echo
    echo "### What gpu.sh said"
    echo
    echo '```'
    cat "$side/said.txt" 2>/dev/null
    echo '```'
  } >"$result"
  # The device tool brings back at most 8 files from $OUT: the logs, pictures and differences
  # go back as one archive there.
  if [ -n "${OUT:-}" ]; then
    tar -C "$out_dir" -czf "$out_dir/gpu_run.tar.gz" gpu_run
  fi
}
unset OSAO_EGL_DEVICE OSAO_CPU_PASSES  # the script sets them per step
examples=/usr/share/lammps/examples
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD 2>/dev/null || echo ' (with changes)')"

skip() { echo "SKIP | $1 | | $2" >>"$checks"; say "skipped $1: $2"; }

# ---- 0. The bundle (bench/gpu_bundle.sh) -----------------------------------------------------
reference_dir="" bundle_note=""
if [ -n "$bundle" ]; then
  broot=${BUNDLE_ROOT:-/tmp/osao-gpu}
  [ -f "$bundle" ] || fail "no bundle $bundle (bench/gpu_bundle.sh writes one)"
  if [ -e "$broot" ] && [ ! -f "$broot/.osao-gpu-bundle" ]; then
    fail "$broot exists and is not a bundle's; remove it or set BUNDLE_ROOT"
  fi
  say "unpacking $bundle at $broot"
  rm -rf "$broot/lib" "$broot/root" "$broot/references" "$broot/lib-active"
  mkdir -p "$broot" && tar -xzf "$bundle" -C "$broot" || fail "cannot unpack $bundle at $broot"
  build=$(sed -n 's/^build: //p' "$broot/BUNDLE.txt")
  bundle_source=$(sed -n 's/^source: //p' "$broot/BUNDLE.txt")
  # The build's sources are this checkout (the same files, sent beside the bundle).
  [ "$bundle_source" = "$broot/src" ] && ln -sfn "$src" "$broot/src"
  [ -d "$build" ] || fail "the bundle's build $build is not there (packed with BUILD= on another machine?)"
  # The build's sources are these files: the sum over them as gpu_bundle.sh took it.
  if ! command -v sha256sum >/dev/null; then
    skip "the bundle was built from this checkout's files" "no sha256sum here"
  elif [ -f "$broot/sources.sha256" ]; then
    if (cd "$src" && sha256sum --quiet -c "$broot/sources.sha256" >"$side/logs/sources.log" 2>&1); then
      echo "PASS | the bundle was built from this checkout's files | | $(wc -l <"$broot/sources.sha256") files, sha256" >>"$checks"
    else
      echo "FAIL | the bundle was built from this checkout's files | | $(grep -c FAILED "$side/logs/sources.log") differ (log: gpu_run/logs/sources.log): the results are the bundle's build, not this checkout's" >>"$checks"
      say "the checkout differs from the bundle's sources (gpu_run/logs/sources.log)"
    fi
  fi
  BUILD=$build
  commit="$(sed -n 's/^commit: //p' "$broot/BUNDLE.txt") (bundle packed $(sed -n 's/^date: //p' "$broot/BUNDLE.txt"))"
  # Its files at the paths the build and tests name, only where this machine has nothing.
  placed=() kept=() unplaced=()
  for p in $(sed -n 's/^places: //p' "$broot/BUNDLE.txt"); do
    [ -e "$broot/root$p" ] || continue
    if [ -e "$p" ]; then
      kept+=("$p")
    else
      # Not fatal (a read-only /usr): the steps that need the file fail, and say so.
      if mkdir -p "$(dirname "$p")" 2>/dev/null && ln -s "$broot/root$p" "$p" 2>/dev/null; then
        placed+=("$p")
      else
        unplaced+=("$p")
      fi
    fi
  done
  # CTest's commands name the packing machine's CMake (/usr/bin/cmake): this machine's own.
  if [ ! -e /usr/bin/cmake ] && command -v cmake >/dev/null; then
    ln -s "$(command -v cmake)" /usr/bin/cmake && placed+=("/usr/bin/cmake (this machine's cmake)")
  fi
  say "linked at their paths: ${placed[*]:-none}; this machine's own kept: ${kept[*]:-none}"
  [ ${#unplaced[@]} -eq 0 ] || say "warning: could not link (read-only?): ${unplaced[*]}"
  # Its libraries: those the machine lacks, then those whose machine's copy is too old for a
  # program (ldd: "version ... not found"), until every program resolves.
  active=$broot/lib-active
  mkdir -p "$active"
  export LD_LIBRARY_PATH=$active${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
  for d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
    [ -d "$d" ] && LD_LIBRARY_PATH=$LD_LIBRARY_PATH:$d
  done
  ldconfig=$(command -v ldconfig || ls /sbin/ldconfig /usr/sbin/ldconfig 2>/dev/null | head -1)
  [ -n "$ldconfig" ] || say "warning: no ldconfig: every library of the bundle is used, the machine's own for none"
  known=$([ -n "$ldconfig" ] && "$ldconfig" -p 2>/dev/null | awk '{print $1}' | sort -u)
  for l in "$broot"/lib/*; do
    grep -qxF "$(basename "$l")" <<<"$known" || ln -sf "$l" "$active/"
  done
  # glvnd's loader and dispatcher belong together: all the bundle's where one is missing.
  if [ -n "$(ls "$active"/libEGL.so.1 "$active"/libGLdispatch.so.0 "$active"/libOpenGL.so.0 2>/dev/null)" ]; then
    for l in libEGL.so.1 libGLdispatch.so.0 libOpenGL.so.0; do
      [ -f "$broot/lib/$l" ] && ln -sf "$broot/lib/$l" "$active/"
    done
  fi
  for round in 1 2 3 4 5; do
    missing=$(xargs -a "$broot/elves" -d '\n' -n 20 ldd 2>&1 |
      sed -n 's/^\s*\([^ ]*\) => not found$/\1/p; s/^.*: \(\/[^:]*\): version .* not found.*/\1/p' | sort -u)
    [ -z "$missing" ] && break
    linked=0
    for m in $missing; do
      n=$(basename "$m")
      if [ -f "$broot/lib/$n" ] && [ ! -e "$active/$n" ]; then ln -sf "$broot/lib/$n" "$active/" && linked=1; fi
    done
    [ $linked = 1 ] || break
  done
  if [ -n "$missing" ]; then
    xargs -a "$broot/elves" -d '\n' -n 20 ldd 2>&1 | grep 'not found' | sort -u | head -20 >&2
    fail "the bundle's programs do not load here (above: what is missing); glibc older than $(sed -n 's/^packed on: [^,]*, \([^ ]*\) glibc.*/\1/p' "$broot/BUNDLE.txt") cannot be helped by the bundle"
  fi
  say "libraries from the bundle: $(ls "$active" | wc -l) (the machine's own for the rest)"
  # NVIDIA's EGL vendor file where the driver is mounted rather than installed (glvnd looks in
  # /usr/share/glvnd and /etc/glvnd only).
  if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ] &&
    ! ls /usr/share/glvnd/egl_vendor.d/*nvidia* /etc/glvnd/egl_vendor.d/*nvidia* >/dev/null 2>&1; then
    vendors=$(ls /usr/local/nvidia/share/glvnd/egl_vendor.d/*.json 2>/dev/null | tr '\n' ':')
    if [ -z "$vendors" ] && ls /usr/local/nvidia/lib64/libEGL_nvidia.so.0 /usr/lib/x86_64-linux-gnu/libEGL_nvidia.so.0 >/dev/null 2>&1; then
      # The driver's EGL library without its vendor file: glvnd's own format, written here.
      printf '{ "file_format_version" : "1.0.0", "ICD" : { "library_path" : "libEGL_nvidia.so.0" } }\n' >"$broot/10_nvidia.json"
      vendors=$broot/10_nvidia.json:
    fi
    if [ -n "$vendors" ]; then
      export __EGL_VENDOR_LIBRARY_FILENAMES=${vendors%:}
      say "EGL vendor files: $__EGL_VENDOR_LIBRARY_FILENAMES"
    fi
  fi
  # OpenMPI refuses to start, even on one node and as a singleton (a program run without
  # mpiexec, as lmp is), when its remote launcher (ssh, rsh) is not on PATH, though it never
  # calls it here: an image without ssh gets a program that exists.
  if [ -z "${OMPI_MCA_plm_rsh_agent:-}" ] && ! command -v ssh >/dev/null && ! command -v rsh >/dev/null; then
    export OMPI_MCA_plm_rsh_agent=false
    say "no ssh or rsh: OMPI_MCA_plm_rsh_agent=false (OpenMPI launches on this node only)"
  fi
  # One node, two or three ranks: shared memory only. The bundle's plugins for networks (UCX,
  # libfabric, verbs) would meet the machine's own versions of those libraries, and the
  # single-copy path (CMA) and PMIx's shared-memory store fail in some sandboxes.
  for v in OMPI_MCA_pml=ob1 OMPI_MCA_btl=self,vader OMPI_MCA_mtl=^ofi,psm,psm2 OMPI_MCA_osc=^ucx \
    OMPI_MCA_btl_vader_single_copy_mechanism=none PMIX_MCA_gds=hash; do
    name=${v%%=*}
    [ -n "${!name:-}" ] || export "$v"
  done
  reference_dir=$broot/references
  bundle_note="bundle $(basename "$bundle") ($(ls "$active" | wc -l) of its libraries used; linked: ${placed[*]:-none})"
fi

# ---- 1. Build -------------------------------------------------------------------------------
if [ -n "${BUILD:-}" ]; then
  build=$BUILD
else
  build=build-gpu
  for tool in cmake ninja c++ ctest; do
    command -v $tool >/dev/null || fail "$tool not found; scripts/setup installs the build tools and libraries"
  done
  say "building Release in $build ($jobs jobs; log $side/logs/build.log)"
  t=$(date +%s)
  {
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release &&
      cmake --build "$build" --parallel "$jobs"
  } >"$side/logs/build.log" 2>&1 ||
    { tail -30 "$side/logs/build.log" >&2; fail "the build failed (log: $side/logs/build.log); scripts/setup lists the Debian packages it needs"; }
  echo "build: $(($(date +%s) - t)) s" >>"$side/logs/stages.txt"
fi
build=$(cd "$build" && pwd) || fail "no build directory $build"
bin() { echo "$build/$1"; }
table10=$(bin bench/table10) wait_bench=$(bin bench/wait_bench) render_bench=$(bin bench/render_bench)
image_check=$(bin tests/image_check) lammps=$(bin adaptor/lammps/osao-lammps)
for p in "$table10" "$wait_bench" "$render_bench" "$image_check"; do
  [ -x "$p" ] || fail "$p not found: build all targets (leave BUILD unset, or give a full build in BUILD)"
done
[ -x "$lammps" ] || lammps=""  # no LAMMPS here: the scenes are skipped, said below

# ---- Which EGL device is which --------------------------------------------------------------
# EGL lists every vendor's devices (NVIDIA's, Mesa's software one); OSAO_EGL_DEVICE=D takes
# device D exactly (render/egl_context.cpp), so each probe and each later step is on D.
nv="" sw="" nv_renderer="" sw_renderer="" first_renderer=""
# What the renderers' names hold; GPU_NAME=llvmpipe SOFTWARE_NAME=none take the GPU's branch on
# llvmpipe, as a GPU machine without Mesa would (a check of the script, not of a GPU).
gpu_name=${GPU_NAME:-NVIDIA} software_name=${SOFTWARE_NAME:-llvmpipe}
for ((d = 0; d < 16; ++d)); do
  if ! line=$(OSAO_EGL_DEVICE=$d timeout 60 "$table10" --renderer 2>&1); then
    case $line in
      *"asks for EGL device"*) break ;;  # past the last device
      *) say "EGL device $d cannot be used: $line"; continue ;;
    esac
  fi
  say "EGL device $d: $line"
  [ -z "$first_renderer" ] && first_renderer=$line
  if [ -z "$nv" ] && [[ $line == *"$gpu_name"* ]]; then nv=$d nv_renderer=$line; fi
  if [ -z "$sw" ] && [[ $line == *"$software_name"* ]]; then sw=$d sw_renderer=$line; fi
done
if [ -z "$first_renderer" ]; then
  # No device platform (Mesa's surfaceless only): let osao pick.
  first_renderer=$(timeout 60 "$table10" --renderer 2>&1) ||
    fail "no OpenGL context through EGL: $first_renderer"
fi
gpu=yes
if [ -n "$references" ]; then
  [ -n "$sw" ] || fail "--references draws on llvmpipe, and EGL lists no llvmpipe device here (${first_renderer})"
  gpu=no
elif [ -z "$nv" ]; then
  [ $allow_any = yes ] ||
    fail "no EGL device renders on an NVIDIA GPU (found: ${first_renderer}). Is the NVIDIA driver's EGL library installed (libnvidia-egl, /usr/share/glvnd/egl_vendor.d/10_nvidia.json)? --allow-any runs on llvmpipe instead."
  gpu=no
  say "--allow-any: no NVIDIA device; running on '${sw_renderer:-$first_renderer}', not a GPU"
fi
# env for the device under test (A) and the reference (B) of each pair
if [ $gpu = yes ]; then
  env_a=(env OSAO_EGL_DEVICE=$nv) renderer_a=$nv_renderer
  if [ -n "$sw" ]; then
    env_b=(env OSAO_EGL_DEVICE=$sw) renderer_b=$sw_renderer
  else
    env_b=() renderer_b=""
  fi
elif [ -n "$references" ]; then
  env_a=() renderer_a=""
  env_b=(env OSAO_EGL_DEVICE=$sw) renderer_b=$sw_renderer
else
  env_a=(env ${sw:+OSAO_EGL_DEVICE=$sw}) renderer_a=${sw_renderer:-$first_renderer}
  env_b=(env ${sw:+OSAO_EGL_DEVICE=$sw} OSAO_CPU_PASSES=no) renderer_b="$renderer_a, CPU passes off (OSAO_CPU_PASSES=no)"
fi

# What osao's log says of a device: "GL_RENDERER, EGL device D of N" (the probe printed
# "GL_RENDERER (EGL device D of N)").
log_form() { echo "$1" | sed 's/ (\(EGL [^)]*\))$/, \1/'; }
expect_a=$(log_form "$renderer_a")
expect_b=$(log_form "${renderer_b%, CPU passes off*}")
# With a bundle, B is the bundle's pictures wherever this machine has no llvmpipe of its own
# (a GPU machine without Mesa) and also under --allow-any, so that the pictures carried are
# checked where they were drawn.
if [ -n "$reference_dir" ] && { [ ${#env_b[@]} -eq 0 ] || [ $gpu = no ]; }; then
  renderer_b="$(cat "$reference_dir/renderer.txt") on the machine that packed the bundle, the same binaries (its references/)"
  env_b=(reference)
fi

# A step's time limit: N seconds, or what is left of BUDGET_S if less.
limit() {
  local left=$((budget - ($(date +%s) - started)))
  if [ "$budget" -gt 0 ] && [ $left -lt "$1" ]; then echo $((left > 0 ? left : 1)); else echo "$1"; fi
}
# One check: its name, then the command; PASS or FAIL (with its log) goes to the list.
check() {
  local name=$1 log
  shift
  log=$side/logs/$(printf '%s' "$name" | tr -c 'A-Za-z0-9_.-' _).log
  local t=$(date +%s)
  # BUDGET_S: no step starts once the run's budget is spent (limit caps each step's timeout).
  if [ "$budget" -gt 0 ] && [ "$(limit 15)" -lt 15 ]; then
    skip "$name" "the run's time budget (BUDGET_S=$budget) was spent"
    return 0
  fi
  # A line "ON: ..." in the output (the renderer the step's osao log named) goes into the note.
  if "$@" >"$log" 2>&1; then
    echo "PASS | $name | $(($(date +%s) - t)) s | $(sed -n 's/^ON: //p' "$log" | head -1)" >>"$checks"
    say "PASS $name"
  else
    local rc=$?
    local why="exit $rc"
    [ $rc = 124 ] && why="ran past its time limit"
    why="$why; $(sed -n 's/^ON: //p' "$log" | head -1)"
    echo "FAIL | $name | $(($(date +%s) - t)) s | $why; log: gpu_run/logs/$(basename "$log")" >>"$checks"
    say "FAIL $name ($why): see $log"
    tail -15 "$log" >&2
  fi
}

# ---- 3. Scenes on both devices, compared ----------------------------------------------------
# name|deck (under /usr/share/lammps/examples)|osao keywords|extra deck lines before the fix
# (the AO is the default, vertex_cones, where the keywords do not say; the orthographic ones are
# where llvmpipe's CPU passes cull and shade, so --allow-any's pair differs in its path there)
# The ellipsoids' box is shrunk to 35x35 before the run: at the deck's own size they light ~2 %
# of the picture, so the allowance below (5 per mille) could pass a broken ellipsoid shader;
# squeezed they fill ~21 %.
examples=/usr/share/lammps/examples
scenes=(
  "melt_vertex_cones|melt/in.melt|ao vertex_cones|"
  "melt_fragment_cones|melt/in.melt|ao fragment_cones|"
  "melt_fragment|melt/in.melt|ao fragment|"
  "melt_vertex|melt/in.melt|ao vertex|"
  "melt_off|melt/in.melt|ao off|"
  "melt_volume_gpu|melt/in.melt|volume_gen gpu|"
  "melt_volume_cpu|melt/in.melt|volume_gen cpu|"
  "melt_queue0|melt/in.melt|queue 0|"
  "melt_queue2|melt/in.melt|queue 2|"
  "melt_opacity|melt/in.melt|opacity 1 0.4|"
  "melt_fsaa|melt/in.melt|fsaa yes|"
  "melt_ortho|melt/in.melt|projection ortho|"
  "melt_ortho_off|melt/in.melt|projection ortho ao off|"
  "melt_triclinic|melt/in.melt|box yes|change_box all triclinic|change_box all xy final 2 xz final -1.5 yz final 1 remap units box|"
  "ellipsoids|ellipse/in.ellipse.gayberne|zoom 1.9 box no|change_box all x final 0 35 y final 0 35 remap units box|"
  "peptide_bonds|peptide/in.peptide|zoom 3.5 diameter * 0.8 bond atom 0.3|"
)
[ $tiny = yes ] && scenes=("${scenes[11]}" "${scenes[13]}" "${scenes[15]}")
render_scene() {  # dir deck keywords extra expected-renderer env...
  local dir=$1 deck=$2 keys=$3 extra=$4 expect=$5
  shift 5
  local fix="${extra}fix viz all osao 1 @OUT@/frame.*.png size $w $h $keys"
  [[ $deck == peptide* ]] && fix="${extra}fix viz peptide osao 1 @OUT@/frame.*.png size $w $h $keys"
  "$@" timeout "$(limit 120)" cmake -DLMP="$lammps" -DDECK="$examples/$deck" -DOUT="$dir" "-DFIX=$fix" \
    -DRUN=0 -DFRAMES=frame.000000000.png -DCHECK="$image_check" -P "$src/tests/lammps/run_stock.cmake" ||
    return 1
  echo "ON: $expect (OSAO_EGL_DEVICE)"
}
# Once per device: osao's own log in a LAMMPS run names the renderer it drew on, which must be
# the one OSAO_EGL_DEVICE named (the scenes' runs log through LAMMPS, which does not say).
renderer_said() {  # dir expected-renderer env...
  local dir=$1 expect=$2 on
  shift 2
  rm -rf "$dir" && mkdir -p "$dir" || return 1
  printf '%s\n' "units lj" "atom_style atomic" "lattice fcc 0.8442" "region box block 0 4 0 4 0 4" \
    "create_box 1 box" "create_atoms 1 box" "mass 1 1.0" "pair_style lj/cut 2.5" \
    "pair_coeff 1 1 1.0 1.0 2.5" "fix viz all osao 1 $dir/f.*.png size 64 48 log $dir/osao.log" \
    "run 0" >"$dir/in.lj"
  (cd "$dir" && "$@" timeout "$(limit 60)" "$lammps" -in in.lj -log none -screen none) || return 1
  # "osao: rendering the steps the caller hands over to ... (GL_RENDERER, EGL device D of N)"
  on=$(sed -n 's/.*rendering [^(]* to [^(]* (\(.*\))$/\1/p' "$dir/osao.log" | head -1)
  echo "ON: ${on:-osao.log names no renderer}"
  [[ $on == "$expect"* ]] || { echo "gpu.sh: osao drew on '$on', not on '$expect'" >&2; return 1; }
}
compare_scene() {  # name: the check against the tolerance, then every differing pixel drawn
  local a=$side/scenes/$1/a/frame.000000000.png b=$side/scenes/$1/b/frame.000000000.png rc=0
  local said
  said=$("$image_check" same "$a" "$b" $tol $max_pixels) || rc=$?
  echo "$said"
  # "A vs B: N pixels differ by more than TOL (largest difference L)" into the table
  echo "ON: ${said##*: }"
  # Tolerance 0 writes B's .diff.png and .report.txt beside it whenever a pixel differs.
  "$image_check" same "$a" "$b" 0 0 >/dev/null 2>&1 || true
  [ -f "${b%.png}.diff.png" ] && cp "${b%.png}.diff.png" "$side/diff/$1.diff.png"
  [ -f "${b%.png}.report.txt" ] && cp "${b%.png}.report.txt" "$side/diff/$1.report.txt"
  return $rc
}
take_reference() {  # name: the bundle's picture of the scene as B's frame
  mkdir -p "$side/scenes/$1/b" && cp "$reference_dir/$1.png" "$side/scenes/$1/b/frame.000000000.png" &&
    echo "ON: the bundle's references/$1.png"
}
if [ -n "$references" ]; then
  mkdir -p "$references" || fail "cannot create $references"
  echo "$expect_b" >"$references/renderer.txt"
fi
if [ -z "$lammps" ]; then
  skip "scenes" "osao-lammps was not built (no LAMMPS: Debian's liblammps-dev)"
elif [ ! -d "$examples" ]; then
  skip "scenes" "$examples is missing (Debian package lammps-examples)"
elif [ ${#env_b[@]} -eq 0 ]; then
  skip "scenes" "no llvmpipe EGL device beside the GPU (Mesa's libegl-mesa0 installs it)"
else
  [ -n "$references" ] || check "osao-lammps on A names its renderer" renderer_said "$side/said_a" "$expect_a" "${env_a[@]}"
  [ "${env_b[0]}" = reference ] || check "osao-lammps on B names its renderer" renderer_said "$side/said_b" "$expect_b" "${env_b[@]}"
  rm -rf "$side/said_a" "$side/said_b"
  for s in "${scenes[@]}"; do
    IFS='|' read -r name deck keys extra <<<"$s"
    extra_lines=${s#*|*|*|}  # the deck lines, '|'-separated as run_stock.cmake takes them
    if [ -n "$references" ]; then  # the bundle's pictures: B alone, into the folder given
      check "render $name on B" render_scene "$side/scenes/$name/b" "$deck" "$keys" "$extra_lines" "$expect_b" "${env_b[@]}" &&
        cp "$side/scenes/$name/b/frame.000000000.png" "$references/$name.png"
      continue
    fi
    check "render $name on A" render_scene "$side/scenes/$name/a" "$deck" "$keys" "$extra_lines" "$expect_a" "${env_a[@]}"
    if [ "${env_b[0]}" = reference ]; then
      check "$name on B: the bundle's picture" take_reference "$name"
    else
      check "render $name on B" render_scene "$side/scenes/$name/b" "$deck" "$keys" "$extra_lines" "$expect_b" "${env_b[@]}"
    fi
    if [ -f "$side/scenes/$name/a/frame.000000000.png" ] && [ -f "$side/scenes/$name/b/frame.000000000.png" ]; then
      check "compare $name (A against B)" compare_scene "$name"
      cp "$side/scenes/$name/a/frame.000000000.png" "$side/diff/$name.a.png"
    fi
  done
  [ $tiny = yes ] || tar -C "$side" -czf "$side/scenes.tar.gz" scenes  # every frame and log
  rm -rf "$side/scenes"
fi

if [ -n "$references" ]; then
  grep '^FAIL' "$checks" >&2 && fail "a reference could not be drawn (logs: $side/logs)"
  say "the scenes drawn on $expect_b into $references"
  exit 0
fi

# ---- 4. Timings on device A -----------------------------------------------------------------
timing() {  # title limit command...
  local title=$1 limit=$2
  shift 2
  {
    echo
    echo "### $title"
    echo
    echo "\`$*\`"
    echo
    echo '```'
  } >>"$numbers"
  rm -f "$side/logs/timing.out"
  check "$title" timeout "$(limit "$limit")" bash -c '"$@" >"$0.out"' "$side/logs/timing" "$@"
  cat "$side/logs/timing.out" >>"$numbers" 2>/dev/null
  echo '```' >>"$numbers"
}
if [ $tiny = yes ]; then
  table_args=(--tiny) wait_args=(20000 --frames 2 --work 1) render_args=(2000 --frames 1)
elif [ $gpu = yes ]; then
  table_args=(--frames 20 --warmup 3) wait_args=(2000000 --frames 10 --work 20)
  # 500,000 fcc and random: issue 32's AO-cost target (at most +10 % against `ao off` on a GPU).
  render_args=(500000 2000000 --frames 5 --ao all --scene all)
else  # llvmpipe on a CPU: the same runs, shortened, laser big (11.8M) left out
  table_args=(--frames 2 --warmup 1 --only protein,nial,capsid,laser_cross,argon)
  wait_args=(2000000 --frames 3 --work 20) render_args=(2000000 --frames 2 --ao all --scene fcc)
fi
timing "table10" 240 "${env_a[@]}" "$table10" "${table_args[@]}"
timing "The simulation's wait per frame (wait_bench)" 120 "${env_a[@]}" "$wait_bench" "${wait_args[@]}" --out "$side/wait_frames"
timing "The AO's cost against ao off (render_bench)" 180 "${env_a[@]}" "$render_bench" "${render_args[@]}" --out "$side/render_frames"
rm -rf "$side/wait_frames" "$side/render_frames"

# ---- 2. The GL tests on the device under test (after the scenes and timings: a stuck test ----
# must not cost the checks only a GPU run gives)
if [ -n "$references" ]; then
  :  # the scenes alone
elif [ $tiny = yes ]; then
  skip "ctest -L gl, -L image, mpi, lammps" "--tiny (ctest runs these tests itself)"
elif [ ! -f "$build/CTestTestfile.cmake" ]; then
  skip "ctest" "$build has no tests (built with -DOSAO_BUILD_TESTS=OFF)"
else
  # A test that hangs must not take the run's budget with it: 60 s each on a GPU.
  per_test=120
  [ $gpu = yes ] && per_test=60
  ct=(ctest --test-dir "$build" --output-on-failure --timeout $per_test -j "$jobs")
  on_a() { echo "ON: every context on $expect_a (OSAO_EGL_DEVICE)"; "$@"; }
  check "ctest -L gl" on_a timeout "$(limit 150)" "${env_a[@]}" "${ct[@]}" -L gl
  check "ctest -L image" on_a timeout "$(limit 100)" "${env_a[@]}" "${ct[@]}" -L image
  # The 2-rank MPI renders (and the 1-rank ones they are compared with): both ranks on device A.
  check "ctest -L mpi, 1 and 2 ranks" on_a timeout "$(limit 100)" "${env_a[@]}" "${ct[@]}" -L mpi -R '_[12]_|_[12]$'
  check "ctest lammps_melt_triclinic (osao-lammps, 1 and 2 ranks)" on_a timeout "$(limit 100)" "${env_a[@]}" "${ct[@]}" -R '^lammps_melt_triclinic_'
fi
# The pictures of a failed picture test (NAME.diff.png, NAME.report.txt, the frames) come back.
find "$build/tests/output" "$build/adaptor/lammps/test-output" "$build/tests" -maxdepth 3 \
  -newer "$side/.started" \( -name '*.diff.png' -o -name '*.report.txt' \) 2>/dev/null | head -40 | while IFS= read -r f; do
  mkdir -p "$side/test-failures" && cp "$f" "$side/test-failures/$(echo "${f#$build/}" | tr / _)"
done

write_result
cat "$result"
failed=$(grep -c '^FAIL' "$checks")
[ -n "${OUT:-}" ] && rm -rf "$side" && side=$out_dir/gpu_run.tar.gz
say "results in $result, logs and difference images in $side ($(($(date +%s) - started)) s)"
if [ "$failed" -gt 0 ]; then
  say "$failed check(s) failed: the table in $result names each and its log"
  exit 1
fi
