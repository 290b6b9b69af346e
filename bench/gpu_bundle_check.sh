#!/usr/bin/env bash
# CI's check of the bundle (ctest bench_gpu_bundle): bench/gpu_bundle.sh --tiny packs BUILD into
# FILE, then bench/gpu.sh --allow-any --tiny --bundle FILE runs from it on this machine.
# Usage: BUILD=DIR BUNDLE_ROOT=DIR bench/gpu_bundle_check.sh FILE
set -euo pipefail
here=$(dirname "$0")
"$here/gpu_bundle.sh" --tiny "$1"
"$here/gpu.sh" --allow-any --tiny --bundle "$1"
