#!/usr/bin/env bash
# Fuzzes every parser with libFuzzer (tests/fuzz/): the ImageTagger line and YAML exports, Darknet
# datasets (obj.data, obj.names, lists, labels), cfg, weights, model.json, loss logs, the
# augmentation config, the mesh scenes' config and the sweep's space file. The libraries are built with clang-14 under ASan and UBSan into BUILD.
# Seeds: tests/fuzz/corpus/TARGET, plus the exports of ../shared/data where present (copied into
# BUILD, never into the repository). Prints, per target, the executions, the coverage (edges) and
# what was found; a finding's input is kept in BUILD/findings/. Exit status 1 on a finding.
#   bash bench/fuzz.sh [--seconds S] [--seed N] [--build DIR] [TARGET...]
# S: seconds per target (default 300; the test suite runs 15 per target). N: libFuzzer's seed
# (default 0: a random one; the test suite gives 1, so that its runs repeat). TARGET: a name of
# tests/fuzz/CMakeLists.txt without fuzz_ (default: all).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=300 seed=0 build=$root/build-fuzz
while [ $# -gt 0 ]; do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(imagetagger_lines imagetagger_yaml darknet_dataset cfg weights
  loss_log augment_config model_manifest scene_config sweep_space)
command -v clang++-14 > /dev/null || { echo "fuzz.sh: clang++-14 is absent (bash scripts/setup.sh installs it)" >&2; exit 77; }

sanitizers="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined"
flags="$sanitizers -fno-omit-frame-pointer -g -O1"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DXYOLO_FUZZ=ON \
  -DXYOLO_BUILD_TESTS=OFF -DXYOLO_BUILD_BENCH=OFF > "$build.log" 2>&1 || { tail -30 "$build.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target "${targets[@]/#/fuzz_}" >> "$build.log" 2>&1 ||
  { tail -40 "$build.log"; exit 1; }

# Seeds from ../shared/data: whole small files, and the first 300 lines of the large exports.
shared=$root/../shared/data
seeds_from_shared() {  # seeds_from_shared TARGET DIR
  local dir=$2
  [ -d "$shared" ] || return 0
  case $1 in
    imagetagger_lines) head -300 "$shared/robocup_ml.imagetagger.txt" > "$dir/robocup_ml-300.txt" ;;
    imagetagger_yaml)
      for f in "$shared"/torso21/*.yaml; do head -400 "$f" > "$dir/$(basename "$f")"; done ;;
    cfg) cp "$root"/examples/*.cfg "$dir/" ;;
  esac
}

grep -m1 'model name' /proc/cpuinfo
printf '%-18s %10s %8s %8s  %s\n' target executions edges features result
status=0
mkdir -p "$build/findings"
for t in "${targets[@]}"; do
  corpus=$build/corpus/$t
  mkdir -p "$corpus"
  cp "$root/tests/fuzz/corpus/$t/"* "$corpus/"
  seeds_from_shared "$t" "$corpus"
  log=$build/fuzz_$t.log
  set +e
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 \
    "$build/tests/fuzz/fuzz_$t" "$corpus" -max_total_time="$seconds" -seed="$seed" -timeout=10 \
    -rss_limit_mb=3072 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$build/findings/$t-" > "$log" 2>&1
  rc=$?
  set -e
  executions=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  edges=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo '?')
  features=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo '?')
  if [ $rc -eq 0 ]; then
    result=ok
  else
    result="FOUND: $(grep -m1 -E 'ERROR: |runtime error|terminate called|deadly signal|out-of-memory|timeout' "$log" | cut -c1-150) (log: $log)"
    status=1
  fi
  printf '%-18s %10s %8s %8s  %s\n' "$t" "$executions" "$edges" "$features" "$result"
done
exit $status
