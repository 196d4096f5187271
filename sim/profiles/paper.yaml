# Simulator profile "paper" (the default): the paper's simulation and nothing else. These are
# the built-in defaults, written out here so that the profile says what it is.
# The vehicle: the paper's 591.8 g quadrotor, thrust-to-weight 2.03, on a simple rate loop and
# with no drag (vehicles/paper.yaml); no mismatch between it and the truth.
vehicle: paper
quadrotor:
  mode: rate-loop
# The simulated relative localisation: Gaussian white noise with the paper's sigmas, a fresh
# measurement at every control step (100 Hz), no latency.
localisation:
  position_m: 0.025     # sigma(p) per axis
  velocity_mps: 0.025   # sigma(v) per axis
  attitude_rad: 0.044   # sigma(theta(q)) per axis, 5 degrees
  latency_s: 0.0
  rate_hz: 0.0
# The target IMU: the paper's sigmas and its average filter; beta fed as zero.
imu:
  rate_hz: 200.0
  accel_noise_mps2: 0.025  # sigma(a) per axis
  gyro_noise_radps: 0.044  # sigma(Omega) per axis, 5 deg/s
  filter_window: 10
  estimate_beta: false
