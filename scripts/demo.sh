#!/usr/bin/env bash
# The main job on data xyolo makes itself: synthetic field scenes -> ImageTagger YAML export ->
# validated, split Darknet dataset at 256x256 -> pictures to check it -> a detector trained in a
# short budget (XYOLO_DEMO_BUDGET, default 3m; a venue run is --budget 45m) -> its test mAP and
# detections drawn. Output in out/ (XYOLO_DEMO_OUT).
set -euo pipefail
cd "$(dirname "$0")/.."
# XYOLO_BIN and XYOLO_DEMO_OUT let the test suite run this script on its own binary and folder.
xyolo=${XYOLO_BIN:-build/apps/xyolo}
[ -x "$xyolo" ] || bash scripts/build.sh
out=${XYOLO_DEMO_OUT:-out}
rm -rf "$out/synth" "$out/dataset" "$out/show" "$out/run" "$out/detections"
mkdir -p "$out"
$xyolo synth -n 300 --seed 1 -o $out/synth
$xyolo convert $out/synth/annotations.yaml --images $out/synth/images -o $out/dataset --resize 256x256
$xyolo stats $out/dataset --png $out/dataset-stats.png
$xyolo show $out/dataset -o $out/show --limit 16
$xyolo train $out/dataset -o $out/run --budget "${XYOLO_DEMO_BUDGET:-3m}"
$xyolo eval $out/run/model $out/dataset --quiet
$xyolo detect $out/run/model $(head -n 4 "$out/dataset/test.txt" | sed "s|^|$out/dataset/|") -o $out/detections > /dev/null
echo "done: dataset in $out/dataset, model in $out/run/model (loss and mAP: $out/run/chart.png)"
echo "      look at $out/show/contact-sheet.png, $out/dataset-stats.png and $out/detections/"
echo "      the dataset trains in Darknet too: cd $out/dataset && darknet detector train obj.data $(pwd)/examples/xyolo.cfg"
