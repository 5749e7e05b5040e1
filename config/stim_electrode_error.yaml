# The paper scenario with the electrode coming off at 65 s, while FES holds
# the knee (docs/safety.md, issue 22): the motor takes over.
extends: paper.yaml
faults:
  stimulator:
    electrode_error_at_s: 65
