# A 60-minute therapy session (issue 13): the paper patient, gains and PDT
# scheduler (stages of 20 s, FES forced for the first 10 s of each) over 30
# blocks of 60 s of knee extension to 60 deg and 60 s of rest at 0 deg, from
# the time-angle table next to this file. Write every 10th row:
#   knee_sim --config config/session_60min.yaml --decimate 10 > session.csv
extends: paper.yaml
simulation:
  duration_s: 3600             # 60 min, 360,000 ticks
controller:
  reference:
    type: table                # session_60min_reference.csv, linear between its points
    table_file: session_60min_reference.csv
  # The paper's plain PIDs wind up over each rest (the shank rests above the
  # 0 deg reference, u is held at 0, the FES integral runs on for 55 s): the
  # next block then starts 40 deg behind. Integrating only while the output
  # is not limited keeps both loops ready (docs/pid.md).
  motor_pid:
    anti_windup: conditional_integration
  fes_pid:
    anti_windup: conditional_integration
