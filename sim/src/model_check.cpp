#include "coni/sim/model_check.hpp"

#include <cmath>

#include "coni/common/rotation.hpp"

namespace coni::sim {
namespace {

// max() that keeps a NaN once seen, so that a diverged run cannot look like a pass.
double worst(double so_far, double value) { return (value > so_far || std::isnan(value)) ? value : so_far; }

}  // namespace

mpc::Command modelCheckCommand(double t_s) {
  mpc::Command command;
  command.thrust_mps2 = kGravity_mps2 + 1.5 * std::sin(1.3 * t_s);
  command.rate_B_radps = {0.8 * std::sin(0.9 * t_s), 0.6 * std::sin(1.1 * t_s + 1.0), 0.5 * std::cos(0.7 * t_s)};
  return command;
}

ModelCheckResult runModelCheck(SimulatorConfig config, double seconds) {
  // The model takes the applied rates and thrust as its input and knows no drag, wind, deck
  // contact or mismatch: those are off here, and the command applies at once.
  config.quadrotor.mode = "ideal";
  config.vehicle.drag = {};
  config.wind = {};
  config.mismatch = {};
  config.ground_effect.enabled = false;
  config.contact.enabled = false;
  config.delay = {};
  config.faults = {};
  Simulator simulator(config);
  const TargetMotion& motion = simulator.motion();
  const double h = config.step_s;

  ModelCheckResult result;
  result.motion = config.motion.type;
  result.seconds = seconds;
  result.step_s = h;
  result.steps = std::lround(seconds / h);

  mpc::StateVector x = simulator.trueRelativeState().toVector();
  for (long k = 0; k < result.steps; ++k) {
    const double t = k * h;
    const mpc::Command command = modelCheckCommand(t);
    // The relative model sees the exact IMU at each RK4 stage time.
    x = mpc::rk4Step(x, command.toVector(), h, [&](double tau) { return motion.at(t + tau).exactImu(); });
    simulator.advance(command, h);

    const mpc::RelativeState truth = simulator.trueRelativeState();
    const mpc::RelativeState model = mpc::RelativeState::fromVector(x);
    result.max_position_error_m = worst(result.max_position_error_m, (model.p_N_m - truth.p_N_m).norm());
    result.max_velocity_error_mps = worst(result.max_velocity_error_mps, (model.v_N_mps - truth.v_N_mps).norm());
    result.max_attitude_error_rad = worst(result.max_attitude_error_rad, rotationAngleBetween(model.q_NB, truth.q_NB));
  }
  return result;
}

}  // namespace coni::sim
