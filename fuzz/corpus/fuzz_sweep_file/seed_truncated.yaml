seed: 3
samples: 3
parameters:
  plant.muscle.c0: {normal: {mean: 90, sd: 10}, min: 200, max: 300}
