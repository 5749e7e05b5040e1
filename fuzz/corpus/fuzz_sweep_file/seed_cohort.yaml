# A cohort around the paper patient (issue 13): 200 random patients at each of
# two motor take-over thresholds, 400 scenarios. Sample j is the same patient
# at both thresholds (docs/sweep.md).
#   knee_sweep --config config/paper.yaml --sweep examples/sweeps/cohort.yaml --jobs 2 --out cohort.csv
seed: 7
samples: 200            # random draws per grid point
parameters:
  plant.muscle.fatigue_tau_s: {normal: {mean: 29.17, sd: 5}, min: 10, max: 60}
  plant.muscle.c0: {uniform: {min: 70, max: 120}}
  plant.muscle.recovery_tau_s: {lognormal: {median: 48, sigma: 0.3}}
  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}
