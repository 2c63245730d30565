#!/usr/bin/env bash
# Training speed, one run, one machine: xyolo's engine alone (per layer), `xyolo train` with the
# online loader and augmentation on the same cores (batch 64, 256x256, the cfg's augmentation),
# and Debian's darknet on the same dataset and cfg; ratios printed. AlexeyAB's Darknet too when
# XYOLO_ALEXEYAB_DIR points at a CPU build (its `darknet` binary); skipped with a message otherwise.
# Sources: robocup_ml's 608x800 JPEGs when ../shared/data has them (decoded once, cached), else the
# project's synthetic scenes. Usage: bash bench/run_train_bench.sh [iterations]
set -euo pipefail
cd "$(dirname "$0")/.."
iterations=${1:-30}
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-train-bench}
x=build/apps/xyolo
mkdir -p "$work"
if [ ! -f "$work/ds/obj.data" ]; then
  if [ -f ../shared/data/robocup_ml.imagetagger.txt ]; then
    $x convert ../shared/data/robocup_ml.imagetagger.txt --images ../shared/data/robocup_ml/images \
      -o "$work/ds" --quiet > /dev/null
    echo "data: robocup_ml (608x800 JPEGs, stretched to 256x256 by the loader)"
  else
    $x synth -n 500 -o "$work/synth" --quiet > /dev/null
    $x convert "$work/synth/annotations.yaml" --images "$work/synth/images" -o "$work/ds" --quiet > /dev/null
    echo "data: synthetic scenes (robocup_ml absent)"
  fi
fi
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }

echo "== engine alone, batch 64 (forward, loss, backward, update; no loader)"
build/bench/bench_train examples/xyolo.cfg 5

echo "== xyolo train, $iterations iterations, loader and augmentation on the same 2 cores"
rm -rf "$work/run"
/usr/bin/time -f "%M" -o "$work/time.txt" $x train "$work/ds" -o "$work/run" --cfg examples/xyolo.cfg \
  --iterations "$iterations" --eval-every 100000it --quiet > /dev/null
# Seconds per iteration over the second half of the run (the first epoch decodes the JPEGs), from
# elapsed_s (printed to 0.01 s: differences of single rows would be quantised).
half=$(( (iterations + 1) / 2 ))
ours=$(tail -n "$((half + 1))" "$work/run/loss.csv" | awk -F, -v n="$half" 'NR==1 {a=$7} END {printf "%.4f", ($7-a)/n}')
ours_rate=$(awk -v s="$ours" 'BEGIN {printf "%.0f", 64 / s}')
echo "xyolo: $ours s/iteration over the last $half iterations = $ours_rate images/s; peak RSS $(awk '{printf "%.0f MiB", $1/1024}' "$work/time.txt")"

echo "== Debian's darknet, same dataset and cfg, 6 iterations (CPU, one thread)"
sed -e "s/^max_batches=.*/max_batches=6/" examples/xyolo.cfg > "$work/darknet.cfg"
mkdir -p "$work/backup"
(cd "$work/ds" && sed -i "s|^backup.*|backup = $work/backup/|" obj.data &&
  darknet detector train obj.data "$work/darknet.cfg" > "$work/darknet.log" 2>&1) || true
theirs=$(grep -E '^ *[0-9]+: [0-9.]+, [0-9.]+ avg' "$work/darknet.log" | tail -n +2 |
  sed -E 's/.* rate, ([0-9.]+) seconds.*/\1/' | median)
echo "darknet: median $theirs s/iteration = $(awk -v s="$theirs" 'BEGIN {printf "%.1f", 64 / s}') images/s"
echo "ratio xyolo / darknet: $(awk -v a="$theirs" -v b="$ours" 'BEGIN {printf "%.1fx", a / b}')"

if [ -n "${XYOLO_ALEXEYAB_DIR:-}" ] && [ -x "$XYOLO_ALEXEYAB_DIR/darknet" ]; then
  sed -e '/^xnor=1/d' "$work/darknet.cfg" > "$work/alexeyab.cfg"
  (cd "$work/ds" && "$XYOLO_ALEXEYAB_DIR/darknet" detector train obj.data "$work/alexeyab.cfg" -dont_show \
    > "$work/alexeyab.log" 2>&1) || true
  ab=$(grep -E '^ *[0-9]+: [0-9.]+, [0-9.]+ avg loss' "$work/alexeyab.log" | tail -n +2 |
    sed -E 's/.* rate, ([0-9.]+) seconds.*/\1/' | median)
  echo "AlexeyAB (float cfg, its XNOR CPU training crashes): median $ab s/iteration; ratio $(awk -v a="$ab" -v b="$ours" 'BEGIN {printf "%.1fx", a / b}')"
else
  echo "AlexeyAB's Darknet: skipped (set XYOLO_ALEXEYAB_DIR to a CPU build with OpenMP and AVX)"
fi
