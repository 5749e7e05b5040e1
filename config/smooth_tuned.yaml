# config/smooth_handover.yaml with FES gains tuned by knee_tune in the hybrid
# run itself, for ITAE (issue 12's stretch target: max |e| <= 0.5 deg after the
# ramp; docs/tuning.md):
#   knee_tune --config config/smooth_handover.yaml --loop fes --cost itae --as-configured
# Everything else is smooth_handover.yaml's. tests/regression/smooth_handover_test.cpp
# holds its figures.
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
    c0: 95.95                  # spec §3, §9.5: calibrated torque-angle curve (N m)
    c1: 278.11                 # spec §3, §9.5: calibrated (N m/rad)
    c2: -139.05                # spec §3, §9.5: calibrated, peak 235 N m at phi = 1 rad (N m/rad^2)
    c3: 0.1                    # spec §3: assumption, force-velocity (s/rad)
    activation_tau_s: 0.26     # paper Table 1, T_a (eq 6)
    fatigue_tau_s: 29.17       # paper Table 1, T_f (eq 5)
    recovery_tau_s: 48.09      # paper Table 1, T_r (eq 5)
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
  transfer: hold               # unused with blend: the incoming loop starts bumplessly instead
  handover:
    type: blend                # FES pre-activates, integrators start from the torque given, outgoing fades
    preactivate_s: 0.5         # FES leads 0.5 s before each motor->FES stage boundary (~2 T_a)
    fade_s: 0.5                # the outgoing actuator fades to 0 over 0.5 s after the switch
  feedforward: true            # G - tau_p at the reference: N m to the motor, through eq 3 inverted to u
  fatigue_source: observer     # spec §4 step 6, §9.6: the scheduler reads the controller's estimate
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
    kp: 1.8422857268090491   # knee_tune --cost itae --as-configured (paper 1.87)
    ki: 0.0877272102305863  # (paper 0.65)
    kd: 0.39169498390723395  # (paper 0.92)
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
