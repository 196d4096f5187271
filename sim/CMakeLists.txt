coni_add_library(sim
  SOURCES src/target_motion.cpp src/target_imu.cpp src/quadrotor.cpp src/relative_estimate.cpp src/simulator.cpp
          src/model_check.cpp src/closed_loop.cpp src/run_report.cpp
  PUBLIC_DEPS coni_mpc coni_common)
