# Paper Fig. 7: the same knee held by FES alone for 100 s, no hand-over to the
# motor. paper.yaml with one difference, so that
#   knee_sim --config config/paper.yaml --set controller.scheduler.type=fes_only
# gives the same CSV byte for byte.
extends: paper.yaml
controller:
  scheduler:
    type: fes_only             # paper Fig. 7: FES only (dwell, period and threshold unused)
