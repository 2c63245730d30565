#!/usr/bin/env bash
# The main job on data xyolo makes itself: synthetic field scenes -> ImageTagger YAML export ->
# `xyolo retrain`: a validated, split Darknet dataset at 256x256, a detector trained from the
# shipped base, its test figures and RUN/report.html, all inside one budget (XYOLO_DEMO_BUDGET,
# default 3m; a venue run is 45m) -> pictures to check the dataset and the detections. Output in
# out/ (XYOLO_DEMO_OUT).
set -euo pipefail
cd "$(dirname "$0")/.."
# XYOLO_BIN and XYOLO_DEMO_OUT let the test suite run this script on its own binary and folder.
xyolo=${XYOLO_BIN:-build/apps/xyolo}
[ -x "$xyolo" ] || bash scripts/build.sh
out=${XYOLO_DEMO_OUT:-out}
rm -rf "$out/synth" "$out/retrain" "$out/show" "$out/detections"
mkdir -p "$out"
$xyolo synth -n 300 --seed 1 -o $out/synth
$xyolo retrain $out/synth/annotations.yaml --images $out/synth/images -o $out/retrain --resize 256x256 \
  --budget "${XYOLO_DEMO_BUDGET:-3m}"
$xyolo stats $out/retrain/dataset --png $out/dataset-stats.png
$xyolo show $out/retrain/dataset -o $out/show --limit 16
$xyolo eval $out/retrain/model $out/retrain/dataset --quiet
$xyolo detect $out/retrain/model $(head -n 4 "$out/retrain/dataset/test.txt" | sed "s|^|$out/retrain/dataset/|") -o $out/detections > /dev/null
echo "done: the report is $out/retrain/report.html (open it in a browser); the model is $out/retrain/model"
echo "      look at $out/show/contact-sheet.png, $out/dataset-stats.png and $out/detections/"
echo "      the dataset trains in Darknet too: cd $out/retrain/dataset && darknet detector train obj.data $(pwd)/examples/xyolo.cfg"
