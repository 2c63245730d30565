#!/usr/bin/env bash
# Builds libinfer alone under AddressSanitizer and UndefinedBehaviorSanitizer and runs 100,000
# random frames through Detector::detect(Frame) (libinfer/tools/frame_torture.cpp): every frame
# must give its status, nothing may read outside a frame or crash.
# Usage: bash scripts/asan_frames.sh [BUILD_DIR] [FRAMES]
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-asan}
frames=${2:-100000}
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g"
cmake -S libinfer -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" > "$dir.log" 2>&1 || { cat "$dir.log"; exit 1; }
cmake --build "$dir" -j "$(nproc)" --target xyolo_frame_torture >> "$dir.log" 2>&1 || { tail -30 "$dir.log"; exit 1; }
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 "$dir/xyolo_frame_torture" "$frames" 1
