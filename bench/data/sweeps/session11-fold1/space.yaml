# A real search around the default member and xyolo-paper: 12 trials of 15 minutes, judged at
# 5-minute rungs, a quarter kept (12 -> 3 -> 1: 16 of the 36 trial-rungs that running every trial to
# its budget would take, 56% saved before any early abort).
#   bash bench/sweep_fold.sh 1 examples/sweeps/family.yaml out/sweep-fold1
# The inputs hold about the same number of cells (8x8, 7x9, 9x7), so that the loss, and so the
# early-abort criteria of one reference run, stay on one scale: 256x256, the robocup_ml frames'
# 3:4 portrait aspect, and a humanoid camera's 4:3 landscape one.
budget: 15m
rungs: 3
keep: 0.25
from_scratch: true
parameters:
  network: [xyolo-float, xyolo-paper]
  input: [256x256, 224x288, 288x224]
  learning_rate: [0.01, 0.003]
criteria_from: /work/sweep-runs/fold1/reference
