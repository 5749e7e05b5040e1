seed: 1
parameters:
  controller.fes_pid.kp: {grid: [1.0, 1.87, 3]}
  controller.scheduler.type: {grid: [pdt, fes_only]}
