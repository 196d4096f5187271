# Controller preset "default": CoNi-MPC with the features beyond the paper that pay in the
# realistic profile (docs/onboard.md has the measured effect of each). These are the
# built-in defaults; `coni controller-config` prints every key.
feedforward: true          # the reference's flatness T and w as the input reference
estimator:
  enabled: false           # the relative-state estimator in the loop: off, as it raises e_true 10-20 % in the
                           # realistic profile's Table I (it cuts it 30-40 % in the paper profile's)
beta:
  source: frame-filter     # the frame's angular acceleration from the target gyro
