# coni's simulator as the systems a MAVLink link meets (docs/vehicle-sim.md): PX4's subset of
# offboard body-rate control, the target vehicle's IMU and the relative localisation, in
# wall-clock time; for `coni vehicle-sim`, which `coni onboard` is tested against.
coni_add_library(vehicle_sim
  SOURCES src/autopilot.cpp src/vehicle_simulation.cpp src/truth_log.cpp src/runner.cpp
  PUBLIC_DEPS coni_sim coni_px4 coni_link coni_mavlink coni_common)
