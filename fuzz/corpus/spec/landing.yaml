# The paper's fixed plan: land on the pad at the target's origin from (-4, 0, 2) in N,
# arriving level and at rest relative to the target. The paper's study starts it at
# (-r, 0, 2): coni author trajectories/landing.yaml -o landing.csv --set start.position=[-3.3,0,2]
name: landing
start:
  position: [-4.0, 0.0, 2.0]
goal:
  position: [0.0, 0.0, 0.0]   # the pad centre; zero velocity and acceleration: level, at rest
waypoints:
  - [0.0, 0.0, 0.5]           # above the pad: the last half metre is a vertical descent
time:
  mode: optimise
  rho: 20
limits:
  max_speed_mps: 1.2
  max_accel_mps2: 1.5
  max_vertical_speed_mps: 0.6
yaw:
  mode: constant
  value_rad: 0.0              # facing the target's x axis, as it does on the pad
sample_step_s: 0.01
