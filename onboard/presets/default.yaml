# Controller preset "default": CoNi-MPC with the features beyond the paper that pay in the
# realistic profile (docs/onboard.md has the measured effect of each). These are the
# built-in defaults; `coni controller-config` prints every key.
feedforward: true          # the reference's flatness T and w as the input reference
estimator:
  enabled: true            # the MPC on the relative-state estimator, predicted to the command's apply time
beta:
  source: frame-filter     # the frame's angular acceleration from the target gyro
  hold_s: 0.2              # followed for 0.2 s of the horizon, then the rate held
model:
  vehicle: flown           # the controller models the vehicle it flies: its limits bound the inputs
  rotor_drag: true         # its rotor drag in the estimator's and the MPC's model
