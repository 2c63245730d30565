#!/usr/bin/env bash
# Issue 17's training table: xyolo train against a previous build of ours and Debian's darknet, in
# the same run, on 1,146 608x800 sources (robocup_ml's 573 frames listed twice as distinct files;
# synthetic 608x800 scenes when ../shared/data is absent), batch 64, 256x256, for xyolo-paper
# (examples/xyolo.cfg) and the default member (xyolo init-cfg's cfg for the dataset). Each cfg
# trains with its own augmentation (--cfg's default). Prints, per build and run: the steady rate
# (iterations 40-80: every source decoded once already), the first epoch's time per image
# (iterations 1-18) and their ratio; then darknet's rate and the ratios.
#
#   XYOLO_BASELINE=/path/to/old/xyolo bash bench/run_train_table.sh [runs]
#
# XYOLO (default build/apps/xyolo) is the build measured; XYOLO_BASELINE is skipped when unset.
# Every build and darknet train the same cfg: the keys the older ones do not know (iou_loss,
# iou_normalizer: CIoU came after 39083c5, and 2018's darknet has neither) are removed, and the
# learning rate is the paper's 0.001 (without CIoU the default member's 0.01 diverges by
# iteration 41). Neither changes the work per image but the loss' own, a few percent of it.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-train-table}
x=$(readlink -f "${XYOLO:-build/apps/xyolo}")
baseline=${XYOLO_BASELINE:-}
mkdir -p "$work"
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"

if [ ! -f "$work/ds/obj.data" ]; then
  if [ -f ../shared/data/robocup_ml.imagetagger.txt ]; then
    $x convert ../shared/data/robocup_ml.imagetagger.txt --images ../shared/data/robocup_ml/images \
      -o "$work/ds" --quiet > /dev/null
    echo "data: robocup_ml's 573 608x800 frames, each listed twice under two names"
  else
    $x synth -n 573 --size 608x800 -o "$work/synth" --quiet > /dev/null
    $x convert "$work/synth/annotations.yaml" --images "$work/synth/images" -o "$work/ds" \
      --quiet > /dev/null
    echo "data: 573 synthetic 608x800 scenes, each listed twice under two names"
  fi
  # Every image, listed twice: the second time through a symlink of another name, which the
  # loaders cache and decode as a source of its own.
  (cd "$work/ds" && for image in images/*; do
    case "$image" in *.jpg | *.png) ;; *) continue ;; esac
    name=$(basename "$image") && stem=${name%.*}
    ln -sf "$(readlink -f "$image")" "images/copy_$name"
    cp "labels/$stem.txt" "labels/copy_$stem.txt"
  done && ls images | grep -E '\.(jpg|png)$' | sed 's|^|images/|' > train.txt)
fi
echo "sources: $(wc -l < "$work/ds/train.txt")"
$x init-cfg "$work/ds" -o "$work/default-member.cfg" > /dev/null
cp examples/xyolo.cfg "$work/xyolo-paper.cfg"
for cfg in xyolo-paper default-member; do
  grep -v -E '^(iou_loss|iou_normalizer)=' "$work/$cfg.cfg" |
    sed -e 's/^learning_rate=.*/learning_rate=0.001/' > "$work/$cfg.common.cfg"
done

# "rate first_ms steady_ms" from a run's loss.csv (elapsed_s, column 7).
timing() {
  awk -F, 'NR > 1 {e[$1] = $7} END {
    f = e[18] / (18 * 64) * 1000; s = (e[80] - e[40]) / (40 * 64) * 1000
    printf "%.0f %.2f %.2f\n", 1000 / s, f, s }' "$1/loss.csv"
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2)}'; }

for cfg in xyolo-paper default-member; do
  echo "== $cfg: xyolo train, 80 iterations, --threads 2 (runs alternated with the baseline)"
  : > "$work/$cfg.rates"
  : > "$work/$cfg.baseline-rates"
  for run in $(seq "$runs"); do
    for build in new old; do
      [ "$build" = old ] && [ -z "$baseline" ] && continue
      binary=$x && [ "$build" = old ] && binary=$baseline
      rm -rf "$work/run"
      "$binary" train "$work/ds" -o "$work/run" --cfg "$work/$cfg.common.cfg" --iterations 80 --threads 2 \
        --eval-every 100000it --quiet > /dev/null
      read -r rate first steady < <(timing "$work/run")
      echo "$build run $run: $rate images/s; first epoch $first ms/image, steady $steady:" \
        "$(awk -v a="$first" -v b="$steady" 'BEGIN {printf "%.2f", a / b}')x"
      [ "$build" = new ] && echo "$rate" >> "$work/$cfg.rates" || echo "$rate" >> "$work/$cfg.baseline-rates"
    done
  done
  ours=$(median < "$work/$cfg.rates")
  echo "-- Debian's darknet, the same dataset and cfg, 8 iterations"
  sed -e "s/^max_batches=.*/max_batches=8/" "$work/$cfg.common.cfg" > "$work/darknet.cfg"
  mkdir -p "$work/backup"
  (cd "$work/ds" && sed -i "s|^backup.*|backup = $work/backup/|" obj.data &&
    darknet detector train obj.data "$work/darknet.cfg" > "$work/darknet-$cfg.log" 2>&1) || true
  theirs=$(grep -E '^ *[0-9]+: [0-9.]+, [0-9.]+ avg' "$work/darknet-$cfg.log" | tail -n +2 |
    sed -E 's/.* rate, ([0-9.]+) seconds.*/\1/' | median)
  darknet_rate=$(awk -v s="$theirs" 'BEGIN {printf "%.1f", 64 / s}')
  echo "darknet: median $theirs s/iteration = $darknet_rate images/s"
  echo "$cfg: ours $ours images/s (median of $runs) = $(awk -v a="$ours" -v b="$darknet_rate" \
    'BEGIN {printf "%.1f", a / b}')x darknet"
  if [ -s "$work/$cfg.baseline-rates" ]; then
    old=$(median < "$work/$cfg.baseline-rates")
    echo "$cfg: baseline $old images/s; ours / baseline $(awk -v a="$ours" -v b="$old" \
      'BEGIN {printf "%.2f", a / b}')x"
  fi
done
