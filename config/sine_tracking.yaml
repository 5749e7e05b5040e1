# Sine tracking: the paper plant and gains following a slow sine (spec §4
# "sine" reference) instead of the 60 deg hold, under the PDT scheduler.
extends: paper.yaml
simulation:
  duration_s: 60               # scenario choice: three sine periods
controller:
  reference:
    type: sine                 # spec §4: offset + amplitude sin(2 pi f t)
    offset_deg: 40             # scenario choice: mid-range of the paper's 0-60 deg (so t = 0 is a 40 deg step)
    amplitude_deg: 20          # scenario choice: swings 20-60 deg
    frequency_hz: 0.05         # scenario choice: 20 s period, slow enough for the FES loop
