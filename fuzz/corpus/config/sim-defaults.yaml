seed: 1  # every random draw of a run follows from it
step_s: 0.001  # world integration step (RK4) and rate-loop period
initial_position_N_m: [-1, 0, 2]  # quadrotor start relative to the target, in N
initial_velocity_N_mps: [0, 0, 0]  # its relative velocity dp/dt in N
initial_rotation_N_rad: [0, 0, 0]  # rotation vector of its attitude q_NB
motion:   # the target's motion in W
  type: still  # still, circle, s-curve, random or deck
  speed_mps: 1  # v: circle and deck speed, s-curve mean speed
  yaw_rate_radps: 0.5  # omega: circle and deck yaw rate (circle radius v/omega)
  ramp_s: 2  # speed (and circle yaw rate) rise smoothly from rest over this time
  initial_position_W_m: [0, 0, 0]  # target position at t = 0, in W
  initial_yaw_rad: 0  # target heading at t = 0
  s_curve:   # type s-curve
    heading_amplitude_rad: 0.5  # heading swings +- this about the initial yaw
    period_s: 16  # period of the heading swing
    speed_amplitude_mps: 0  # A in speed = speed_mps + A sin(x) - B cos(2x), x = 2 pi t / speed_period_s
    speed_second_harmonic_mps: 0  # B in the speed above
    speed_period_s: 10  # period of the speed variation
  random:   # type random (seeded by the simulation seed)
    max_speed_mps: 1  # speed stays in [0, max]
    max_accel_mps2: 0.5  # bound on |d speed/dt| after the ramp
    max_yaw_rate_radps: 0.5  # bound on |yaw rate|
    max_yaw_accel_radps2: 0.5  # bound on |yaw acceleration|
    components: 4  # number of sinusoids in speed and in heading
  deck:   # type deck: a circle that also rolls, pitches and heaves
    roll_amplitude_rad: 0.08  # roll = this * sin(2 pi t / roll_period_s)
    roll_period_s: 7
    pitch_amplitude_rad: 0.05  # pitch = this * sin(2 pi t / pitch_period_s + 1)
    pitch_period_s: 9
    heave_amplitude_m: 0.2  # height = this * sin(2 pi t / heave_period_s)
    heave_period_s: 8
quadrotor:   # the agent's body and low-level rate loop
  mode: rate-loop  # rate-loop (PID, rotors, limits) or ideal (commands act exactly)
  mass_kg: 0.5918
  thrust_to_weight: 2.03  # all rotors at full thrust over the weight
  inertia_kgm2: [0.0023, 0.0024, 0.004]  # diagonal of the inertia in B
  arm_length_m: 0.072  # rotor offset from the centre along x and along y
  yaw_torque_per_thrust_m: 0.016  # rotor drag torque per unit rotor thrust
  motor_time_constant_s: 0.03  # first-order lag of each rotor's thrust
  rate_kp_per_s: [20, 20, 8]  # rate PID proportional gain (angular accel per rate error)
  rate_ki_per_s2: [5, 5, 2]  # rate PID integral gain
  rate_kd: [0, 0, 0]  # rate PID derivative gain (on the measured rate)
  rate_integral_limit_rad: 0.3  # anti-windup clamp of the integral, per axis
imu:   # the target IMU and its filter
  rate_hz: 200  # IMU sample rate
  accel_noise_mps2: 0.025  # 1 sigma per axis on the specific force
  gyro_noise_radps: 0.044  # 1 sigma per axis on the body rate
  filter_window: 10  # samples in the moving-average filter (1: none)
  estimate_beta: false  # estimate beta from the filtered gyro (the paper feeds zero)
estimate:   # noise and latency of the relative estimate
  position_m: 0.025  # 1 sigma per axis on p
  velocity_mps: 0.025  # 1 sigma per axis on v
  attitude_rad: 0.044  # 1 sigma per axis of the attitude error's rotation vector
  latency_s: 0  # the estimate describes the truth this long ago
