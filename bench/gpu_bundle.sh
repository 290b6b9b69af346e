#!/usr/bin/env bash
# Packs what bench/gpu.sh needs on a GPU machine that has none of osao's dependencies and can
# fetch nothing: the GPU machines lent here run a CUDA image with CMake and a compiler but no
# OpenImageIO, MPI, LAMMPS, Mesa or fonts, and reach no package registry. Run on the Debian 12
# machine where scripts/setup installed everything; it writes one file, which the GPU machine
# unpacks (bench/gpu.sh --bundle FILE):
#   build/       a Release build (objects left out), configured at /tmp/osao-gpu, the path it is
#                unpacked at there; its sources are the checkout's own, linked at /tmp/osao-gpu/src
#   lib/         every shared library its programs and OpenMPI load (glibc's own left out), of
#                which gpu.sh puts on LD_LIBRARY_PATH only those that the machine lacks or has
#                too old
#   root/        files the build and the tests name by absolute path (Debian's lmp, OpenMPI's
#                mpiexec, plugins and help files, the stock decks the tests read, the label
#                font), which gpu.sh links at those paths where the machine has nothing there
#   references/  llvmpipe's pictures of gpu.sh's scenes, drawn here by these very programs (the
#                GPU machine has no Mesa to draw them itself: LLVM alone is 100 MB), and the
#                renderer that drew them
#   BUNDLE.txt   what was packed: commit, date, this machine, the build's paths
# The programs that link OpenImageIO (its ~260 libraries are ~400 MB) stay out: the `oiio` and
# `adaptor` test executables, ao_suite, png_bench and the module for EXR, TIFF and JPEG frames.
#
# Usage: bench/gpu_bundle.sh [--tiny] [FILE]
#   FILE:   the bundle (default gpu-bundle.tar.gz in the checkout's root, which git ignores)
#   --tiny: gpu.sh --tiny's three scenes only (CI's check of this script)
#   BUILD=DIR: pack that build instead of building one at /tmp/osao-gpu (for a check on this
#              machine: its paths must then exist wherever the bundle is unpacked)
#   BUNDLE_ROOT=DIR: where the bundle is assembled (default /tmp/osao-gpu; must match gpu.sh's)
#   JOBS=N: parallel build jobs (default: the core count)
set -uo pipefail
cd "$(dirname "$0")/.."
src=$(pwd)
tiny=no out=$src/gpu-bundle.tar.gz
for a in "$@"; do
  case $a in
    --tiny) tiny=yes ;;
    -*) echo "gpu_bundle.sh: unknown option '$a' (--tiny)" >&2; exit 2 ;;
    *) out=$a ;;
  esac
done
fail() { echo "gpu_bundle.sh: $*" >&2; exit 1; }
say() { echo "gpu_bundle.sh: $*" >&2; }
root=${BUNDLE_ROOT:-/tmp/osao-gpu}
jobs=${JOBS:-$(nproc)}
case $out in /*) ;; *) out=$(pwd)/$out ;; esac
for tool in ldd ldconfig tar gzip git; do
  command -v $tool >/dev/null || fail "$tool not found"
done
# The assembly folder is emptied: only one that this script made (or none) is.
if [ -e "$root" ] && [ ! -f "$root/.osao-gpu-bundle" ]; then
  fail "$root exists and was not made by this script; remove it or set BUNDLE_ROOT"
fi
rm -rf "$root/lib" "$root/root" "$root/references" "$root/BUNDLE.txt" "$root/sources.sha256"
mkdir -p "$root/lib" "$root/root" "$root/references" || fail "cannot create $root"
touch "$root/.osao-gpu-bundle"

# ---- The build ----------------------------------------------------------------------------
if [ -n "${BUILD:-}" ]; then
  build=$(cd "$BUILD" && pwd) || fail "no build directory $BUILD"
  source_dir=$src
else
  # The sources copied to the path they will be linked at on the GPU machine, so that every
  # path the build records (tests' data, CTest's commands) holds there too.
  build=$root/build source_dir=$root/src
  rm -rf "$source_dir" && mkdir -p "$source_dir" || fail "cannot create $source_dir"
  git ls-files -z --cached --others --exclude-standard | grep -zv '^gpu-bundle' |
    tar --null -T - -cf - | tar -xf - -C "$source_dir" || fail "cannot copy the sources"
  say "building Release in $build ($jobs jobs)"
  {
    cmake -S "$source_dir" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release &&
      cmake --build "$build" --parallel "$jobs"
  } >"$root/build.log" 2>&1 || { tail -30 "$root/build.log" >&2; fail "the build failed (log: $root/build.log)"; }
fi

# ---- The programs and the libraries they load -----------------------------------------------
# (Tested on the whole output: under pipefail, `| grep -q` fails when the writer is cut off by
# grep's early exit, at random.)
elf() { [[ $(file -L "$1" 2>/dev/null) == *ELF* ]]; }
# glibc's own: every machine has them, and a copy would not match its ld.so.
glibc='^(ld-linux-x86-64\.so\.2|libc\.so\.6|libm\.so\.6|libdl\.so\.2|libpthread\.so\.0|librt\.so\.1|libresolv\.so\.2|libutil\.so\.1|libmvec\.so\.1|libanl\.so\.1)$'
# Files placed on the GPU machine at their own paths (where it has nothing there).
places=(/usr/bin/lmp /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf)
mpiexec=$(readlink -f "$(command -v mpiexec || true)" 2>/dev/null || true)
if [ -n "$mpiexec" ]; then
  # OpenMPI as Debian lays it out: its launcher, its plugins (MCA components, PMIx's) and the
  # help texts and settings it reads at run time.
  places+=(/usr/bin/mpiexec /usr/bin/mpirun /usr/bin/orted /usr/lib/x86_64-linux-gnu/openmpi/lib
    /usr/lib/x86_64-linux-gnu/pmix2 /usr/share/openmpi /usr/share/pmix /etc/openmpi)
fi
# The stock decks that the tests and the scenes read, each with its folder's data files.
decks=$(grep -ho '[A-Za-z0-9_]*/in\.[A-Za-z0-9_.-]*' "$src/tests/test_dump_image.cpp" \
  "$src/bench/gpu.sh" "$src/adaptor/lammps/CMakeLists.txt" | cut -d/ -f1 | sort -u)
for d in $decks; do
  [ -d /usr/share/lammps/examples/$d ] && places+=(/usr/share/lammps/examples/$d)
done
for p in "${places[@]}"; do
  [ -e "$p" ] || continue
  mkdir -p "$root/root$(dirname "$p")"
  # The files themselves, not Debian's alternatives links (the other machine has none).
  cp -rL "$p" "$root/root$p" || fail "cannot copy $p"
done
# The MCA plugins' headers, Java and Fortran bindings: not loaded by anything that runs.
rm -rf "$root/root/usr/lib/x86_64-linux-gnu/openmpi/lib/"{pkgconfig,*.mod,mpi.jar} 2>/dev/null

# Every ELF file to pack and to resolve: the build's programs and libraries that do not need
# OpenImageIO, and what root/ holds.
: >"$root/elves"
while IFS= read -r f; do
  elf "$f" || continue
  # Left out: what links OpenImageIO, and what does not load here either (a test's installed
  # copy whose libraries are elsewhere).
  deps=$(ldd "$f" 2>/dev/null)
  if [[ $deps == *libOpenImageIO* || $deps == *"not found"* ]]; then
    echo "${f#$build/}" >>"$root/left_out"
  else
    echo "$f" >>"$root/elves"
  fi
done < <(find "$build" -type f -perm -u+x -not -path '*/CMakeFiles/*' -not -path '*/test-output/*' \
  -not -name '*.cmake' -not -name '*.sh' -not -name '*.py'; find "$build" -name '*.so*' -type f -not -path '*/CMakeFiles/*')
find "$root/root" -type f | while IFS= read -r f; do elf "$f" && echo "$f"; done >>"$root/elves"
sort -u -o "$root/elves" "$root/elves"
# Their libraries (ldd gives the whole closure), the build's own excepted.
xargs -a "$root/elves" -d '\n' -n 20 ldd 2>/dev/null | awk '$2 == "=>" && $3 ~ /^\// {print $3}' |
  sort -u | while IFS= read -r lib; do
    name=$(basename "$lib")
    [[ $name =~ $glibc ]] && continue
    [[ $lib == "$build"/* ]] && continue
    cp -L "$lib" "$root/lib/$name" || echo "cannot copy $lib" >&2
  done
[ -s "$root/left_out" ] || echo "(none)" >"$root/left_out"

# ---- llvmpipe's pictures of the scenes ------------------------------------------------------
say "drawing the scenes' references on llvmpipe"
tiny_arg=()
[ $tiny = yes ] && tiny_arg=(--tiny)
BUILD=$build OUT=$root/references-run bench/gpu.sh --references "$root/references" "${tiny_arg[@]}" ||
  fail "the references could not be drawn (gpu.sh --references)"
rm -rf "$root/references-run"

# ---- What was packed ------------------------------------------------------------------------
{
  echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD 2>/dev/null || echo ' (with changes)')"
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "packed on: $(. /etc/os-release && echo "$PRETTY_NAME"), $(ldd --version | head -1 | sed 's/.* //') glibc, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
  echo "build: $build"
  echo "source: $source_dir"
  echo "references: $(cat "$root/references/renderer.txt")"
  echo "places: ${places[*]}"
  echo "left out (they link OpenImageIO or do not load here): $(sort -u "$root/left_out" | tr '\n' ' ')"
} >"$root/BUNDLE.txt"
rm -f "$root/left_out"
# The sources' sums, which gpu.sh checks against the checkout that travels beside the bundle.
(cd "$src" && git ls-files -z --cached --others --exclude-standard | grep -zv '^gpu-bundle\|\.md$' |
  xargs -0 sha256sum) >"$root/sources.sha256" || fail "cannot sum the sources"

members=(BUNDLE.txt .osao-gpu-bundle elves sources.sha256 lib root references)
excludes=()
if [ -z "${BUILD:-}" ]; then
  members+=(build)
  excludes=(--exclude=CMakeFiles --exclude='*.o' --exclude='*.a' --exclude=test-output
    --exclude=Testing --exclude=.ninja_deps --exclude=.ninja_log --exclude=build.ninja
    --exclude=build/tests/output --exclude=build/bench/tiny)
  while IFS= read -r f; do excludes+=(--exclude="${f}"); done < <(sed -n 's/^left out ([^)]*): //p' "$root/BUNDLE.txt" | tr ' ' '\n' | sed '/^$/d; s|^|build/|')
fi
tar -C "$root" "${excludes[@]}" -czf "$out" "${members[@]}" || fail "cannot write $out"
size=$(du -m "$out" | cut -f1)
say "wrote $out (${size} MB; $(ls "$root/lib" | wc -l) libraries, $(wc -l <"$root/elves") programs and plugins)"
checkout=$(cd "$src" && git ls-files -z | xargs -0 du -cm 2>/dev/null | tail -1 | cut -f1)
[ $((size + checkout)) -lt 62 ] ||
  say "warning: $out (${size} MB) and the checkout (${checkout} MB) are more than the 64 MiB that travel to a GPU machine"
