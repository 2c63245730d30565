#!/usr/bin/env bash
# The main job on data xyolo makes itself: synthetic field scenes -> ImageTagger YAML export ->
# validated, split Darknet dataset at 256x256 -> pictures to check it. Output in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/apps/xyolo ] || bash scripts/build.sh
xyolo=build/apps/xyolo
rm -rf out/synth out/dataset out/show
$xyolo synth -n 300 --seed 1 -o out/synth
$xyolo convert out/synth/annotations.yaml --images out/synth/images -o out/dataset --resize 256x256
$xyolo stats out/dataset --png out/dataset-stats.png
$xyolo show out/dataset -o out/show --limit 16
echo "done: dataset in out/dataset (train on it with Darknet: cd out/dataset && darknet detector train obj.data ../../examples/xyolo.cfg)"
echo "      look at out/show/contact-sheet.png and out/dataset-stats.png"
