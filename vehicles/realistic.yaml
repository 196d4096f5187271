# Vehicle "realistic": the paper's airframe as a real flight has it, on a PX4 autopilot's rate
# loop and with rotor and body drag. The simulator's `realistic` profile flies it; how the
# real vehicle differs from this description (mass, thrust, thrust curve, centre of gravity)
# is the profile's `mismatch` section, not part of the description.
name: realistic
mass_kg: 0.5918
thrust_to_weight: 2.03
hover_throttle: 0.4926
inertia_kgm2: [2.3e-3, 2.4e-3, 4.0e-3]
arm_length_m: 0.072
yaw_torque_per_thrust_m: 0.016
motor_time_constant_s: 0.03
# PX4's default multicopter rate controller has an integral gain of 0.2 against a proportional
# gain of 0.15 (I / P = 1.33 per second) and an integrator limit of 0.3 of the full torque
# (MC_ROLLRATE_P, MC_ROLLRATE_I, MC_RR_INT_LIM): ki = 1.33 x kp on roll and pitch, 0.5 x kp on
# yaw (MC_YAWRATE_I / MC_YAWRATE_P), and the clamp at 0.3 of the full roll torque
# (2 l f_max = 0.42 N m, 55 rad/s^2 over J_x), i.e. 55 / ki = 2.0 rad.
rate_loop:
  kp_per_s: [20.0, 20.0, 8.0]
  ki_per_s2: [26.7, 26.7, 4.0]
  kd: [0.0, 0.0, 0.0]
  integral_limit_rad: 2.0
drag:
  rotor_drag_B_per_s: [0.544, 0.386, 0.0]
  body_drag_per_m: 0.02
limits:
  thrust_min_mps2: 2.0
  thrust_max_mps2: 19.9
  rate_max_xy_radps: 3.14
  rate_max_z_radps: 3.14
sources:
  mass_kg: "the paper, Real-World Experiment: 'The quadrotor weighs 591.8g'"
  thrust_to_weight: "the paper, Real-World Experiment: 'a thrust-to-weight ratio of 2.03'"
  hover_throttle: "1 / thrust_to_weight (a linear thrust curve); not measured: calibrate it on the real vehicle (docs/vehicle-description.md)"
  inertia_kgm2: "an estimate, not measured: a 0.59 kg quad-X of the paper's 204 x 198 mm (motors at the arms, battery at the centre)"
  arm_length_m: "the paper's 144 mm rotor spacing (the rings' 420 mm for a 203.9 x 197.5 mm body): 72 mm along x and y"
  yaw_torque_per_thrust_m: "an estimate: the typical rotor torque coefficient of 5-inch propellers (about 0.016 m)"
  motor_time_constant_s: "an estimate: the 20 to 50 ms lag of a brushless motor with a 5-inch propeller"
  rate_loop: "PX4's default multicopter rate controller: I / P = 0.2 / 0.15 on roll and pitch, 0.1 / 0.2 on yaw, integrator limit 0.3 of the full torque"
  drag: "rotor drag: the coefficients Faessler, Franchi and Scaramuzza identified on their quadrotor of this class (IEEE RA-L 2018), not measured on this one: fit your own with scripts/fit-rotor-drag (docs/vehicle-description.md); body drag: rho Cd A / (2 m) with rho 1.225 kg/m^3, Cd 1, A = 0.02 m^2 (the frame edge-on), m = 0.5918 kg"
  limits: "the paper's input bounds, 2 <= T <= 20 m/s^2 and |w| <= 3.14 rad/s, with T capped at what the rotors give (2.03 g = 19.91 m/s^2)"
