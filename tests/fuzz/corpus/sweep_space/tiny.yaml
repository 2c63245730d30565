# A sweep that runs in a few minutes on 2 cores (xyolo sweep DATASET --space examples/sweeps/tiny.yaml
# -o SWEEP): 4 trials of 300 iterations, paused at 100 and 200, half of them kept at each rung.
iterations: 300
rungs: 3
keep: 0.5
parameters:
  network: [xyolo-float, xyolo-paper]
  learning_rate: [0.01, 0.003]
