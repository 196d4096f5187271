#pragma once
// The closed loop: the world-frame simulator, the onboard controller at its control rate
// (CoNi-MPC on the relative-state estimator fed with the stamped measurements, the IMU
// samples and its commands, or as in the paper on the newest measurement and filtered IMU),
// the reference window; the paper's metrics (the flight log: flight_log.hpp).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "coni/geometry/scene.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::sim {

struct FlightOptions {
  double duration_s = 20.0;
  double control_period_s = 0.01;    // 100 Hz, as in the paper
  bool stop_at_touchdown = false;    // for a reference that ends on the pad
  bool keep_log = true;
  // Collision with the scene's objects ends the flight (null: no scene). A box marked
  // landing_target may be touched: that is the touchdown.
  const geometry::Scene* scene = nullptr;
  // A touchdown lands only on the pad (the scene's landing target, else within
  // pad_radius_m of N's origin) and below touchdown_max_speed_mps relative to it.
  double pad_radius_m = 0.25;             // half the paper-sized 0.5 m pad
  double touchdown_max_speed_mps = 1.0;   // what skids take without bouncing or tipping
  // Diverged: e_true beyond the start's error plus this, a non-finite state, or more than
  // this fraction of the steps fell back.
  double divergence_error_m = 2.0;
  double fallback_failure_fraction = 0.5;
  // Recovered from a fault: e_true back within recovery_band_m of its mean over the second
  // before the first fault, and staying there for recovery_hold_s.
  double recovery_band_m = 0.05;
  double recovery_hold_s = 1.0;
  void visit(ConfigVisitor& v);  // the fields with their ranges (the scene is not a field)
  // Throws InputError naming the first field out of its declared range, or against the
  // simulation step: control_period_s a whole number of steps of step_s, duration_s at least
  // one control period and at most kMaxWorldSteps steps.
  void validate(double step_s) const;
};

enum class FlightOutcome {
  kCompleted,    // flew its duration (a fixed point or a lap) without failing
  kLanded,       // touched down on the pad within the speed bound
  kNoTouchdown,  // a landing that never touched down in its duration
  kHardLanding,  // touched down on the pad too fast
  kGroundStrike, // a skid reached the deck plane off the pad, or outside a landing
  kCollision,    // the body touched a scene object
  kDiverged,     // error beyond the bound, a non-finite state, or most steps fell back
};
const char* flightOutcomeName(FlightOutcome outcome);  // "completed", "landed", "no-touchdown", ...
inline bool flightSucceeded(FlightOutcome o) { return o == FlightOutcome::kCompleted || o == FlightOutcome::kLanded; }

struct FlightOutcomeInfo {
  FlightOutcome outcome = FlightOutcome::kCompleted;
  double time_s = 0.0;   // when it was decided (the flight's end for completed)
  std::string object;    // collision: the object's name; ground strike: "deck"
  std::string reason;    // one line
};

struct Touchdown {
  bool reached = false;
  double time_s = 0.0;
  double position_error_m = 0.0;    // horizontal distance from the pad centre then
  double relative_speed_mps = 0.0;  // |v| then
  bool on_pad = false;
};

// Faults and the recovery from them (NaN where it does not apply).
struct FaultRecovery {
  bool any = false;
  double first_start_s = 0.0, last_end_s = 0.0;
  int fault_steps = 0;                  // control steps with a fault active
  double nominal_true_error_m = 0.0;    // mean e_true over the second before the first fault (NaN: none)
  double recovery_s = 0.0;              // from the last fault's end until back in the band (NaN: never)
  double worst_true_error_m = 0.0;      // max e_true from the first fault on
  double max_command_deviation = 0.0;   // max |u - u_bound| beyond the controller's bounds (0: within)
  bool commands_finite = true;
};

// The relative-state estimator in the loop (absent with it off).
struct EstimatorMetrics {
  bool enabled = false;
  int estimator_steps = 0;             // steps whose x0 came from the estimator (the rest: the newest measurement)
  int outliers_arrived = 0;            // injected outliers delivered to it (the simulator's truth)
  estimation::EstimatorCounts counts;  // at the flight's end
  Eigen::Vector3d specific_force_bias_N_mps2 = Eigen::Vector3d::Zero();  // its bias state at the end (zero when not valid)
  double forward_delay_s = 0.0;        // how far it predicted: the known command delay
};

// Median, p99 and max of a per-step figure.
struct Spread {
  double median = 0.0, p99 = 0.0, max = 0.0;
};

// The onboard computer's cost of each control period (docs/flight-log.md): the estimator's
// input handling (addImu, addMeasurement for what arrived), the controller's step (the
// estimator's prediction, the reference window and the MPC), and their sum; CPU wall time.
struct OnboardCost {
  Spread input_us, step_us, period_us;
};

// The figures of a flight, one definition each, the same for every controller preset:
//  e        the paper's: |p_meas - p_ref(t)|, p_meas the newest relative measurement the
//           localisation delivered (before any onboard filtering), p_ref the reference now;
//  e_true   |p_true - p_ref(t)|, the simulator's truth;
//  e_x0     the controller's own belief: |x0 - p_ref,0| of the state the MPC ran on against its
//           window's first node (the estimator's prediction, or the newest measurement).
struct FlightMetrics {
  int steps = 0;
  int estimate_steps = 0;           // steps after the first measurement arrived with a finite one (e and e_x0 are averaged over these)
  double mean_error_m = 0.0;        // e, mean over estimate_steps
  double max_error_m = 0.0;
  double mean_true_error_m = 0.0;   // e_true, mean over the steps
  double max_true_error_m = 0.0;
  double mean_x0_error_m = 0.0;     // e_x0, mean over estimate_steps
  double max_x0_error_m = 0.0;
  double solver_time_median_us = 0.0, solver_time_p99_us = 0.0, solver_time_max_us = 0.0;  // the MPC's solve alone
  Spread solver_preparation_us, solver_feedback_us;  // its two phases (mpc::SolveInfo); feedback: from x0 to the command
  OnboardCost cost;
  std::array<int, mpc::kSolveStatusCount> status_counts{};
  int fallbacks = 0;
  bool ends_on_pad = false;
  Touchdown touchdown;
  FlightOutcomeInfo outcome;
  Eigen::Vector3d start_N_m = Eigen::Vector3d::Zero();  // where the quadrotor actually started
  double mean_command_delay_s = 0.0;
  FaultRecovery faults;
  EstimatorMetrics estimator;
};

struct FlightResult {
  FlightMetrics metrics;
  std::vector<FlightLogRow> log;
};

// Flies `window`. The quadrotor starts on the window's first point (its position, velocity
// and attitude) when simulator_config.start_from_reference (an initial_* given then is refused:
// it would be ignored), else at the config's initial_*; plus start_offset_N_m either way. At each control step the onboard controller
// (onboard/onboard_controller.hpp) gets every relative measurement and target-IMU sample that
// arrived since the last, with their stamps, and the newest measurement and filtered IMU (the
// paper's inputs); its command applies after the configured delay, which with
// estimator.known_delays is the mean the estimator predicts over. The flight ends at its
// duration, at touchdown (stop_at_touchdown), or when it fails (metrics.outcome). The
// controller models the vehicle it flies (simulator_config.vehicle) unless its model section
// names another. `controller_config` names the preset: onboard::controllerPreset("default")
// (equal to OnboardConfig{}, the CLI's default) or ("baseline", equal to OnboardConfig::paperLoop()).
// Throws InputError for invalid configs or options.
FlightResult fly(SimulatorConfig simulator_config, const onboard::OnboardConfig& controller_config,
                 const mpc::ReferenceWindow& window, const FlightOptions& options);
// The paper's loop: fly() with OnboardConfig::paperLoop(), the baseline preset.
FlightResult flyPaperLoop(SimulatorConfig simulator_config, const mpc::ReferenceWindow& window, const FlightOptions& options);
// The delay after which a command computed now applies, on average: transport plus the mean
// computation time (when drawn). What the vehicle knows of its own delays.
double meanCommandDelay_s(const DelayConfig& delay);

}  // namespace coni::sim
