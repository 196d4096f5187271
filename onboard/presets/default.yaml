# Controller preset "default": CoNi-MPC with the features beyond the paper that pay in the
# realistic profile (docs/onboard.md has the measured effect of each): the flatness
# feed-forward, the relative-state estimator, beta from the target gyro held for beta.hold_s,
# the modelled vehicle's rotor drag. These are the built-in defaults (OnboardConfig{}), so
# this preset sets no key: `coni controller-config` prints every one with its default.
{}
