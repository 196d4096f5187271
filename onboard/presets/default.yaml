# Controller preset "default": CoNi-MPC with the features beyond the paper that pay in the
# realistic profile (docs/onboard.md has the measured effect of each). These are the
# built-in defaults; `coni controller-config` prints every key.
feedforward: true          # the reference's flatness T and w as the input reference
estimator:
  enabled: true            # the MPC on the relative-state estimator, predicted to the command's apply time
beta:
  source: frame-filter     # the frame's angular acceleration from the target gyro
drag:
  rotor_drag_B_per_s: [0.544, 0.386, 0]  # the vehicle's rotor drag in the estimator's and the MPC's model
