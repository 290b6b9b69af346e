#!/usr/bin/env bash
# Runs bench/gpu.sh --bundle where osao's dependencies are not installed, as on the GPU machines
# lent here (a CUDA image without OpenImageIO, MPI, LAMMPS, Mesa, fonts or glvnd's libEGL), so
# that a bundle is known to work before a GPU session spends its minutes on it. A root file
# system is assembled from this machine's files: glibc, bash and the tools gpu.sh calls, CMake
# under /opt/cmake (not /usr/bin), and Mesa's EGL driver where NVIDIA's driver is mounted on those
# machines (/usr/local/nvidia: llvmpipe stands in for the GPU). Nothing of osao's dependencies is
# there but what the bundle brings. The checkout's files are copied in as the GPU machine gets
# them, and gpu.sh runs there in a chroot (a mount namespace of its own; needs root).
#
# Usage: bench/gpu_bare_check.sh BUNDLE [gpu.sh arguments]   (default arguments: --allow-any)
#   GPU_NAME, SOFTWARE_NAME, BUDGET_S, TOL, MAX_PERMILLE, JOBS: passed to gpu.sh (GPU_NAME=llvmpipe
#   SOFTWARE_NAME=none: the GPU's branch, as on a GPU machine without Mesa)
#   BARE=DIR: where the root is assembled (default /tmp/osao-bare; emptied first)
# The result is gpu.sh's: BARE/repo/bench/gpu_run.md and gpu_run/.
set -uo pipefail
cd "$(dirname "$0")/.."
fail() { echo "gpu_bare_check.sh: $*" >&2; exit 1; }
[ $# -ge 1 ] || fail "usage: bench/gpu_bare_check.sh BUNDLE [gpu.sh arguments]"
bundle=$(readlink -f "$1") || fail "no bundle $1"
shift
[ $# -gt 0 ] || set -- --allow-any
[ "$(id -u)" = 0 ] || fail "needs root (chroot, mounts)"
bare=${BARE:-/tmp/osao-bare}
case $bare in /tmp/*) ;; *) fail "BARE must be under /tmp (it is emptied)" ;; esac
# Laid out as Debian's and Ubuntu's are: /bin, /sbin, /lib and /lib64 inside /usr.
rm -rf "$bare" && mkdir -p "$bare"/{usr/bin,usr/sbin,usr/lib/x86_64-linux-gnu,usr/lib64,etc,tmp,dev,proc,sys,root,opt/cmake/bin} ||
  fail "cannot create $bare"
for d in bin sbin lib lib64; do ln -s usr/$d "$bare/$d"; done
chmod 1777 "$bare/tmp"

# A program and the libraries it loads, into the root (the libraries where this machine has them).
copy_with_libs() {  # file [destination in the root]
  local f=$1 to=${2:-$1}
  mkdir -p "$bare$(dirname "$to")" && cp -L "$f" "$bare$to" || return 1
  ldd "$f" 2>/dev/null | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}' |
    while IFS= read -r l; do
      [ -e "$bare$l" ] || { mkdir -p "$bare$(dirname "$l")" && cp -L "$l" "$bare$l"; }
    done
}
# The tools gpu.sh, ldd and CMake's scripts call.
for t in bash sh cat cp mkdir rm ln ls sed grep awk tr cut date nproc sort uniq head tail wc \
  basename dirname tee touch timeout env xargs tar gzip gunzip zcat find sleep stat du readlink \
  mktemp uname id true false chmod mv printf expr test diff cmp mkfifo prlimit kill ps setsid \
  nohup seq yes dd truncate realpath hostname sha256sum; do
  p=$(type -P $t) || continue
  copy_with_libs "$(readlink -f "$p")" "/usr/bin/$t"
done
copy_with_libs /usr/bin/ldd /usr/bin/ldd
copy_with_libs /usr/sbin/ldconfig /usr/sbin/ldconfig
# CMake as the GPU machines have it: a program of its own, not /usr/bin/cmake.
for t in cmake ctest; do copy_with_libs "$(readlink -f "$(command -v $t)")" /opt/cmake/bin/$t; done
# Its modules beside it, where a CMake not at /usr finds them (../share/cmake-X.Y).
cmake_root=$(cmake --system-information 2>/dev/null | sed -n 's/^CMAKE_ROOT "\(.*\)"$/\1/p')
[ -d "$cmake_root" ] || fail "CMake's modules not found"
mkdir -p "$bare/opt/cmake/share" && cp -r "$cmake_root" "$bare/opt/cmake/share/"
# Mesa's EGL driver standing in for NVIDIA's: its vendor file and libraries under
# /usr/local/nvidia, where that driver is mounted; its llvmpipe driver at Mesa's own path.
nv=$bare/usr/local/nvidia
mkdir -p "$nv/lib64" "$nv/share/glvnd/egl_vendor.d"
cp /usr/share/glvnd/egl_vendor.d/50_mesa.json "$nv/share/glvnd/egl_vendor.d/" || fail "no Mesa EGL vendor file"
for l in /usr/lib/x86_64-linux-gnu/libEGL_mesa.so.0 /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so; do
  [ -e "$l" ] || fail "$l missing (Debian's libegl-mesa0, libgl1-mesa-dri)"
  case $l in */dri/*) mkdir -p "$bare$(dirname "$l")" && cp -L "$l" "$bare$l" ;; *) cp -L "$l" "$nv/lib64/" ;; esac
  ldd "$l" | awk '$2 == "=>" && $3 ~ /^\// {print $3}' | while IFS= read -r d; do
    [ -e "$bare$d" ] || [ -e "$nv/lib64/$(basename "$d")" ] || cp -L "$d" "$nv/lib64/"
  done
done
echo "root:x:0:0:root:/root:/bin/bash" >"$bare/etc/passwd"
echo "root:x:0:" >"$bare/etc/group"
echo "bare" >"$bare/etc/hostname"
cp /etc/os-release "$bare/etc/os-release"
chroot "$bare" /usr/sbin/ldconfig || fail "ldconfig in $bare failed"

# The checkout as the GPU machine gets it, and the bundle beside it.
mkdir -p "$bare/repo"
git ls-files -z --cached --others --exclude-standard | tar --null -T - -cf - | tar -xf - -C "$bare/repo" ||
  fail "cannot copy the checkout"
cp "$bundle" "$bare/repo/" || fail "cannot copy $bundle"
name=$(basename "$bundle")
echo "gpu_bare_check.sh: root in $bare ($(du -sm "$bare" | cut -f1) MB); running bench/gpu.sh --bundle $name $*" >&2

# gpu.sh's settings pass into the root; nothing else of this environment does.
pass=()
for v in GPU_NAME SOFTWARE_NAME BUDGET_S TOL MAX_PERMILLE JOBS; do
  [ -n "${!v:-}" ] && pass+=("$v=${!v}")
done
unshare -m bash -c '
  set -e
  mount --make-rprivate /
  mount --rbind /dev "$0/dev"
  mount -t proc proc "$0/proc"
  mount --rbind /sys "$0/sys"
  mkdir -p "$0/dev/shm" && mount -t tmpfs tmpfs "$0/dev/shm"
  n=$1
  shift
  exec chroot "$0" /usr/bin/env -i PATH=/opt/cmake/bin:/usr/bin:/bin:/usr/sbin HOME=/root \
    "${@:1:n}" /bin/bash -c "cd /repo && bench/gpu.sh --bundle \"\$@\"" bash "${@:n+1}"
' "$bare" ${#pass[@]} "${pass[@]}" "$name" "$@"
