#!/usr/bin/env bash
# A full disk during `xyolo convert` and `xyolo train` (issue 19), on a small tmpfs: one clear
# error line, no partial file or folder, and the previous checkpoint intact (the run continues
# with --resume once there is room). Needs the right to mount (root); skips (77) without it.
#   bash scripts/full_disk_test.sh [XYOLO]
set -euo pipefail
cd "$(dirname "$0")/.."
x=${1:-${XYOLO:-$(pwd)/build/apps/xyolo}}
work=$(mktemp -d /tmp/xyolo-full-disk-XXXXXX)
disk=$work/disk
mkdir -p "$disk"
if ! mount -t tmpfs -o size=8m tmpfs "$disk" 2> /dev/null; then
  echo "full_disk_test: cannot mount a tmpfs here (not root?): skipped"
  rm -rf "$work"
  exit 77
fi
trap 'umount "$disk" 2> /dev/null; rm -rf "$work"' EXIT
export XYOLO_MODELS=$work/no-models
mkdir -p "$XYOLO_MODELS"
fail() { echo "full_disk_test: FAILED: $*" >&2; exit 1; }
# one_error_line LOG: the output is exactly one line, "xyolo: error: ... No space left on device".
one_error_line() {
  [ "$(wc -l < "$1")" -eq 1 ] || fail "more than one line: $(cat "$1")"
  grep -q '^xyolo: error: .*No space left on device' "$1" || fail "not the disk's error: $(cat "$1")"
}

"$x" synth -n 200 --seed 4 -o "$work/scenes" --quiet > /dev/null
# convert: 200 scenes are more than 8 MB.
if "$x" convert "$work/scenes/annotations.yaml" --images "$work/scenes/images" -o "$disk/data" \
  --quiet > "$work/convert.out" 2> "$work/convert.log"; then
  fail "convert succeeded on a full disk"
fi
one_error_line "$work/convert.log"
[ -z "$(ls -A "$disk")" ] || fail "convert left files on the disk: $(ls -A "$disk")"
echo "convert: $(cat "$work/convert.log"); nothing left on the disk"

# train: the run folder on the disk; once the first checkpoint is there, the disk fills.
"$x" convert "$work/scenes/annotations.yaml" --images "$work/scenes/images" -o "$work/data" \
  --quiet > /dev/null
"$x" train "$work/data" -o "$disk/run" --iterations 16 --from-scratch --threads 1 --seed 2 \
  --checkpoint-every 4it --eval-every 1000it --quiet > /dev/null 2> "$work/train.log" &
pid=$!
for _ in $(seq 600); do [ -f "$disk/run/checkpoint.bin" ] && break; sleep 0.1; done
[ -f "$disk/run/checkpoint.bin" ] || fail "no checkpoint after 60 s: $(cat "$work/train.log")"
dd if=/dev/zero of="$disk/filler" bs=64k 2> /dev/null || true  # until the disk is full
if wait "$pid"; then fail "train finished on a full disk"; fi
one_error_line "$work/train.log"
left=$(find "$disk/run" -name '*.tmp-*' -o -name '*.partial-*')
[ -z "$left" ] || fail "train left partial files: $left"
echo "train: $(cat "$work/train.log"); no partial file"
rm "$disk/filler"
"$x" train --resume -o "$disk/run" --quiet > /dev/null 2> "$work/resume.log" ||
  fail "the checkpoint left by the full disk does not resume: $(tail -1 "$work/resume.log")"
[ -f "$disk/run/model/model.weights" ] || fail "the resumed run exported no model"
echo "train --resume after freeing the disk: finished from the checkpoint the full disk left"
echo "full_disk_test: passed"
