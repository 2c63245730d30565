#!/bin/bash
# Synthetic scenes per second, the whole command (drawing, JPEG writing, the export, the preview):
# mesh scenes (examples/scenes/humanoid.yaml, 640x480) and, in the same run, the flat 2-D scenes
# at the same size as the peer. Issue 16's target: >= 100 mesh scenes/s on 2 cores.
#   bash bench/synth.sh [--count N] [--repeats R] [--threads T]
set -euo pipefail
cd "$(dirname "$0")/.."
x=${XYOLO:-$(pwd)/build/apps/xyolo}
count=1000 repeats=3 threads=2
while [ $# -gt 0 ]; do
  case $1 in
    --count) count=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "synth.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
grep -m1 'model name' /proc/cpuinfo
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rate() {  # rate ARGS...: scenes per second of one `xyolo synth` run
  rm -rf "$work/out"
  local start end
  start=$(date +%s.%N)
  "$x" synth -n "$count" -o "$work/out" --threads "$threads" --quiet "$@" > /dev/null
  end=$(date +%s.%N)
  python3 -c "print(f'{$count / ($end - $start):.1f}')"
}
mesh=() flat=()
for _ in $(seq "$repeats"); do  # alternated, so that a slow spell of the machine hits both
  mesh+=("$(rate --scene examples/scenes/humanoid.yaml)")
  flat+=("$(rate --size 640x480)")
done
python3 - "$count" "$threads" "${mesh[*]}" "${flat[*]}" <<'PY'
import statistics, sys
count, threads, mesh, flat = sys.argv[1], sys.argv[2], [float(v) for v in sys.argv[3].split()], [float(v) for v in sys.argv[4].split()]
for name, values in (("mesh (humanoid.yaml)", mesh), ("flat 640x480", flat)):
    print(f"{name:22s} {count} scenes, {threads} threads: scenes/s min {min(values):.1f} "
          f"median {statistics.median(values):.1f} max {max(values):.1f}")
print(f"mesh / flat (medians): {statistics.median(mesh) / statistics.median(flat):.2f}")
PY
