# The paper's fixed-point study: the quadrotor holds (-r, 0, 2) in the target's frame N while
# the target drives a circle of speed v and yaw rate omega (radius v / omega). 21 x 21 x 21 =
# 9261 runs of 20 s. coni sweep trajectories/sweep-fixed-point.yaml -o fixed-point.csv
name: sweep-fixed-point
scheme: fixed-point
point_N_m: [0.0, 0.0, 2.0]   # at r = 0; each run holds (-r, 0, 2)
r_m: {from: 0.0, to: 2.0, step: 0.1}
v_mps: {from: 0.0, to: 2.0, step: 0.1}
omega_radps: {from: 0.01, to: 2.01, step: 0.1}
seeds: 1
first_seed: 1
duration_s: 20
profile: paper
motion_type: circle
fail_above_m: 0.30
# The paper's formulation (what `--controller baseline` flies): the study is the paper's, and
# its controller ran on the newest estimate with beta = 0, a hover input reference and no drag model. Drop
# these four keys to sweep the default controller (the estimator in the loop, docs/onboard.md).
controller:
  estimator: {enabled: false}
  beta: {source: imu}
  feedforward: false
  model: {rotor_drag: false}
