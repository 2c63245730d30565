#!/usr/bin/env bash
# Cross-compiles libinfer alone for the Raspberry Pi (aarch64 or armhf) with Debian's cross
# compilers and runs its self-test and bench under qemu-user: the NEON kernel must run and match
# the portable path. Exits 77 (skipped) when the cross compiler or qemu is missing.
# Usage: bash scripts/cross_test.sh aarch64|armhf [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:?usage: cross_test.sh aarch64|armhf}
case "$arch" in
  aarch64) compiler=aarch64-linux-gnu-g++ qemu=qemu-aarch64 ;;
  armhf) compiler=arm-linux-gnueabihf-g++ qemu=qemu-arm ;;
  *) echo "unknown architecture $arch" >&2; exit 2 ;;
esac
for tool in "$compiler" "$qemu"; do
  command -v "$tool" > /dev/null || { echo "SKIPPED: $tool is not installed (bash scripts/setup.sh installs it)"; exit 77; }
done
dir=${2:-build-cross-$arch}
cmake -S libinfer -B "$dir" -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/toolchain-$arch.cmake" -DCMAKE_BUILD_TYPE=Release > "$dir.log" 2>&1 ||
  { cat "$dir.log"; exit 1; }
cmake --build "$dir" -j "$(nproc)" >> "$dir.log" 2>&1 || { tail -30 "$dir.log"; exit 1; }
file "$dir/xyolo_infer_selftest" 2>/dev/null | sed 's/^/built: /' || true
"$qemu" "$dir/xyolo_infer_selftest" examples/xyolo.cfg --expect-kernel neon
# At 288x384 (the default's input) the maps are 288 ... 9 wide: rows the kernels' blocks do not
# divide.
sed -e 's/^width=.*/width=288/' -e 's/^height=.*/height=384/' examples/xyolo.cfg > "$dir/xyolo-288x384.cfg"
"$qemu" "$dir/xyolo_infer_selftest" "$dir/xyolo-288x384.cfg" --expect-kernel neon
"$qemu" "$dir/xyolo_infer_bench" examples/xyolo.cfg 3 | tee "$dir/bench.json"
grep -q '"kernel": "neon"' "$dir/bench.json"
