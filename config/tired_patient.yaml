# Issue 15's tired patient: the paper scenario, except that the patient tires
# faster (T_f 18 s, T_r 70 s) and is 20 % weaker (c0..c2 x 0.8) than the
# controller believes. controller.model states the controller's belief (the
# paper's patient); every controller.model key left out is the plant's value.
# The scheduler reads the fatigue estimator (docs/model.md section 11).
plant:
  shank:
    mass_kg: 4.23              # spec §3: shank+foot = 0.061 x 69.4 kg body mass (Winter); Table 1's 69.4 kg is body mass
    com_distance_m: 0.37       # paper Table 1, l_c
    inertia_kgm2: 0.769        # spec §3, §9.4: Table 1's 0.19 about the CoM plus m l_c^2, about the knee
    gravity_mps2: 10           # paper Table 1, g
    theta_eq_rad: 0            # spec §9.3: theta measured from the hanging shank
  passive:
    phi0_rad: 1.2              # spec §9.3: Table 1's "equilibrium position of knee" read as the passive rest flexion
    d1: 2.0                    # spec §3: assumption, passive knee stiffness (N m/rad)
    d2: 4.0                    # spec §3, §9.4: assumption, leg + orthosis damping (N m s/rad)
    d3: 0.001                  # spec §3: assumption, flexion end stop gain (N m)
    d4: 4.0                    # spec §3: assumption, flexion end stop rate (1/rad)
    d5: 2.0                    # spec §3: assumption, extension end stop gain (N m)
    d6: -10.0                  # spec §3: assumption, extension end stop rate (1/rad)
  muscle:
    c0: 76.76                  # issue 15: 0.8 x the paper's 95.95 (a weaker patient)
    c1: 222.488                # issue 15: 0.8 x 278.11
    c2: -111.24                # issue 15: 0.8 x -139.05
    c3: 0.1                    # spec §3: assumption, force-velocity (s/rad)
    activation_tau_s: 0.26     # paper Table 1, T_a (eq 6)
    fatigue_tau_s: 18          # issue 15: tires faster than the paper's 29.17 s
    recovery_tau_s: 70         # issue 15: recovers slower than the paper's 48.09 s
    mu_min: 2.61e-9            # paper Table 1, mu_min (eq 5)
  stimulator:
    threshold_current_mA: 18.1   # paper Table 1, I_t (eq 4)
    saturation_current_mA: 60    # paper Table 1, I_s (eq 4)

initial_state:
  theta_rad: 0                 # spec §3: shank hanging
  omega_rad_s: 0               # spec §3: at rest
  activation: 0                # spec §3: muscle at rest
  fatigue: 1                   # spec §3: fresh muscle (mu = 1)

simulation:
  duration_s: 100              # paper §2.3: 100 s simulated
  rate_hz: 100                 # spec §1: 10 ms ticks
  integrator: rk4              # spec §6 default
  substeps: 10                 # spec §6: RK4 steps per tick
  cvode:
    rtol: 1.0e-10              # spec §6, §7 default
    atol: 1.0e-12              # spec §6, §7 default

controller:
  transfer: hold               # spec §4 step 4 default: integrators untouched at a switch
  fatigue_source: estimator    # issue 15: the estimator corrects mu_hat from the measured angle
  estimator:
    disturbance_noise_Nm_per_sqrt_s: 0.14  # issue 24: a torque-disturbance state (docs/model.md section 12)
  model:                       # the controller's belief: the paper's patient (spec §3)
    muscle:
      c0: 95.95
      c1: 278.11
      c2: -139.05
      fatigue_tau_s: 29.17
      recovery_tau_s: 48.09
  reference:
    type: ramp_hold            # paper §2.2.2: ramp then hold
    target_deg: 60             # paper §2.2.2: 60 deg knee extension
    ramp_s: 5                  # paper §2.2.2: reached linearly in 5 s
  motor_pid:
    kp: 231.17                 # paper §2.3, motor PID (N m/rad)
    ki: 454.32                 # paper §2.3, motor PID (N m/(rad s))
    kd: 45.39                  # paper §2.3, motor PID (N m s/rad)
    # The paper's plain PID (docs/pid.md): no anti-windup, no integral clamp
    # (integral_min/max absent), unfiltered derivative of the error.
    anti_windup: none
    derivative_filter_tau_s: 0
    derivative_on: error
  fes_pid:
    kp: 1.87                   # paper §2.3, FES PID (1/rad)
    ki: 0.65                   # paper §2.3, FES PID (1/(rad s))
    kd: 0.92                   # paper §2.3, FES PID (s/rad)
    # The paper's plain PID (docs/pid.md): no anti-windup, no integral clamp
    # (integral_min/max absent), unfiltered derivative of the error.
    anti_windup: none
    derivative_filter_tau_s: 0
    derivative_on: error
  scheduler:
    type: pdt                  # paper eq 12, spec §5: persistent dwell time
    dwell_s: 10                # paper: dwell tau = 10 s (FES forced)
    period_s: 20               # paper: period T = 20 s
    fatigue_threshold: 0.95    # paper, spec §5: mu_th, motor takes over below it (§9.2)
  # The safety supervisor's defaults (docs/safety.md): none of them binds in
  # this run (θ 0…66.6°, |ω| ≤ 51°/s, motor torque ≤ 14.9 N·m, current ≤ 45.9 mA).
  safety:
    max_current_mA: 100
    max_torque_Nm: 40
    theta_min_deg: -20
    theta_max_deg: 90
    theta_margin_deg: 5
    max_speed_deg_s: 200
    max_step_deg: 10
