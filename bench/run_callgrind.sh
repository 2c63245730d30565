#!/usr/bin/env bash
# Instructions per frame (valgrind --tool=callgrind), a figure that does not move with the noise of
# a shared machine: ours (Detector::detect, frame to boxes; the AVX2 path, as valgrind has no
# AVX-512), both variants, from bench_runtime's calls; and darknet's network_predict when
# XYOLO_DARKNET_LIB names a libdarknet.so built from Debian's source (pjreddie's 2018 src/) without
# OpenCV: Debian's own build loads OpenCV and libhwy, whose rdtscp valgrind 3.19 does not decode.
# Usage: bash bench/run_callgrind.sh   (after bench/run_runtime_bench.sh made the weights)
set -euo pipefail
cd "$(dirname "$0")/.."
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-runtime-bench}
runs=10
calls=$((runs + 5))  # bench_runtime warms up with max(5, runs / 10) calls
out=$(mktemp -d)
functions=('xyolo::infer::Detector::detect(*')
[ -n "${XYOLO_DARKNET_LIB:-}" ] && functions+=('network_predict')
for fn in "${functions[@]}"; do
  peers=none
  [ "$fn" = network_predict ] && peers=darknet
  XYOLO_BENCH_PEERS=$peers XYOLO_KERNEL=avx2 valgrind --tool=callgrind --callgrind-out-file="$out/cg.out" --toggle-collect="$fn" \
    build/bench/bench_runtime "$work" "$runs" > /dev/null 2>&1
  total=$(callgrind_annotate "$out/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')
  # Both variants ran `calls` times each (darknet: max(20, runs / 10) + 5), xnor first; the mean over both.
  [ "$fn" = network_predict ] && calls=25
  echo "$fn: $total instructions in $((2 * calls)) calls = $((total / (2 * calls))) per frame (mean of xnor and float)"
done
rm -rf "$out"
