seed: 2
samples: 2
parameters:
  controller.safety.fault_damping_Nm_s_rad: {uniform: {min: 0, max: 300}}
  simulation.rate_hz: {grid: [1, 100]}
