#pragma once
// The relative model against the world-frame simulation: the simulator (ideal mode) flies
// smooth, varying commands; the relative model is integrated alongside from the same
// initial relative state, fed the exact target IMU; the two must agree.
#include <string>

#include "coni/sim/simulator.hpp"

namespace coni::sim {

struct ModelCheckResult {
  std::string motion;
  double seconds = 0.0;
  double step_s = 0.0;
  long steps = 0;
  double max_position_error_m = 0.0;
  double max_velocity_error_mps = 0.0;
  double max_attitude_error_rad = 0.0;
};

// The smooth test command at time t: thrust and body rates as slow sinusoids.
mpc::Command modelCheckCommand(double t_s);

// Runs `seconds` of simulation with config.step_s steps; config.quadrotor.mode is forced to
// "ideal", as the model takes the applied rates and thrust as its input, and the body's
// effects (drag, wind, mismatch, ground effect, contact, delay, faults) are switched off.
ModelCheckResult runModelCheck(SimulatorConfig config, double seconds);

}  // namespace coni::sim
