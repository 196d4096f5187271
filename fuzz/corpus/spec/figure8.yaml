# A periodic 8-shape around the vehicle through four rings fixed to its four sides, as in
# the paper's ring-crossing run. The ring centres, in N (the scene file comes with the
# geometry issue and must match them):
#   front ring  ( 1.3,  0.0, 1.0), its normal along x
#   back ring   (-1.3,  0.0, 1.0), its normal along x
#   left ring   ( 0.0,  1.0, 1.0), its normal along y
#   right ring  ( 0.0, -1.0, 1.0), its normal along y
# The path flies in through the front ring, straight over the vehicle and out through the
# back one, turns through a 270-degree lobe (a circle of radius 1.6 m centred at
# (-1.6, 1.6)) into the left ring, crosses over the vehicle again and out through the right
# one, and turns through the mirror lobe (centred at (1.6, -1.6)) back to the front: two
# lobes that cross above the vehicle's centre. The rings are crossed along their normals.
name: figure8
periodic: true
start:
  position: [1.6, 0.0, 1.0]      # on the front ring's axis, 0.3 m outside it
waypoints:
  - [1.3, 0.0, 1.0]              # front ring
  - [-1.3, 0.0, 1.0]             # back ring
  - [-1.6, 0.0, 1.0]             # back-left lobe, every 45 degrees, clockwise
  - [-2.731, 0.469, 1.0]
  - [-3.2, 1.6, 1.0]
  - [-2.731, 2.731, 1.0]
  - [-1.6, 3.2, 1.0]
  - [-0.469, 2.731, 1.0]
  - [0.0, 1.6, 1.0]
  - [0.0, 1.0, 1.0]              # left ring
  - [0.0, -1.0, 1.0]             # right ring
  - [0.0, -1.6, 1.0]             # front-right lobe, every 45 degrees, counter-clockwise
  - [0.469, -2.731, 1.0]
  - [1.6, -3.2, 1.0]
  - [2.731, -2.731, 1.0]
  - [3.2, -1.6, 1.0]
  - [2.731, -0.469, 1.0]
time:
  mode: optimise
  rho: 10
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 1.5
yaw:
  mode: velocity
sample_step_s: 0.01
