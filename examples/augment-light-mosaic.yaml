# The light preset (examples/augment-light.yaml) with AlexeyAB's mosaic: half the batches are
# mosaics of four augmented images. xyolo train --augment examples/augment-light-mosaic.yaml
geometric: {jitter: 0.1, flip: 0.5}
photometric: {hue: 0.05, saturation: 1.3, exposure: 1.3}
motion_blur: {probability: 0}
shadows: {probability: 0}
sunlight: {probability: 0}
mosaic: {probability: 0.5}
