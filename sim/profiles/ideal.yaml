# Simulator profile "ideal": perfect sensing. The paper's vehicle and rate loop, but the
# relative estimate is the truth at every control step and the target IMU reads the exact
# specific force and rate at N's origin, unfiltered. No drag, wind, mismatch or delay.
# Use it to see what the controller does when nothing is uncertain.
vehicle: paper
localisation:
  position_m: 0.0
  velocity_mps: 0.0
  attitude_rad: 0.0
imu:
  accel_noise_mps2: 0.0
  gyro_noise_radps: 0.0
  filter_window: 1
