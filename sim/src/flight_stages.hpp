#pragma once
// The stages of sim::fly (closed_loop.cpp), each in its own file: the start resolved, the
// outcome judged at each step and at the end, the metrics accumulated. Private to coni_sim.
#include <string>
#include <vector>

#include "coni/geometry/contact.hpp"
#include "coni/sim/closed_loop.hpp"

namespace coni::sim::detail {

// The height in N of the body's lowest skid (the deck plane is z = 0).
double lowestSkid_m(const ContactConfig& contact, const Eigen::Vector3d& p_N_m, const Eigen::Quaterniond& q_NB);

// Sets the config's initial state to where the flight starts (the window's first state when
// start_from_reference, plus start_offset_N_m) and returns that position. Throws InputError
// for an initial_* given beside start_from_reference, or a start with a skid below the deck.
Eigen::Vector3d resolveStart(SimulatorConfig& config, const mpc::ReferenceWindow& window);

// The flight's end: judged on the truth at each step, and once more when the loop is over.
class FlightJudge {
 public:
  FlightJudge(const FlightOptions& options, const ContactConfig& contact, FlightMetrics& metrics);
  // False when this step ends the flight (diverged, a collision, a touchdown).
  bool keepFlying(double t_s, const mpc::RelativeState& truth, double true_error_m);
  // After the last step: the outcome of a flight that nothing ended, and of one whose steps
  // fell back too often; the touchdown of a landing that never touched down.
  void finish(double end_t_s, const mpc::RelativeState& truth_at_end);

 private:
  void decide(FlightOutcome outcome, double t_s, std::string object, std::string reason);
  const FlightOptions& options_;
  const ContactConfig& contact_;
  const geometry::SceneContact scene_;
  FlightMetrics& metrics_;
  bool decided_ = false;
  double initial_true_error_m_ = -1.0;
};

// One control step's figures, as the metrics take them.
struct StepFigures {
  double t_s = 0.0;
  double error_m = 0.0, true_error_m = 0.0, x0_error_m = 0.0;  // e, e_true, e_x0 (FlightMetrics)
  bool measured = false;                                        // a measurement has arrived
  const mpc::SolveInfo* solve = nullptr;
  double input_time_us = 0.0, step_time_us = 0.0;
  bool fault_active = false;
  const mpc::Command* command = nullptr;
  double command_delay_s = 0.0;
};

// The metrics summed over the steps and closed at the end (means, spreads, fault recovery).
class FlightAccumulator {
 public:
  FlightAccumulator(const FlightOptions& options, const mpc::ControllerConfig& controller, FlightMetrics& metrics, long steps);
  void add(const StepFigures& step);
  // After the judge's finish: the outcome decides whether a recovery counts.
  void finish(double end_t_s);

 private:
  const FlightOptions& options_;
  const mpc::ControllerConfig& controller_;
  FlightMetrics& m_;
  std::vector<double> solver_us_, preparation_us_, feedback_us_, input_us_, step_us_, period_us_, true_errors_, step_times_;
};

}  // namespace coni::sim::detail
