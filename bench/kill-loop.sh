#!/usr/bin/env bash
# kill -9 at random moments of `xyolo convert`, `augment` and `train` (issue 19), N times each:
#   - convert, augment: the output folder is absent, or complete and equal to an uninterrupted
#     run's, file for file (dataset.json included);
#   - train: the run folder always continues with `--resume`; killed N times in all, the resumed
#     run's final weights equal an uninterrupted run's with the same seed, bit for bit.
# Data: 60 synthetic scenes the script draws (no shared data needed). Runs on one thread, so
# that another experiment can run beside it.
#   bash bench/kill-loop.sh [--kills N] [--work DIR] [convert] [augment] [train]
# N: kills per command (default 50). Exit status 1 on the first failure, with what differed.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
x=${XYOLO:-$root/build/apps/xyolo}
kills=50 work=
while [ $# -gt 0 ]; do
  case $1 in
    --kills) kills=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    -*) echo "kill-loop.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
commands=("$@")
[ ${#commands[@]} -gt 0 ] || commands=(convert augment train)
[ -n "$work" ] || work=$(mktemp -d /tmp/xyolo-kill-XXXXXX)
mkdir -p "$work"
cd "$work"
rm -rf scenes reference-data reference-convert reference-augment reference-run out run \
  run-finished no-models resume.log  # what an earlier loop here left
grep -m1 'model name' /proc/cpuinfo
export XYOLO_MODELS=$work/no-models  # train from scratch: the loop needs no shipped base
mkdir -p "$XYOLO_MODELS"

"$x" synth -n 60 --seed 7 -o scenes --quiet > /dev/null
convert=("$x" convert scenes/annotations.yaml --images scenes/images --threads 1 --quiet)
augment=("$x" augment reference-data --copies 2 --seed 3 --threads 1 --quiet)
train=(--iterations 24 --from-scratch --threads 1 --seed 5 --checkpoint-every 2it --eval-every 8it
  --quiet)

fail() { echo "kill-loop: FAILED: $*" >&2; exit 1; }

# Seconds with 3 decimals, uniformly in [0, limit).
random_delay() { awk -v limit="$1" -v seed="$RANDOM$RANDOM" 'BEGIN { srand(seed); printf "%.3f", rand() * limit }'; }

# run_and_kill DELAY COMMAND...: starts the command, kills it with SIGKILL after DELAY seconds;
# prints "killed" or "finished".
run_and_kill() {
  local delay=$1
  shift
  "$@" > /dev/null 2>&1 &
  local pid=$!
  sleep "$delay"
  if kill -9 "$pid" 2> /dev/null; then
    wait "$pid" 2> /dev/null || true
    echo killed
  else
    wait "$pid" 2> /dev/null || true
    echo finished
  fi
}

seconds_of() {  # seconds_of COMMAND...: wall time of an uninterrupted run
  local start end
  start=$(date +%s.%N)
  "$@" > /dev/null
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }'
}

"${convert[@]}" -o reference-data > /dev/null

# folder_loop NAME OUT-ARGS...: the output folder is absent or equal to the reference.
folder_loop() {
  local name=$1 reference=$work/reference-$1
  shift
  local -a command=("$@")
  rm -rf "$reference"
  local duration
  duration=$(seconds_of "${command[@]}" -o "$reference")
  local killed=0 complete=0 absent=0
  for i in $(seq "$kills"); do
    rm -rf out
    local outcome
    # Up to 1.3 x the run's time: some runs finish, so that whole folders are compared too.
    outcome=$(run_and_kill "$(random_delay "$(awk -v d="$duration" 'BEGIN { print 1.3 * d }')")" \
      "${command[@]}" -o out)
    if [ -e out ]; then
      diff -r -q "$reference" out > /dev/null ||
        fail "$name kill $i: out exists but differs from an uninterrupted run: $(diff -r -q "$reference" out | head -3)"
      complete=$((complete + 1))
    else
      absent=$((absent + 1))
    fi
    [ "$outcome" = killed ] && killed=$((killed + 1))
  done
  # The next run clears what the killed ones left beside out (.out.partial-PID, ...).
  rm -rf out
  "${command[@]}" -o out > /dev/null
  local left
  left=$(ls -A | grep '^\.out\.' || true)
  [ -z "$left" ] || fail "$name: the killed runs' leftovers stay beside out after a finished run: $left"
  rm -rf out
  echo "$name: $kills runs, $killed of them killed (the others finished first; an uninterrupted run takes ${duration} s): $absent left no folder, $complete a complete one equal to the reference; none partial"
}

train_loop() {
  rm -rf reference-run run
  local duration
  duration=$(seconds_of "$x" train reference-data -o reference-run "${train[@]}")
  local killed=0 starts=0 resumes=0
  while [ $killed -lt "$kills" ]; do
    local outcome
    if [ -d run ]; then
      outcome=$(run_and_kill "$(random_delay "$duration")" "$x" train --resume -o run --quiet)
      resumes=$((resumes + 1))
    else
      outcome=$(run_and_kill "$(random_delay "$duration")" "$x" train reference-data -o run "${train[@]}")
      starts=$((starts + 1))
    fi
    if [ "$outcome" = killed ]; then
      killed=$((killed + 1))
      [ ! -d run ] || [ -f run/run.json ] || fail "train kill $killed: run/ exists without run.json: $(ls -a run)"
    elif [ -f run/model/model.weights ]; then
      rm -rf run-finished && mv run run-finished  # finished before the kill: begin again
    fi
  done
  if [ -d run ]; then
    "$x" train --resume -o run --quiet > resume.log 2>&1 || fail "train: the last --resume failed: $(tail -1 resume.log)"
  else
    mv run-finished run
  fi
  cmp -s reference-run/last.weights run/last.weights ||
    fail "train: after $killed kills the final weights differ from an uninterrupted run's"
  cmp -s reference-run/model/model.weights run/model/model.weights ||
    fail "train: the exported model differs from an uninterrupted run's"
  echo "train: $killed kills at random moments of a ${duration} s run ($starts starts, $resumes resumes); the resumed run's last.weights and model.weights equal an uninterrupted run's, bit for bit"
}

for c in "${commands[@]}"; do
  case $c in
    convert) folder_loop convert "${convert[@]}" ;;
    augment) folder_loop augment "${augment[@]}" ;;
    train) train_loop ;;
    *) fail "unknown command $c (convert, augment, train)" ;;
  esac
done
echo "kill-loop: passed"
