#!/usr/bin/env bash
# Stability where Debian's darknet fails (issue 5): the paper's cfg (layers m, n, o, p XNOR, its
# learning rate 0.001 and burn-in 1000) trained for 6,000 iterations at batch 8 and at batch 64 on
# robocup_ml (the project's synthetic scenes when ../shared/data is absent). Prints the average
# loss every 1,000 iterations and whether every loss was finite; a Markdown table.
# Usage: bash bench/run_stability.sh [iterations]
set -euo pipefail
cd "$(dirname "$0")/.."
iterations=${1:-6000}
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-stability}
x=build/apps/xyolo
mkdir -p "$work"
if [ ! -f "$work/ds/obj.data" ]; then
  if [ -f ../shared/data/robocup_ml.imagetagger.txt ]; then
    $x convert ../shared/data/robocup_ml.imagetagger.txt --images ../shared/data/robocup_ml/images \
      -o "$work/ds" --resize 256x256 --quiet > /dev/null
  else
    echo "robocup_ml absent: synthetic scenes instead" >&2
    $x synth -n 500 -o "$work/synth" --quiet > /dev/null
    $x convert "$work/synth/annotations.yaml" --images "$work/synth/images" -o "$work/ds" \
      --resize 256x256 --quiet > /dev/null
  fi
fi
echo "| batch | iterations | avg loss at 1k, 2k, ... | all finite | minutes |"
echo "|---|---|---|---|---|"
for batch in 8 64; do
  out="$work/batch$batch"
  sed -e "s/^batch=64/batch=$batch/" examples/xyolo.cfg > "$work/batch$batch.cfg"
  if [ ! -f "$out/model/model.json" ]; then
    # Resumes a run a stopped session left behind.
    resume=""; [ -f "$out/checkpoint.bin" ] && resume="--resume"
    [ -n "$resume" ] || rm -rf "$out"
    $x train "$work/ds" --cfg "$work/batch$batch.cfg" -o "$out" --iterations "$iterations" \
      --eval-every 1000it --checkpoint-every 500it $resume --quiet > "$out.log" 2>&1 || true
  fi
  awk -F, -v b="$batch" 'NR > 1 {
      if ($3 != $3 + 0 || $3 == "nan" || $3 == "-nan" || $3 == "inf") bad++
      if ($1 % 1000 == 0) marks = marks (marks ? ", " : "") sprintf("%.2f", $4)
      last = $1; t = $7 }
    END { printf "| %d | %d | %s | %s | %.1f |\n", b, last, marks, bad ? "no (" bad ")" : "yes", t / 60 }' \
    "$out/loss.csv"
done
