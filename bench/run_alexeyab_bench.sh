#!/usr/bin/env bash
# The paper's runtime, AlexeyAB's Darknet built for the CPU (AVX, OpenMP) from a source checkout,
# against ours in the same run: `darknet detector test` prints "Predicted in N milli-seconds" for
# each image path it reads (network_predict after fuse_conv_batchnorm and calculate_binary_weights,
# as its inference does); ours is `xyolo bench --json` on the same cfg and weights. One thread.
# AlexeyAB's Darknet is not in Debian: without a checkout this skips with a message.
# Usage: XYOLO_ALEXEYAB_DIR=/path/to/checkout bash bench/run_alexeyab_bench.sh [images]
set -euo pipefail
cd "$(dirname "$0")/.."
ab=${XYOLO_ALEXEYAB_DIR:-../alexeyab-darknet}
if [ ! -x "$ab/darknet" ]; then
  echo "skipped: no AlexeyAB Darknet at $ab (set XYOLO_ALEXEYAB_DIR to a checkout with darknet built for the CPU)"
  exit 0
fi
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-runtime-bench}
[ -f "$work/float.weights" ] || { echo "run bench/run_runtime_bench.sh first (it makes $work)"; exit 1; }
images=${1:-100}
ls "$work"/synth/images/*.jpg | head -n "$images" > "$work/ab-images.txt"
printf 'classes = 2\nnames = %s\n' "$work/ds/obj.names" > "$work/ab.data"
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
printf '%-6s %14s %14s %8s\n' cfg "alexeyab ms" "ours ms" ratio
for variant in xnor float; do
  ab_ms=$(cd "$ab" && OMP_NUM_THREADS=1 ./darknet detector test "$work/ab.data" "$work/$variant.cfg" "$work/$variant.weights" \
            -dont_show -thresh 0.25 < "$work/ab-images.txt" 2>/dev/null |
          grep -o 'Predicted in [0-9.]* milli-seconds' | awk '{print $3}' | tail -n +6 | median)
  ours_ms=$(build/apps/xyolo bench --cfg "$work/$variant.cfg" --weights "$work/$variant.weights" --json --runs 300 |
            sed 's/.*"ms_per_frame":\([0-9.e-]*\).*/\1/')
  awk -v v="$variant" -v a="$ab_ms" -v o="$ours_ms" 'BEGIN {printf "%-6s %14.3f %14.3f %8.1f\n", v, a, o, a / o}'
done
