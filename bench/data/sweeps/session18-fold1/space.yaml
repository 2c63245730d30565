budget: 15m
rungs: 3
keep: 0.25
from_scratch: true
parameters:
  network: [xyolo-float, xyolo-paper]
  input: [256x256, 224x288, 288x224]
  learning_rate: [0.01, 0.003]
criteria_from: {xyolo-float: /work/sw18/ref-float, xyolo-paper: /work/sw18/ref-paper}
