# Every effect on every image (the previews in docs/augmentation.md): xyolo augment --config FILE.
# Keys and ranges: schemas/augment-config.schema.json; absent keys keep their defaults.
motion_blur: {probability: 1}
shadows: {probability: 1}
sunlight: {probability: 1}
