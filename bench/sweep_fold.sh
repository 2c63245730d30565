#!/bin/bash
# A sweep on one fold of the accuracy protocol (issue 18): the fold's B + V dataset (train) and T
# (test), the early-abort criteria from a reference run of the default recipe on it (15 minutes,
# from scratch), then `xyolo sweep` with 2 trials at once, one thread each. Everything resumes:
# run the same command again to continue a stopped sweep.
#   bash bench/sweep_fold.sh FOLD SPACE OUT [PARALLEL [THREADS]]   (default 1 trial at a time on 1
#   thread, leaving a core free; 2 1 for two at once)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
x=${XYOLO:-$root/build/apps/xyolo}
[ $# -ge 3 ] || { sed -n '2,/^set /{/^set /!p}' "$0" >&2; exit 2; }
fold=$1 space=$2 out=$(realpath -m "$3") parallel=${4:-1} threads=${5:-1}
grep -m1 'model name' /proc/cpuinfo
mkdir -p "$out"
ds=$(XYOLO=$x bash bench/accuracy.sh --make-fold "$fold" --out "$root/out/accuracy" | tail -1)
echo "fold $fold: $ds"
# The reference: the default member and recipe, from scratch, on the same data and budget.
budget=$(sed -n 's/^budget:[[:space:]]*//p' "$space")
if [ ! -f "$out/reference.done" ]; then
  if [ -f "$out/reference/run.json" ]; then
    "$x" train --resume -o "$out/reference" --threads "$threads" --quiet
  else
    "$x" train "$ds" -o "$out/reference" --from-scratch --budget "${budget:-15m}" --threads "$threads" --quiet
  fi
  touch "$out/reference.done"
fi
# The space with the reference's criteria (criteria_from), as the sweep's own copy.
{ cat "$space"; echo "criteria_from: $out/reference"; } > "$out/space.yaml"
if [ -f "$out/sweep/sweep.json" ]; then
  "$x" sweep --resume -o "$out/sweep"
else
  "$x" sweep "$ds" --space "$out/space.yaml" -o "$out/sweep" --parallel "$parallel" --threads "$threads"
fi
