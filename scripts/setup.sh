#!/usr/bin/env bash
# Installs every Debian 12 package xyolo needs to build, test and benchmark.
# Idempotent: apt-get skips what is already installed. Run as root (or with sudo).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config git clang-format
  # libraries of the product (only the OpenCV modules we use: libopencv-dev drags in VTK and Qt)
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libceres-dev libassimp-dev libyaml-dev libyaml-cpp-dev nlohmann-json3-dev libvalijson-dev libcli11-dev
  libdnnl-dev libssl-dev
  # ONNX export (xyolo export --format onnx): onnx's protobuf schema and checker
  libonnx-dev libprotobuf-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # golden peers, used only by tests and benchmarks
  darknet libopencv-dnn-dev python3-onnx
  # fuzzing every parser (bench/fuzz.sh, a test): clang's libFuzzer and sanitizers, its OpenMP
  clang-14 libclang-rt-14-dev libomp-14-dev
  # the retrain report opened in a headless browser (a test: it renders, every image loads)
  chromium
  # xyolo sweep --executor slurm, tested on a single-node Slurm started on localhost
  slurm-wlm
  # cross-compilation of libinfer for the Raspberry Pi, run under emulation
  g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
