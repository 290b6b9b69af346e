#!/usr/bin/env bash
# The OSAO table (bench/table10) on a machine with an NVIDIA GPU and EGL, in a few minutes:
# builds table10 and wait_bench (Release) into build-gpu/, finds the EGL device whose GL_RENDERER names an
# NVIDIA GPU (and fails if there is none), runs the table and writes it, with the card, the
# renderer, the date and the command, to $OUT/table10_gpu.md when OUT is set (the device
# machine's tool collects $OUT), else to bench/table10_gpu.md; stage times go to a .log beside.
# Then how long the simulation waits per frame for 2M particles (bench/wait_bench: issue 17's
# target is at most 3 ms), with and without the deferred read-back, appended to the same file.
#
# Usage: bench/gpu.sh [--allow-any] [--tiny]
#   --allow-any: run on whatever renderer EGL gives (llvmpipe included), to test the script
#                on a machine without a GPU; the result then says so.
#   --tiny:      table10 --tiny (seconds) instead of the full table.
#   BUILD=DIR:   use table10 from an existing build in DIR instead of building.
set -euo pipefail
cd "$(dirname "$0")/.."
allow_any=no
table_args=(--frames 20 --warmup 3)
for a in "$@"; do
  case $a in
    --allow-any) allow_any=yes ;;
    --tiny) table_args=(--tiny) ;;
    *) echo "gpu.sh: unknown argument '$a' (--allow-any, --tiny)" >&2; exit 2 ;;
  esac
done
fail() { echo "gpu.sh: $*" >&2; exit 1; }

if [ -n "${BUILD:-}" ]; then
  build=$BUILD
else
  build="build-gpu"
  for tool in cmake ninja c++; do
    command -v $tool >/dev/null || fail "$tool not found; scripts/setup installs the build tools and libraries"
  done
  echo "gpu.sh: building table10 (Release) in $build"
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DOSAO_BUILD_TESTS=OFF >/dev/null ||
    fail "configuring failed (missing libraries? scripts/setup lists the Debian packages)"
  cmake --build "$build" --target table10 wait_bench --parallel "$(nproc)" >/dev/null ||
    fail "the build failed"
fi
table10=$build/bench/table10 wait_bench=$build/bench/wait_bench
[ -x "$table10" ] || fail "$table10 not found (build it, or leave BUILD unset)"
[ -x "$wait_bench" ] || fail "$wait_bench not found (build it, or leave BUILD unset)"

# EGL lists every vendor's devices (NVIDIA's and Mesa's software one): take the first NVIDIA.
device="" renderer=""
for ((d = 0; d < 16; ++d)); do
  if ! line=$("$table10" --renderer --device $d 2>&1); then
    [ $d -eq 0 ] && fail "no OpenGL context through EGL: $line"
    break
  fi
  echo "gpu.sh: EGL device $d: $line"
  if [[ $line == *NVIDIA* ]]; then device=$d renderer=$line; break; fi
  [ -z "$renderer" ] && renderer=$line
  # "(EGL device D of N)": stop after the last device; other platforms have one.
  count=$(echo "$line" | sed -n 's/.*EGL device [0-9]* of \([0-9]*\)).*/\1/p')
  if [ -z "$count" ] || [ $((d + 1)) -ge "$count" ]; then break; fi
done
if [ -z "$device" ]; then
  [ $allow_any = yes ] ||
    fail "no EGL device renders on an NVIDIA GPU (GL_RENDERER: $renderer). Is the NVIDIA driver's EGL library installed (libnvidia-egl, /usr/share/glvnd/egl_vendor.d/10_nvidia.json)? --allow-any runs anyway."
  device=0
  echo "gpu.sh: --allow-any: running on '$renderer', not a GPU"
fi

out_dir=${OUT:-bench}
mkdir -p "$out_dir"
result=$out_dir/table10_gpu.md log=$out_dir/table10_gpu.log
card=$(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null | head -1 || true)
cmd=("$table10" "${table_args[@]}" --device "$device")
{
  echo "## table10 on $(hostname): ${card:-no nvidia-smi}"
  echo
  echo "- Date: $(date -u '+%Y-%m-%d %H:%M UTC'); CPU: $(nproc) cores, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
  echo "- OpenGL: $renderer; load before: $(uptime | sed 's/.*load average: //')"
  echo "- Command: \`bench/gpu.sh $*\` = \`${cmd[*]}\`"
  echo
} >"$result"
# The whole script must fit in the device time (under 10 minutes): the table gets 8.
timeout 420 "${cmd[@]}" >>"$result" 2>"$log" || { cat "$log" >&2; fail "table10 failed or ran past 7 minutes (log: $log)"; }
# The simulation's wait per frame for 2M particles. osao_execute takes EGL device 0 (the C API
# picks the device by node rank): said when the NVIDIA GPU is another device.
wait_args=(2000000 --frames 10 --work 20 --out "${TMPDIR:-/tmp}/osao-wait-bench")
[ "${table_args[0]}" = --tiny ] && wait_args=(20000 --frames 2 --work 1 --out "${TMPDIR:-/tmp}/osao-wait-bench")
{
  echo
  echo "### The simulation's wait per frame (\`${wait_bench} ${wait_args[*]}\`)"
  [ "$device" = 0 ] || echo "(osao_execute and the pipeline ran on EGL device 0, not the NVIDIA device $device)"
  echo
  echo '```'
} >>"$result"
timeout 120 "$wait_bench" "${wait_args[@]}" >>"$result" 2>>"$log" || { cat "$log" >&2; fail "wait_bench failed or ran past 2 minutes (log: $log)"; }
echo '```' >>"$result"
cat "$result"
echo "gpu.sh: results in $result, stage times in $log"
