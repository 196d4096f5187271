# Controller preset "baseline": the paper's formulation, as the paper's authors flew it.
# The MPC runs on the newest relative measurement and the filtered target IMU, beta is what
# the IMU stream gives (zero), the input reference is hover, no state bound.
feedforward: false
vz_bound:
  enabled: false
estimator:
  enabled: false
beta:
  source: imu
model:
  vehicle: flown           # the vehicle's limits bound the inputs, as the paper's bounds do
  rotor_drag: false        # the paper's model has no drag
