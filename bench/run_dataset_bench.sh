#!/usr/bin/env bash
# Conversion benchmarks with a peer measured in the same run: PyYAML, which the TORSO-21 and
# ImageTagger scripts use to read these exports (pure-Python loader and libyaml's CLoader).
# Usage: bash bench/run_dataset_bench.sh   (after bash scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
torso=../shared/data/torso21/annotations-500.yaml
build/bench/bench_dataset --benchmark_repetitions=10 --benchmark_report_aggregates_only=true 2>&1 |
  grep -E "Benchmark|median|stddev"
if python3 -c "import yaml" 2>/dev/null && [ -f "$torso" ]; then
  python3 - "$torso" <<'PY'
import statistics, sys, time, yaml
path = sys.argv[1]
text = open(path).read()
for name, loader in (("yaml.SafeLoader", yaml.SafeLoader), ("yaml.CSafeLoader", getattr(yaml, "CSafeLoader", None))):
    if loader is None:
        continue
    times = []
    for _ in range(5):
        t = time.perf_counter(); yaml.load(text, Loader=loader); times.append(time.perf_counter() - t)
    print(f"peer PyYAML {name}: parse only, median of 5: {statistics.median(times) * 1000:.1f} ms")
PY
else
  echo "peer PyYAML: skipped (python3 with PyYAML or ../shared/data absent)"
fi
