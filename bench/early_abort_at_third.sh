#!/bin/bash
# The early-abort verdict at a third of each finished run's time against its outcome.
#   bash bench/early_abort_at_third.sh [--criteria burn-in=L1,final=L2 | --own-criteria |
#                                      --same-recipe] [--at F] [--svg FILE] RUN_DIR...
# For each RUN_DIR (an `xyolo train` output folder): the rows of loss.csv with elapsed_s up to a
# third of the run's, `xyolo loss-check --json` on them (run.json beside them), and the outcome of
# the whole run (average loss at the end of burn-in below L1 and at the end below L2; the paper's
# 6 and 1.5 by default). --at F judges at that fraction of the time instead of a third. Prints
# the prediction, its error, error / sigma and the verdict, then how many successes and failures
# were aborted, and the root mean square of error / sigma, and issue 18's restated goal: no wrong
# verdict (no success aborted, no failure continued), and every failure ending more than 0.2 above
# its criterion stopped by the verdict. --own-criteria judges each run by the criteria its run.json
# records (a run trained with --early-abort and --criteria-from, a sweep's trial). --same-recipe
# judges each run of folder name sessionNN-foldK-RECIPE once per other fold's run of its RECIPE,
# by the criteria `--criteria-from` takes from that run (1.1x its average loss at the end of
# burn-in and at its end): the check on loss scales the paper's criteria do not fit (CIoU,
# fine-tunes). RUN_DIR@REF_DIR judges one run by REF_DIR's criteria. --svg draws each run's prediction and
# interval against its final loss, coloured by verdict, with the criterion on both axes.
set -euo pipefail
cd "$(dirname "$0")/.."
x=${XYOLO:-build/apps/xyolo}
criteria=burn-in=6,final=1.5
at=0.3333333
svg=""
while [ $# -gt 0 ]; do
  case $1 in
    --criteria) criteria=$2; shift 2 ;;
    --own-criteria) criteria=own; shift ;;
    --same-recipe) criteria=same; shift ;;
    --at) at=$2; shift 2 ;;
    --svg) svg=$2; shift 2 ;;
    *) break ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ "$criteria" = same ]; then  # every ordered pair of two folds' runs of one recipe
  pairs=()
  for run in "$@"; do
    name=$(basename "$run") group=$(basename "$run" | sed 's/-fold[0-9]*-/-fold?-/')
    [ "$group" != "$name" ] || continue
    for ref in "$@"; do
      other=$(basename "$ref")
      [ "$other" != "$name" ] && [ "$(echo "$other" | sed 's/-fold[0-9]*-/-fold?-/')" = "$group" ] &&
        pairs+=("$run@$ref")
    done
  done
  set -- "${pairs[@]}"
fi
# A run's loss.csv, or loss.csv.gz as bench/data/early-abort-runs/ keeps them, into $2; fails
# (no output) when the folder has neither with its run.json, or did not run its whole plan.
finished_run() {
  local run=$1 full=$2
  if [ -f "$run/loss.csv" ]; then cp "$run/loss.csv" "$full"; elif [ -f "$run/loss.csv.gz" ]; then zcat "$run/loss.csv.gz" > "$full"; fi
  [ -f "$run/run.json" ] && [ -f "$full" ] || { echo "$run: no run.json/loss.csv, skipped" >&2; return 1; }
  # Only runs that ran their whole plan have an outcome: a paused or aborted one is skipped.
  local last planned
  last=$(tail -n 1 "$full" | cut -d, -f1)
  planned=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1])).get('planned_iterations', 0))" "$run/run.json")
  if [ "$planned" -gt 0 ] && [ "$last" -lt $((planned * 98 / 100)) ]; then
    echo "$run: stopped at $last of $planned iterations (paused or aborted): no outcome, skipped" >&2
    return 1
  fi
}
for pair in "$@"; do
  run=${pair%@*} ref=
  [ "$pair" = "$run" ] || ref=${pair#*@}
  n=$((${n:-0} + 1)) full=$work/full-$n.csv
  finished_run "$run" "$full" || continue
  label=$run
  if [ -n "$ref" ]; then  # the criteria --criteria-from takes from the reference run
    mkdir -p "$work/ref-$n"
    finished_run "$ref" "$work/ref-$n/loss.csv" || continue
    cp "$ref/run.json" "$work/ref-$n/"
    label="$(basename "$run") by $(basename "$ref" | sed 's/^session[0-9]*-//; s/-.*//')"
  fi
  total=$(tail -n 1 "$full" | cut -d, -f7)
  cp "$run/run.json" "$work/run.json"
  awk -F, -v t="$total" -v at="$at" 'NR == 1 || $7 <= t * at' "$full" > "$work/loss.csv"
  own=$criteria
  if [ -n "$ref" ]; then
    own=$($x loss-check "$work/ref-$n/loss.csv" --criteria-from "$work/ref-$n" --json | python3 -c "import json,sys; c=json.load(sys.stdin)['criteria']; print(f\"burn-in={c['burn_in']},final={c['final']}\")")
  elif [ "$criteria" = own ]; then
    own=$(python3 -c "import json,sys; e=json.load(open(sys.argv[1])).get('early_abort'); print(f\"burn-in={e['burn_in']},final={e['final']}\" if e else 'burn-in=6,final=1.5')" "$run/run.json")
  fi
  json=$($x loss-check "$work/loss.csv" --json --criteria "$own" 2>&1) || true
  printf '%s\t%s\t%s\t%s\t%s\n' "$run" "$full" "$own" "$label" "$json"
done > "$work/verdicts.tsv"
python3 - "$criteria" "$work/verdicts.tsv" "$svg" "$at" <<'PY'
import csv, json, math, os, sys
def limits(text):
    c = dict(kv.split("=") for kv in text.split(","))
    return float(c["burn-in"]), float(c["final"])
burn_in_limit, final_limit = limits(sys.argv[1]) if "=" in sys.argv[1] else (6.0, 1.5)
big_failures = [0, 0]  # failures ending more than 0.2 above their criterion, and those stopped
print(f"{'run':<40} {'final':>7} {'crit.':>6} {'outcome':<8} {'predicted [95%]':>26} {'error':>7} {'z':>6}  verdict")
counts = {"success": [0, 0, 0], "failure": [0, 0, 0]}  # runs, aborted, continued
map_stops = {"success": 0, "failure": 0}
zs = []
points = []  # (final, low, mid, high or None, verdict) for the picture
for line in open(sys.argv[2]):
    run, full, own, label, text = line.rstrip("\n").split("\t", 4)
    burn_in_limit, final_limit = limits(own)
    rows = list(csv.DictReader(open(full)))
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
    # Stops by the validation-mAP rule (nothing detected by then) are counted apart (issue 18).
    by_map = v["verdict"] == "abort" and "validation mAP" in v["reason"]
    map_stops[outcome] += by_map
    counts[outcome][0] += 1
    counts[outcome][1] += v["verdict"] == "abort" and not by_map
    counts[outcome][2] += v["verdict"] == "continue"
    if final > final_limit + 0.2:
        big_failures[0] += 1
        big_failures[1] += v["verdict"] == "abort"  # by the verdict or a rule
    low, mid, high = v["predicted_final_loss"] or (0, 0, 0)  # null: a rule decided
    if high > low:
        sigma = (high - low) / 3.92
        zs.append((final - mid) / sigma)
        pred, err, z = f"{mid:.3f} [{low:.3f}, {high:.3f}]", f"{mid - final:+.3f}", f"{zs[-1]:+.2f}"
    else:
        pred = err = z = "-"
    points.append((final, low, mid, high, v["verdict"]) if high > low else (final, 0, 0, None, v["verdict"]))
    print(f"{label[-40:]:<40} {final:7.3f} {final_limit:6.3f} {outcome:<8} {pred:>26} {err:>7} {z:>6}  "
          f"{v['verdict']} {v['probability']:.2f}  "
          f"{v['reason'][:60] if high <= low or 'mAP' in v['reason'] else ''}")
s, f = counts["success"], counts["failure"]
print(f"successes: {s[0]}, aborted {s[1]}, continued {s[2]}; failures: {f[0]}, aborted {f[1]}")
print(f"stopped by the validation-mAP rule (counted apart): {map_stops['success']} successes, "
      f"{map_stops['failure']} failures")
print(f"restated goal: wrong verdicts {s[1] + f[2]} (successes aborted {s[1]}, failures continued "
      f"{f[2]}; goal 0); failures ending > 0.2 above their criterion: {big_failures[0]}, stopped "
      f"by the verdict {big_failures[1]} (goal: all)")
if zs:
    rms = math.sqrt(sum(z * z for z in zs) / len(zs))
    print(f"error / sigma over {len(zs)} predictions: root mean square {rms:.2f}, "
          f"range {min(zs):+.2f} .. {max(zs):+.2f}")

def draw(path, fraction):
    """Prediction (with its 95% interval) against the final loss, one mark per run."""
    lo, hi = 0.3, 2.7  # loss range shown; runs beyond it (a divergence) are counted in the title
    w, h, left, right, top, bottom = 760, 560, 70, 20, 50, 90
    X = lambda v: left + (min(max(v, lo), hi) - lo) / (hi - lo) * (w - left - right)
    Y = lambda v: top + (hi - min(max(v, lo), hi)) / (hi - lo) * (h - top - bottom)
    colour = {"abort": "#c0392b", "continue": "#27864a", "uncertain": "#e08a00"}
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="13">',
           f'<rect width="{w}" height="{h}" fill="white"/>']
    shown = [p for p in points if p[0] <= hi]
    out.append(f'<text x="{w / 2}" y="22" text-anchor="middle" font-size="15">Verdict at {fraction} of each run\'s time '
               f'against its outcome: {len(shown)} runs' + (f' ({len(points) - len(shown)} diverged, not shown)' if len(shown) < len(points) else '') + '</text>')
    for k in range(int(lo * 2) + 1, int(hi * 2) + 1):  # grid every 0.5
        v = k / 2
        out.append(f'<line x1="{X(v)}" y1="{top}" x2="{X(v)}" y2="{h - bottom}" stroke="#eee"/>')
        out.append(f'<line x1="{left}" y1="{Y(v)}" x2="{w - right}" y2="{Y(v)}" stroke="#eee"/>')
        out.append(f'<text x="{X(v)}" y="{h - bottom + 16}" text-anchor="middle">{v:g}</text>')
        out.append(f'<text x="{left - 6}" y="{Y(v) + 4}" text-anchor="end">{v:g}</text>')
    out.append(f'<line x1="{X(lo)}" y1="{Y(lo)}" x2="{X(hi)}" y2="{Y(hi)}" stroke="#999" stroke-dasharray="4 4"/>')
    out.append(f'<line x1="{X(final_limit)}" y1="{top}" x2="{X(final_limit)}" y2="{h - bottom}" stroke="#555"/>')
    out.append(f'<line x1="{left}" y1="{Y(final_limit)}" x2="{w - right}" y2="{Y(final_limit)}" stroke="#555"/>')
    out.append(f'<text x="{X(final_limit) - 6}" y="{top + 14}" text-anchor="end">success</text>')
    out.append(f'<text x="{X(final_limit) + 6}" y="{top + 14}">failure</text>')
    for final, low, mid, high, verdict in shown:
        c = colour.get(verdict, "black")
        if high is None:  # decided without a prediction (burn-in rule, mAP): a cross on the floor
            x, y = X(final), Y(lo) - 8
            out.append(f'<path d="M{x - 4},{y - 4}L{x + 4},{y + 4}M{x - 4},{y + 4}L{x + 4},{y - 4}" stroke="{c}" stroke-width="2"/>')
            continue
        out.append(f'<line x1="{X(final)}" y1="{Y(low)}" x2="{X(final)}" y2="{Y(high)}" stroke="{c}" stroke-opacity="0.45" stroke-width="2"/>')
        out.append(f'<circle cx="{X(final)}" cy="{Y(mid)}" r="4" fill="{c}"/>')
    out.append(f'<text x="{(left + w - right) / 2}" y="{h - bottom + 36}" text-anchor="middle">final average loss (the outcome)</text>')
    out.append(f'<text transform="translate(18,{(top + h - bottom) / 2}) rotate(-90)" text-anchor="middle">predicted final average loss, 95% interval</text>')
    x = left
    for label, c in (("abort", colour["abort"]), ("continue", colour["continue"]), ("uncertain", colour["uncertain"])):
        out.append(f'<circle cx="{x + 5}" cy="{h - 24}" r="5" fill="{c}"/><text x="{x + 15}" y="{h - 20}">{label}</text>')
        x += 110
    out.append(f'<text x="{x}" y="{h - 20}">x: aborted by the burn-in rule (no prediction)</text>')
    out.append('</svg>')
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(tmp, path)

if sys.argv[3]:
    names = {1 / 3: "a third", 0.5: "half"}
    at = float(sys.argv[4])
    draw(sys.argv[3], next((n for f, n in names.items() if abs(at - f) < 1e-3), f"{at:g}"))
PY
