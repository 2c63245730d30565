#!/bin/bash
# The early-abort verdict at a third of each finished run's time against its outcome.
#   bash bench/early_abort_at_third.sh [--criteria burn-in=L1,final=L2] [--at F] RUN_DIR...
# For each RUN_DIR (an `xyolo train` output folder): the rows of loss.csv with elapsed_s up to a
# third of the run's, `xyolo loss-check --json` on them (run.json beside them), and the outcome of
# the whole run (average loss at the end of burn-in below L1 and at the end below L2; the paper's
# 6 and 1.5 by default). --at F judges at that fraction of the time instead of a third. Prints
# the prediction, its error, error / sigma and the verdict, then how many successes and failures
# were aborted, and the root mean square of error / sigma.
set -euo pipefail
cd "$(dirname "$0")/.."
x=${XYOLO:-build/apps/xyolo}
criteria=burn-in=6,final=1.5
at=0.3333333
while [ $# -gt 0 ]; do
  case $1 in
    --criteria) criteria=$2; shift 2 ;;
    --at) at=$2; shift 2 ;;
    *) break ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for run in "$@"; do
  [ -f "$run/run.json" ] && [ -f "$run/loss.csv" ] || { echo "$run: no run.json/loss.csv, skipped" >&2; continue; }
  total=$(tail -n 1 "$run/loss.csv" | cut -d, -f7)
  cp "$run/run.json" "$work/run.json"
  awk -F, -v t="$total" -v at="$at" 'NR == 1 || $7 <= t * at' "$run/loss.csv" > "$work/loss.csv"
  json=$($x loss-check "$work/loss.csv" --json --criteria "$criteria" 2>&1) || true
  printf '%s\t%s\n' "$run" "$json"
done > "$work/verdicts.tsv"
python3 - "$criteria" "$work/verdicts.tsv" <<'PY'
import csv, json, math, sys
criteria = dict(kv.split("=") for kv in sys.argv[1].split(","))
burn_in_limit, final_limit = float(criteria["burn-in"]), float(criteria["final"])
print(f"{'run':<32} {'final':>7} {'outcome':<8} {'predicted [95%]':>26} {'error':>7} {'z':>6}  verdict")
counts = {"success": [0, 0, 0], "failure": [0, 0, 0]}  # runs, aborted, continued
zs = []
for line in open(sys.argv[2]):
    run, text = line.rstrip("\n").split("\t", 1)
    rows = list(csv.DictReader(open(f"{run}/loss.csv")))
    burn_in = json.load(open(f"{run}/run.json")).get("burn_in", 0)
    at_burn_in = [float(r["avg_loss"]) for r in rows if int(r["iteration"]) <= burn_in]
    final = float(rows[-1]["avg_loss"])
    ok = (not at_burn_in or at_burn_in[-1] < burn_in_limit) and final < final_limit
    outcome = "success" if ok else "failure"
    try:
        v = json.loads(text)
    except ValueError:
        print(f"{run}: loss-check said: {text.strip()}")
        continue
    counts[outcome][0] += 1
    counts[outcome][1] += v["verdict"] == "abort"
    counts[outcome][2] += v["verdict"] == "continue"
    low, mid, high = v["predicted_final_loss"]
    if high > low:
        sigma = (high - low) / 3.92
        zs.append((final - mid) / sigma)
        pred, err, z = f"{mid:.3f} [{low:.3f}, {high:.3f}]", f"{mid - final:+.3f}", f"{zs[-1]:+.2f}"
    else:
        pred = err = z = "-"
    print(f"{run[-32:]:<32} {final:7.3f} {outcome:<8} {pred:>26} {err:>7} {z:>6}  "
          f"{v['verdict']} {v['probability']:.2f}  "
          f"{v['reason'][:60] if high <= low or 'mAP' in v['reason'] else ''}")
s, f = counts["success"], counts["failure"]
print(f"successes: {s[0]}, aborted {s[1]}, continued {s[2]}; failures: {f[0]}, aborted {f[1]}")
if zs:
    rms = math.sqrt(sum(z * z for z in zs) / len(zs))
    print(f"error / sigma over {len(zs)} predictions: root mean square {rms:.2f}, "
          f"range {min(zs):+.2f} .. {max(zs):+.2f}")
PY
