# Light augmentation for short runs on tiny objects (docs/benchmarks.md, accuracy): small jitter,
# flips, mild colour, no blur, shadows or sunlight. xyolo train --augment examples/augment-light.yaml
geometric: {jitter: 0.1, flip: 0.5}
photometric: {hue: 0.05, saturation: 1.3, exposure: 1.3}
motion_blur: {probability: 0}
shadows: {probability: 0}
sunlight: {probability: 0}
