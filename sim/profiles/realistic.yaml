# Simulator profile "realistic": the paper's simulation plus what a real flight has. Each
# effect is a section of its own; set its values to 0 (or enabled: false) to switch it off,
# e.g. --profile realistic --set wind.mean_W_mps=[0,0,0] --set wind.gust_sigma_W_mps=[0,0,0].
# Where each value comes from is said beside it (docs/simulator.md has the table).

# The vehicle: the paper's airframe on a PX4 autopilot's rate loop, with rotor and body drag
# (vehicles/realistic.yaml, each value with its source). How the real one differs from that
# description is the mismatch section below.
vehicle: realistic

# A light breeze (Beaufort 2, 1.6 to 3.3 m/s) with Dryden low-altitude gusts (MIL-F-8785C)
# at h = 2 m for a 20 ft wind W20 = 2.5 m/s: sigma_w = 0.1 W20 = 0.25 m/s,
# sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h_ft)^0.4 = 0.49 m/s; length scales
# L_u = h_ft / (0.177 + 0.000823 h_ft)^1.2 = 15 m and L_w = h = 2 m over an airspeed of about
# 2.5 m/s give the correlation times 6 s and 0.8 s.
wind:
  mean_W_mps: [1.5, 1.0, 0.0]
  gust_sigma_W_mps: [0.5, 0.5, 0.25]
  gust_time_constant_s: [6.0, 6.0, 0.8]

# The true vehicle is not the one its description says (and the rate loop and the controller
# assume): 3 % heavier (a battery
# or camera of 18 g, not weighed), rotors giving 5 % less thrust than modelled (a LiPo's
# voltage sag over a pack), a residual throttle-curve nonlinearity of 0.1 (2.5 % at half
# throttle, what an imperfect thrust-curve compensation leaves), and the centre of gravity
# 5 mm forward, 3 mm to the side and 10 mm below the rotors' centre (battery placement).
mismatch:
  mass_error: 0.03
  thrust_coefficient_error: -0.05
  thrust_curve_nonlinearity: 0.1
  cog_offset_B_m: [0.005, -0.003, -0.01]

# The flight controller's own gyro (MPU-6000 class): white noise 0.01 rad/s per 1 kHz
# sample (the datasheet's 0.005 deg/s/sqrt(Hz), raised by motor vibration through the
# autopilot's low-pass) and a bias of a few mrad/s left after the start-up calibration.
rate_gyro:
  noise_radps: 0.01
  bias_B_radps: [0.003, -0.002, 0.002]

# The paper's solve time, 4.58 +- 1.2 ms (its onboard computer), drawn each step and clipped
# to [2, 10] ms; 2 ms to carry the command over the serial link to the autopilot.
delay:
  computation_enabled: true
  computation_mean_s: 0.00458
  computation_sd_s: 0.0012
  computation_min_s: 0.002
  computation_max_s: 0.01
  transport_s: 0.002

# A relative-localisation system (a camera or UWB + IR system such as the paper's outdoor
# one): 50 Hz, 30 ms from the image to the estimate, its error part white and part slowly
# varying (the two add up to about the paper's sigmas), 1 % outliers of 0.5 m (a
# misidentified marker) and 2 % of the measurements lost.
localisation:
  rate_hz: 50.0
  latency_s: 0.03
  position_m: 0.015
  velocity_mps: 0.03
  attitude_rad: 0.03
  correlated:
    position_m: 0.02
    velocity_mps: 0.02
    time_constant_s: 1.0
  outlier_probability: 0.01
  outlier_m: 0.5
  dropout_probability: 0.02

# The target IMU (a MEMS unit in the vehicle's body): 0.3 m behind, 0.1 m beside and 0.2 m
# below the pad centre; mounted 0.3 to 0.6 deg off N's axes; scale errors of 0.5 to 1 %;
# biases after calibration of a few hundredths of m/s^2 and mrad/s; the drive's vibration at
# 37 Hz (an electric vehicle's motors at speed); 20 ms to reach the quadrotor over the
# wireless ROS link the paper uses.
imu:
  lever_arm_N_m: [-0.3, 0.1, -0.2]
  misalignment_rad: [0.005, -0.005, 0.01]
  accel_scale_error: [0.01, -0.01, 0.005]
  gyro_scale_error: [0.005, -0.005, 0.01]
  accel_bias_mps2: [0.05, -0.04, 0.08]
  gyro_bias_radps: [0.004, -0.003, 0.002]
  vibration:
    frequency_hz: 37.0
    accel_mps2: [0.3, 0.3, 0.5]
    gyro_radps: [0.01, 0.01, 0.005]
  latency_s: 0.02

# Ground effect over the deck (Cheeseman and Bennett's 1 / (1 - (R / 4h)^2), 5-inch props).
ground_effect:
  enabled: true
  rotor_radius_m: 0.0635

# Four skids at the corners of a 140 mm square, 40 mm below the centre (the body box is
# 80 mm tall); a 5 kN/m spring per skid (1.2 mm of compression at rest) with damping ratio
# about 0.7, and rubber-on-deck friction 0.6.
contact:
  enabled: true
  skid_half_x_m: 0.07
  skid_half_y_m: 0.07
  skid_height_m: 0.04
  stiffness_N_per_m: 5000.0
  damping_Ns_per_m: 40.0
  friction: 0.6
