#!/usr/bin/env bash
# Runtime benchmark against Debian's darknet and OpenCV DNN, in one run. Weights come from a short
# Debian-darknet training (60 iterations, batch 8) on synthetic scenes, so objectness is realistic
# (fresh weights have zero rolling variance; random ones make every anchor a candidate).
# Usage: bash bench/run_runtime_bench.sh [runs]   (after bash scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-300}
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-runtime-bench}
x=build/apps/xyolo
if [ ! -f "$work/float.weights" ]; then
  rm -rf "$work" && mkdir -p "$work"
  $x synth -n 200 -o "$work/synth" --quiet > /dev/null
  $x convert "$work/synth/annotations.yaml" --images "$work/synth/images" -o "$work/ds" --resize 256x256 --quiet > /dev/null
  for variant in xnor float; do
    sed -e 's/^batch=64/batch=8/' -e 's/^max_batches=6000/max_batches=60/' -e 's/^burn_in=1000/burn_in=10/' \
      examples/xyolo.cfg > "$work/train-$variant.cfg"
    [ "$variant" = float ] && sed -i '/^xnor=1/d' "$work/train-$variant.cfg"
    mkdir -p "$work/backup-$variant"
    (cd "$work/ds" && sed -i "s|^backup.*|backup = $work/backup-$variant/|" obj.data &&
      darknet detector train obj.data "$work/train-$variant.cfg" > "$work/train-$variant.log" 2>&1)
    sed 's/^batch=8/batch=1/' "$work/train-$variant.cfg" > "$work/$variant.cfg"
    cp "$work/backup-$variant/train-${variant}_final.weights" "$work/$variant.weights"
  done
fi
for variant in xnor float; do  # OpenCV DNN on our ONNX export, beside its Darknet importer
  $x export --cfg "$work/$variant.cfg" --weights "$work/$variant.weights" -o "$work/$variant.onnx" --quiet
done
grep -m1 'model name' /proc/cpuinfo
build/bench/bench_runtime "$work" "$runs"
if [ -x build/bench/bench_onednn ]; then
  echo
  OMP_NUM_THREADS=1 build/bench/bench_onednn examples/xyolo.cfg "$runs"
fi
