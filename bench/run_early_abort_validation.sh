#!/usr/bin/env bash
# The early-abort verdict on real training runs of `xyolo train`: runs that should succeed and runs
# that should not, each trained to its budget without aborting; then the verdict `xyolo loss-check`
# gives on the first third of each curve (the paper's 15 of 45 minutes) against the outcome and the
# error of the predicted final average loss. Criteria: the paper's (burn-in < 6, final < 1.5) unless
# XYOLO_CRITERIA is set. Prints a Markdown table. Usage: bash bench/run_early_abort_validation.sh [budget]
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-3m}
criteria=${XYOLO_CRITERIA:-burn-in=6,final=1.5}
work=${XYOLO_BENCH_DIR:-/tmp/xyolo-early-abort}
x=build/apps/xyolo
mkdir -p "$work"
[ -f "$work/synth-ds/obj.data" ] || {
  $x synth -n 400 --seed 3 -o "$work/synth" --quiet > /dev/null
  $x convert "$work/synth/annotations.yaml" --images "$work/synth/images" -o "$work/synth-ds" \
    --resize 256x256 --quiet > /dev/null
}
real=""
if [ -f ../shared/data/robocup_ml.imagetagger.txt ]; then
  real="$work/real-ds"
  [ -f "$real/obj.data" ] || $x convert ../shared/data/robocup_ml.imagetagger.txt \
    --images ../shared/data/robocup_ml/images -o "$real" --resize 256x256 --quiet > /dev/null
else
  echo "robocup_ml absent: the real-data runs are skipped" >&2
fi
# Cfgs: the paper's network with a learning rate for short runs, the same at 1/10 of it, and
# xYOLO/4 (every filter count divided by 4, at least 1; the YOLO output layers kept).
sed -e 's/^learning_rate=0.001/learning_rate=0.01/' -e 's/^burn_in=1000/burn_in=200/' examples/xyolo.cfg > "$work/good.cfg"
sed -e 's/^learning_rate=0.01/learning_rate=0.001/' "$work/good.cfg" > "$work/slow.cfg"
awk '/^\[/{section=$0} {lines[NR]=$0; sect[NR]=section} END {
  for (i = 1; i <= NR; i++) {
    if (lines[i] ~ /^filters=/ && sect[i] == "[convolutional]") {
      head = 0
      for (j = i + 1; j <= NR; j++) if (lines[j] ~ /^\[/) { head = (lines[j] == "[yolo]"); break }
      if (!head) { n = substr(lines[i], 9) / 4; if (n < 1) n = 1; lines[i] = "filters=" int(n) }
    }
    print lines[i]
  }}' "$work/good.cfg" > "$work/quarter.cfg"

runs=("synthetic good $work/synth-ds" "synthetic slow $work/synth-ds" "synthetic quarter $work/synth-ds")
[ -n "$real" ] && runs+=("real good $real" "real quarter $real")
echo "| run | cfg | iterations | verdict at 1/3 (p) | predicted final [95%] | final avg loss | outcome | error |"
echo "|---|---|---|---|---|---|---|---|"
for spec in "${runs[@]}"; do
  read -r data cfg ds <<< "$spec"
  out="$work/run-$data-$cfg"
  [ -f "$out/model/model.json" ] || { rm -rf "$out"; $x train "$ds" --cfg "$work/$cfg.cfg" -o "$out" --budget "$budget" --quiet > "$out.log" 2>&1 || true; }
  planned=$(python3 -c "import json;print(json.load(open('$out/run.json'))['planned_iterations'])")
  total=$(tail -n 1 "$out/loss.csv" | cut -d, -f7)
  # The first third of the run's time, as the verdict would have seen it.
  awk -F, -v t="$total" 'NR == 1 || $7 <= t / 3' "$out/loss.csv" > "$work/third.csv"
  cp "$out/run.json" "$work/run.json"
  verdict=$($x loss-check "$work/third.csv" --criteria "$criteria" --json)
  final=$(tail -n 1 "$out/loss.csv" | cut -d, -f4)
  python3 - "$data" "$cfg" "$planned" "$verdict" "$final" "$criteria" "$out" <<'PY'
import csv, json, sys
data, cfg, planned, verdict, final, criteria, out = sys.argv[1:]
v = json.loads(verdict); final = float(final)
c = dict(kv.split("=") for kv in criteria.split(","))
# The outcome from the whole run: its average loss at the end of burn-in and at the end.
burn_in = json.load(open(f"{out}/run.json"))["burn_in"]
at_burn_in = [float(r["avg_loss"]) for r in csv.DictReader(open(f"{out}/loss.csv")) if int(r["iteration"]) <= burn_in]
ok = (not at_burn_in or at_burn_in[-1] < float(c["burn-in"])) and final < float(c["final"])
if v["predicted_final_loss"]:
    lo, mid, hi = v["predicted_final_loss"]
    predicted, err = f"{mid:.2f} [{lo:.2f}, {hi:.2f}]", f"{abs(mid - final):.2f}"
else:
    predicted = err = "-"
print(f"| {data} | {cfg} | {planned} | {v['verdict']} ({v['probability']:.2f}) | {predicted} | {final:.2f} | {'success' if ok else 'failure'} | {err} |")
PY
done
