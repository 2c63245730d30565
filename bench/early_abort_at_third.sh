#!/bin/bash
# The early-abort verdict at a third of each finished run's time against its outcome.
#   bash bench/early_abort_at_third.sh [--criteria burn-in=L1,final=L2] RUN_DIR...
# For each RUN_DIR (an `xyolo train` output folder): the rows of loss.csv with elapsed_s up to a
# third of the run's, `xyolo loss-check --json` on them (run.json beside them), and the final
# average loss; prints the prediction, its error and the verdict.
set -euo pipefail
cd "$(dirname "$0")/.."
x=build/apps/xyolo
criteria=()
if [ "${1:-}" = "--criteria" ]; then criteria=(--criteria "$2"); shift 2; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%-28s %9s %28s %6s %s\n' run final "predicted [95%] at a third" error verdict
for run in "$@"; do
  [ -f "$run/run.json" ] && [ -f "$run/loss.csv" ] || { echo "$run: no run.json/loss.csv, skipped"; continue; }
  total=$(tail -n 1 "$run/loss.csv" | cut -d, -f7)
  final=$(tail -n 1 "$run/loss.csv" | cut -d, -f4)
  cp "$run/run.json" "$work/run.json"
  awk -F, -v t="$total" 'NR == 1 || $7 <= t / 3' "$run/loss.csv" > "$work/loss.csv"
  json=$($x loss-check "$work/loss.csv" --json "${criteria[@]}" 2>&1) || true
  python3 - "$run" "$final" "$json" <<'PY'
import json, sys
run, final, text = sys.argv[1], float(sys.argv[2]), sys.argv[3]
try:
    v = json.loads(text)
except ValueError:
    print(f"{run}: loss-check said: {text.strip()}")
    sys.exit(0)
p = v.get("predicted_final_loss")
pred = f"{p[1]:.3f} [{p[0]:.3f}, {p[2]:.3f}]" if p else "-"
err = f"{p[1] - final:+.3f}" if p else "-"
print(f"{run[-28:]:<28} {final:9.3f} {pred:>28} {err:>6} {v['verdict']} {v['probability']:.2f}")
PY
done
