# The paper's fixed-plan study: the landing (landing.yaml) re-authored for each r to start at
# (-r, 0, 2) and land on the pad at N's origin, while the target drives a circle of speed v
# and yaw rate omega. 21 x 21 x 21 = 9261 runs, each the landing plus 5 s or until touchdown.
# coni sweep trajectories/sweep-fixed-plan.yaml -o fixed-plan.csv
name: sweep-fixed-plan
scheme: fixed-plan
reference_spec: landing.yaml   # relative to this file; start.position x = -r, y and z kept
r_m: {from: 3.0, to: 5.0, step: 0.1}
v_mps: {from: 0.0, to: 2.0, step: 0.1}
omega_radps: {from: 0.01, to: 2.01, step: 0.1}
seeds: 1
first_seed: 1
duration_s: 0                  # 0: the reference's duration + 5 s, stopping at touchdown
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
