seed: 1  # every random draw of a run follows from it
step_s: 0.001  # world integration step (RK4) and rate-loop period
start_from_reference: true  # fly: start on the reference's first state (true) or at initial_position/velocity/rotation (false)
start_offset_N_m: [0, 0, 0]  # fly: added to the start position, a start away from the reference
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
vehicle: paper  # the vehicle flown: a shipped description (paper, realistic) or the path of a vehicle YAML (docs/vehicle-description.md)
quadrotor:   # how the vehicle is flown
  mode: rate-loop  # rate-loop (PID, rotors, limits) or ideal (commands act exactly)
imu:   # the target IMU and its filter
  rate_hz: 200  # IMU sample rate
  accel_noise_mps2: 0.025  # 1 sigma per axis on the specific force
  gyro_noise_radps: 0.044  # 1 sigma per axis on the body rate
  filter_window: 10  # samples in the moving-average filter (1: none)
  estimate_beta: false  # estimate beta from the filtered gyro (the paper feeds zero)
  lever_arm_N_m: [0, 0, 0]  # where the IMU sits in N (the paper: at N's origin)
  misalignment_rad: [0, 0, 0]  # rotation vector from N's axes to the IMU's
  accel_scale_error: [0, 0, 0]  # the accelerometer reads (1 + this) times, per axis
  gyro_scale_error: [0, 0, 0]  # the gyro reads (1 + this) times, per axis
  accel_bias_mps2: [0, 0, 0]  # accelerometer bias, per axis
  gyro_bias_radps: [0, 0, 0]  # gyro bias, per axis
  vibration:   # a sinusoidal vibration at the engine's frequency
    frequency_hz: 0  # of the vibration (an engine's or motor's); aliases above half the sample rate
    accel_mps2: [0, 0, 0]  # amplitude per axis on the specific force; 0 = off
    gyro_radps: [0, 0, 0]  # amplitude per axis on the gyro
  latency_s: 0  # the controller gets each filtered sample this much later
localisation:   # the relative localisation system's measurements: rate, latency, noise, outliers, dropouts
  position_m: 0.025  # white noise, 1 sigma per axis on p
  velocity_mps: 0.025  # white noise, 1 sigma per axis on v
  attitude_rad: 0.044  # 1 sigma per axis of the attitude error's rotation vector
  latency_s: 0  # the estimate describes the truth this long ago
  rate_hz: 0  # 0: a fresh estimate at every control step (the paper's); else measurements at this rate
  correlated:   # noise correlated in time (Gauss-Markov)
    position_m: 0  # stationary 1 sigma per axis of a Gauss-Markov error on p; 0 = off
    velocity_mps: 0  # the same on v
    time_constant_s: 1  # its correlation time: autocorrelation exp(-lag / this)
  outlier_probability: 0  # per measurement, the chance it is an outlier
  outlier_m: 0.5  # an outlier's position error, in a random direction
  dropout_probability: 0  # per measurement, the chance it never arrives
wind:   # mean wind and gusts (off: 0)
  mean_W_mps: [0, 0, 0]  # mean wind in W; 0 with no gusts = off
  gust_sigma_W_mps: [0, 0, 0]  # gusts: stationary 1 sigma per axis of a first-order Gauss-Markov process
  gust_time_constant_s: [5, 5, 1]  # gusts: correlation time per axis (Dryden: length scale / airspeed)
mismatch:   # the true vehicle against its description, which the rate loop and the controller assume (off: 0)
  mass_error: 0  # true mass = quadrotor.mass_kg (1 + this)
  thrust_coefficient_error: 0  # each rotor gives (1 + this) times the thrust asked of it
  thrust_curve_nonlinearity: 0  # c: a rotor asked for u of its maximum gives u + c u (1 - u) (rate-loop mode)
  cog_offset_B_m: [0, 0, 0]  # centre of gravity from the rotors' centre, in B (rate-loop mode)
rate_gyro:   # noise and bias of the quadrotor's own gyro in its rate loop (off: 0)
  noise_radps: 0  # 1 sigma per axis of the rate loop's gyro, per rate-loop sample; 0 = off
  bias_B_radps: [0, 0, 0]  # its bias, in B
delay:   # computation and transport delay of the command
  computation_enabled: false  # the command applies after a drawn solve time
  computation_mean_s: 0.00458  # mean solve time (the paper's 4.58 ms)
  computation_sd_s: 0.0012  # its standard deviation (the paper's 1.2 ms)
  computation_min_s: 0.001  # the draw is clipped to [min, max]
  computation_max_s: 0.01
  transport_s: 0  # fixed delay from the computer to the rate loop; 0 = off
ground_effect:   # more thrust close above the deck
  enabled: false  # thrust grows as 1 / (1 - (R / 4h)^2) near the deck plane
  rotor_radius_m: 0.0635  # R, the propeller radius
contact:   # the skids and their contact with the deck plane z_N = 0
  enabled: false  # skids in the deck plane are pushed out (spring-damper, Coulomb friction)
  skid_half_x_m: 0  # skids at (+-half_x, +-half_y, -height) in B; both halves 0: one point
  skid_half_y_m: 0
  skid_height_m: 0.02  # from the body's centre down to the skids; touchdown is a skid on the deck
  stiffness_N_per_m: 5000  # per skid
  damping_Ns_per_m: 40  # per skid, on the normal speed
  friction: 0.6  # Coulomb coefficient
faults:   # faults injected in time windows (docs/simulator.md)
  estimate_dropout:   # no relative estimate arrives
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
  estimate_nan:   # the estimates that arrive are NaN
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
  estimate_outlier:   # the estimates are off by a fixed distance
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
    magnitude_m: 1  # each estimate's position is this far off, in a random direction
  imu_dropout:   # the target IMU delivers nothing
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
  imu_outlier:   # the target IMU's samples carry spikes
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
    accel_mps2: 20  # spike on the specific force, random direction
    gyro_radps: 2  # spike on the gyro, random direction
  latency_step:   # the estimate's latency steps up
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
    extra_latency_s: 0.1  # added to the estimate's latency
  rotor_loss:   # one rotor loses part of its thrust (rate-loop mode)
    start_s: 0  # the (first) window opens at this time
    duration_s: 0  # each window's length; 0 = off
    rate_per_s: 0  # 0: one window; > 0: windows open as a Poisson process of this rate from start_s
    rotor: 0  # which rotor, 0..3
    fraction: 0.3  # the fraction of its thrust lost
