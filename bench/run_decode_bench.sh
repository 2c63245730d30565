#!/usr/bin/env bash
# The decoding's worst case (issue 17): frame -> boxes with random weights at --thresh 0.25, as a
# ratio to --thresh 0.999 in the same run, for xyolo-paper (XNOR and float) and the family's cfgs.
# Usage: bash bench/run_decode_bench.sh [runs]   (after bash scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-500}
float=$(mktemp --suffix=.cfg)
trap 'rm -f "$float"' EXIT
sed '/^xnor=1/d' examples/xyolo.cfg > "$float"
grep -m1 'model name' /proc/cpuinfo
build/bench/bench_decode "$runs" examples/xyolo.cfg "$float" examples/xyolo-2x.cfg examples/yolov3-tiny.cfg
