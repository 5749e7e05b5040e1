# Issue 21's identification protocol (docs/identification.md): the paper
# patient under config/identification_protocol.csv, an open-loop sequence of
# currents and known motor torques, with every protection of clinical.yaml on.
# Record it (knee_sim, knee_rt or a lab system), then fit the patient with
# knee_fit. The protocol's currents and torques all lie within clinical.yaml's
# caps (the loader checks each row), and on the paper patient the knee stays
# inside clinical.yaml's range of motion and speed limit throughout.
extends: clinical.yaml
simulation:
  duration_s: 130              # issue 21: one trial (protocol v3, 130 s)
controller:
  scheduler:
    type: open_loop            # no loop: the table's current and torque, bounded by the supervisor
  open_loop:
    table_file: identification_protocol.csv
