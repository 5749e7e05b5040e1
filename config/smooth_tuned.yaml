# config/smooth_handover.yaml with FES gains tuned by knee_tune in the hybrid
# run itself, for ITAE (issue 12's stretch target: max |e| <= 0.5 deg after the
# ramp; docs/tuning.md):
#   knee_tune --config config/smooth_handover.yaml --loop fes --cost itae --as-configured
# Everything else is smooth_handover.yaml's. tests/regression/smooth_handover_test.cpp
# holds its figures.
extends: smooth_handover.yaml
controller:
  fes_pid:
    kp: 1.8422857268090491     # knee_tune --cost itae --as-configured (paper 1.87)
    ki: 0.0877272102305863     # (paper 0.65)
    kd: 0.39169498390723395    # (paper 0.92)
