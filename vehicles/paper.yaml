# Vehicle "paper": the quadrotor of the paper's experiments as its simulation flew it, a
# 591.8 g quad-X of 204 x 198 mm with thrust-to-weight 2.03, on the paper's simple rate loop
# and with no drag (the paper's simulation models none). These are also the built-in
# defaults of coni::vehicles::VehicleDescription. `coni vehicle paper` prints every key.
name: paper
mass_kg: 0.5918
thrust_to_weight: 2.03
hover_throttle: 0.4926
inertia_kgm2: [2.3e-3, 2.4e-3, 4.0e-3]
arm_length_m: 0.072
yaw_torque_per_thrust_m: 0.016
motor_time_constant_s: 0.03
rate_loop:
  kp_per_s: [20.0, 20.0, 8.0]
  ki_per_s2: [5.0, 5.0, 2.0]
  kd: [0.0, 0.0, 0.0]
  integral_limit_rad: 0.3
drag:
  rotor_drag_B_per_s: [0.0, 0.0, 0.0]
  body_drag_per_m: 0.0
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
  rate_loop: "chosen, not measured: the paper gives no rate-loop gains; a body-rate PID that follows its commanded rates within tens of ms"
  drag: "none: the paper's simulation models no drag"
  limits: "the paper's input bounds, 2 <= T <= 20 m/s^2 and |w| <= 3.14 rad/s, with T capped at what the rotors give (2.03 g = 19.91 m/s^2)"
