seed: 1
samples: 1000000000
parameters:
  plant.muscle.c0: {grid: [1,2,3]}
---
x: 1
