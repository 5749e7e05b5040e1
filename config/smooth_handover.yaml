# The paper scenario (config/paper.yaml) with a smooth motor/FES hand-over
# (issue 12): the paper plant, PDT and PIDs, plus controller.handover: blend
# and controller.feedforward (docs/model.md section 10). The PDT rule still
# decides who holds authority (the mode column); tests/regression holds this
# run's figures (smooth_handover_test.cpp).
extends: paper.yaml
controller:
  handover:
    type: blend                # FES pre-activates, integrators start from the torque given, outgoing fades
    preactivate_s: 0.5         # FES leads 0.5 s before each motor->FES stage boundary (~2 T_a)
    fade_s: 0.5                # the outgoing actuator fades to 0 over 0.5 s after the switch
  feedforward: true            # G - tau_p at the reference: N m to the motor, through eq 3 inverted to u
