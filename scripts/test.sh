#!/usr/bin/env bash
# Builds xyolo and runs the whole test suite under ctest. Tests that need ../shared/data skip with
# a message when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 900
