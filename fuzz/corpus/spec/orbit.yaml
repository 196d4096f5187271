# A periodic circle of radius 1.5 m at 1.5 m height around the target's origin, yaw facing
# the target. One lap closes on itself in position, velocity and acceleration.
name: orbit
periodic: true
start:
  position: [1.5, 0.0, 1.5]
waypoints:                    # every 45 degrees around the circle
  - [1.06066, 1.06066, 1.5]
  - [0.0, 1.5, 1.5]
  - [-1.06066, 1.06066, 1.5]
  - [-1.5, 0.0, 1.5]
  - [-1.06066, -1.06066, 1.5]
  - [0.0, -1.5, 1.5]
  - [1.06066, -1.06066, 1.5]
time:
  mode: optimise
  rho: 10
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 1.5
yaw:
  mode: face-point
  point_N_m: [0.0, 0.0, 0.0]
sample_step_s: 0.01
