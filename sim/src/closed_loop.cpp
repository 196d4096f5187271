#include "coni/sim/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/rotation.hpp"
#include "coni/geometry/clearance.hpp"
#include "coni/onboard/onboard_controller.hpp"

namespace coni::sim {

const char* flightOutcomeName(FlightOutcome outcome) {
  switch (outcome) {
    case FlightOutcome::kCompleted: return "completed";
    case FlightOutcome::kLanded: return "landed";
    case FlightOutcome::kNoTouchdown: return "no-touchdown";
    case FlightOutcome::kHardLanding: return "hard-landing";
    case FlightOutcome::kGroundStrike: return "ground-strike";
    case FlightOutcome::kCollision: return "collision";
    case FlightOutcome::kDiverged: return "diverged";
  }
  return "unknown";
}

namespace {

// The height in N of the body's lowest skid (the deck plane is z = 0).
double lowestSkid_m(const ContactConfig& contact, const Eigen::Vector3d& p_N_m, const Eigen::Quaterniond& q_NB) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < contact.skidCount(); ++k) lowest = std::min(lowest, (p_N_m + q_NB * contact.skid_B_m(k)).z());
  return lowest;
}

// Separating-axis test of two oriented boxes (centres, rotations, half extents): true when
// they overlap or touch. 15 axes: each box's 3 and the 9 cross products.
bool boxesOverlap(const Eigen::Vector3d& ca, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ha, const Eigen::Vector3d& cb,
                  const Eigen::Matrix3d& Rb, const Eigen::Vector3d& hb) {
  const Eigen::Matrix3d R = Ra.transpose() * Rb;  // b's axes in a's frame
  const Eigen::Vector3d t = Ra.transpose() * (cb - ca);
  const Eigen::Matrix3d A = R.cwiseAbs().array() + 1e-12;
  for (int i = 0; i < 3; ++i)
    if (std::abs(t(i)) > ha(i) + A.row(i).dot(hb)) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > ha.dot(A.col(j)) + hb(j)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha(i1) * A(i2, j) + ha(i2) * A(i1, j);
      const double rb = hb(j1) * A(i, j2) + hb(j2) * A(i, j1);
      if (std::abs(t(i2) * R(i1, j) - t(i1) * R(i2, j)) > ra + rb) return false;
    }
  return true;
}

// The scene's objects as the collision check needs them, prepared once.
struct SceneObjects {
  struct Box {
    std::string name;
    Eigen::Vector3d centre, half;
    Eigen::Matrix3d R;
    double radius;
    bool landing;
  };
  std::vector<Box> boxes;
  std::vector<const geometry::RingConfig*> rings;
  Eigen::Vector3d body_half;
  double body_radius = 0.0;
  const geometry::Scene* scene = nullptr;
  const Box* landing = nullptr;

  explicit SceneObjects(const geometry::Scene* s) : scene(s) {
    if (!s) return;
    body_half = 0.5 * s->body.size_m;
    body_radius = body_half.norm();
    for (const auto& b : s->boxes)
      boxes.push_back({b.name, b.centre_N_m, 0.5 * b.size_m, quaternionFromRotationVector(b.rotation_N_rad).toRotationMatrix(),
                       0.5 * b.size_m.norm(), b.landing_target});
    for (const auto& box : boxes)
      if (box.landing) landing = &box;
    for (const auto& r : s->rings) rings.push_back(&r);
  }
  // The first object the body touches at this pose, other than the landing target; and
  // whether it touches the landing target.
  const std::string* touched(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, bool& on_landing) const {
    on_landing = false;
    if (!scene) return nullptr;
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const std::string* hit = nullptr;
    for (const Box& b : boxes) {
      if ((p - b.centre).norm() > body_radius + b.radius) continue;
      if (!boxesOverlap(p, R, body_half, b.centre, b.R, b.half)) continue;
      if (b.landing) on_landing = true;
      else if (!hit) hit = &b.name;
    }
    for (const geometry::RingConfig* r : rings) {
      // Distance of the body's centre from the rim's centre circle: far from it, no contact.
      const Eigen::Vector3d d = p - r->centre_N_m;
      const double axial = d.dot(r->normal_N), radial = (d - axial * r->normal_N).norm();
      const double rim = 0.5 * (r->inner_diameter_m + r->tube_thickness_m);
      if (std::hypot(axial, radial - rim) > body_radius + 0.5 * r->tube_thickness_m) continue;
      if (!hit && geometry::ringClearance(scene->body, geometry::Pose{0.0, p, q}, *r) <= 0.0) hit = &r->name;
    }
    return hit;
  }
};

// max |u - clamp(u, lower, upper)|: how far a command lies outside the controller's bounds.
double boundExcess(const mpc::Command& c, const mpc::ControllerConfig& config) {
  const mpc::InputVector u = c.toVector(), lo = config.lowerBound(), hi = config.upperBound();
  double excess = 0.0;
  for (int i = 0; i < u.size(); ++i) excess = std::max({excess, lo(i) - u(i), u(i) - hi(i)});
  return excess;
}

}  // namespace

double meanCommandDelay_s(const DelayConfig& delay) {
  double mean = delay.transport_s;
  if (delay.computation_enabled) mean += std::clamp(delay.computation_mean_s, delay.computation_min_s, delay.computation_max_s);
  return mean;
}

FlightResult flyPaperLoop(SimulatorConfig simulator_config, const mpc::ControllerConfig& mpc_config,
                          const mpc::ReferenceWindow& window, const FlightOptions& options) {
  return fly(std::move(simulator_config), onboard::OnboardConfig::paperLoop(mpc_config), window, options);
}

namespace {

Spread spreadOf(std::vector<double>& values) {
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  return {values[values.size() / 2], values[std::min(values.size() - 1, static_cast<std::size_t>(0.99 * values.size()))],
          values.back()};
}

double microsecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

FlightResult fly(SimulatorConfig simulator_config, const onboard::OnboardConfig& onboard_config,
                 const mpc::ReferenceWindow& window, const FlightOptions& options) {
  simulator_config.validate();
  onboard_config.validate();
  const vehicles::VehicleDescription modelled = onboard::modelledVehicle(onboard_config, simulator_config.vehicle);
  const mpc::ControllerConfig controller_config = onboard::mpcOnVehicle(onboard_config, modelled);
  const double h = simulator_config.step_s;
  requireField(options.control_period_s >= h && options.control_period_s <= 0.1, "control_period_s", "in [step_s, 0.1]",
               options.control_period_s);
  const double period_steps = options.control_period_s / h;
  requireField(std::abs(period_steps - std::round(period_steps)) < 1e-9, "control_period_s", "a whole number of simulation steps",
               options.control_period_s);
  requireField(options.duration_s >= options.control_period_s && options.duration_s <= 3600.0, "duration_s",
               "in [one control period, 3600]", options.duration_s);
  requireField(options.duration_s / h <= kMaxWorldSteps, "duration_s",
               "at most " + formatNumber(kMaxWorldSteps) + " simulation steps (duration / step_s)", options.duration_s / h);
  requireField(options.pad_radius_m > 0.0 && options.pad_radius_m <= 10.0, "pad_radius_m", "in (0, 10]", options.pad_radius_m);
  requireField(options.touchdown_max_speed_mps > 0.0 && options.touchdown_max_speed_mps <= 10.0, "touchdown_max_speed_mps",
               "in (0, 10]", options.touchdown_max_speed_mps);
  requireField(options.divergence_error_m > 0.0 && options.divergence_error_m <= 100.0, "divergence_error_m", "in (0, 100]",
               options.divergence_error_m);
  requireField(options.fallback_failure_fraction > 0.0 && options.fallback_failure_fraction <= 1.0, "fallback_failure_fraction",
               "in (0, 1]", options.fallback_failure_fraction);

  FlightResult result;
  FlightMetrics& m = result.metrics;
  if (simulator_config.start_from_reference) {
    // A start the user gave would be replaced without a word: refused instead.
    const SimulatorConfig defaults;
    const auto given = [&](const Eigen::Vector3d& value, const Eigen::Vector3d& fallback, const char* field) {
      if (value == fallback) return;
      std::string message = field;  // appended, not '+': GCC 12 warns falsely (-Wrestrict) on the latter
      message += ": given, but start_from_reference is true (the flight starts on the reference's first state): set "
                 "start_from_reference=false to start there, or start_offset_N_m for a start away from the reference";
      throw InputError(message);
    };
    given(simulator_config.initial_position_N_m, defaults.initial_position_N_m, "initial_position_N_m");
    given(simulator_config.initial_velocity_N_mps, defaults.initial_velocity_N_mps, "initial_velocity_N_mps");
    given(simulator_config.initial_rotation_N_rad, defaults.initial_rotation_N_rad, "initial_rotation_N_rad");
    // A lap is flown from speed, not from rest: the reference's first state.
    const mpc::StageReference start = window.at(0.0, false);
    simulator_config.initial_position_N_m = start.p_N_m;
    simulator_config.initial_velocity_N_mps = start.v_N_mps;
    simulator_config.initial_rotation_N_rad = rotationVectorFromQuaternion(start.q_NB);
  }
  simulator_config.initial_position_N_m += simulator_config.start_offset_N_m;
  m.start_N_m = simulator_config.initial_position_N_m;
  // A start with a skid below the deck plane is inside the vehicle: refused, not flown into a
  // ground strike at t = 0.
  if (const double z = lowestSkid_m(simulator_config.contact, m.start_N_m,
                                    quaternionFromRotationVector(simulator_config.initial_rotation_N_rad));
      z < -1e-9) {
    std::string message = "start_N_m: [" + formatNumber(m.start_N_m.x()) + ", " + formatNumber(m.start_N_m.y()) + ", ";
    message += formatNumber(m.start_N_m.z()) + "] puts a skid " + formatNumber(-z) +
               " m below the deck plane (z = 0 in N): start at or above it";
    throw InputError(message);
  }
  Simulator simulator(simulator_config, options.duration_s);
  onboard::OnboardController controller(onboard_config, modelled, meanCommandDelay_s(simulator_config.delay));
  simulator.keepImuSamples(controller.usesImuSamples());
  EstimatorMetrics& em = m.estimator;
  em.enabled = onboard_config.estimator.enabled;
  em.forward_delay_s = em.enabled ? controller.forwardDelay_s() : 0.0;
  const SceneObjects scene(options.scene);
  const ContactConfig& contact = simulator_config.contact;
  const FaultSchedule& faults = simulator.faults();
  FaultRecovery& fr = m.faults;
  fr.any = faults.any();
  fr.first_start_s = faults.firstStart_s();
  fr.last_end_s = faults.lastEnd_s();

  std::vector<double> times_us, preparation_us, feedback_us, input_us, step_us, period_us, true_errors, step_times;
  const long steps = std::lround(options.duration_s / options.control_period_s);
  for (std::vector<double>* v : {&times_us, &preparation_us, &feedback_us, &input_us, &step_us, &period_us}) v->reserve(steps);
  if (fr.any) true_errors.reserve(steps), step_times.reserve(steps);
  if (options.keep_log) result.log.reserve(steps);
  m.ends_on_pad = options.stop_at_touchdown;
  FlightOutcomeInfo& outcome = m.outcome;
  bool decided = false;
  auto decide = [&](FlightOutcome o, double t, std::string object, std::string reason) {
    outcome = {o, t, std::move(object), std::move(reason)};
    decided = true;
  };
  double initial_true_error = -1.0;
  char text[200];
  for (long i = 0; i < steps; ++i) {
    const double t = simulator.time_s();
    const mpc::RelativeState truth = simulator.trueRelativeState();
    const auto input_start = std::chrono::steady_clock::now();
    for (const RelativeMeasurement& arrived : simulator.pollMeasurements()) {
      controller.addMeasurement(arrived.stamp_s, arrived.arrival_s, arrived.state);
      em.outliers_arrived += em.enabled && arrived.outlier;
    }
    if (controller.usesImuSamples())
      for (const ImuSample& sample : simulator.pollImuSamples()) {
        mpc::FrameMotion raw;
        raw.specific_force_N_mps2 = sample.specific_force_mps2;
        raw.rate_N_radps = sample.rate_radps;
        raw.angular_accel_N_radps2.setZero();
        controller.addImu(sample.stamp_s, sample.arrival_s, raw);
      }
    const double input_time_us = microsecondsSince(input_start);
    const RelativeMeasurement& measurement = simulator.newestMeasurement();
    const mpc::FrameMotion filtered_imu = simulator.imu().filtered();

    onboard::OnboardStepInfo step;
    const auto step_start = std::chrono::steady_clock::now();
    const mpc::Command command = controller.step(t, measurement.state, filtered_imu, window, step);
    const double step_time_us = microsecondsSince(step_start);
    const mpc::SolveInfo& info = step.solve;
    const mpc::RelativeState& estimate = step.x0;
    const std::vector<mpc::StageReference>& references = controller.references();
    em.estimator_steps += step.from_estimator;
    if (step.from_estimator) em.specific_force_bias_N_mps2 = step.specific_force_bias_N_mps2;
    // e (the paper's: the newest measurement) and e_true against the reference now; e_x0 on
    // what the MPC ran on, against its window (FlightMetrics).
    const mpc::StageReference reference_now =
        step.state_time_s == t ? references[0] : window.at(t, controller_config.feedforward);
    const double true_error = (truth.p_N_m - reference_now.p_N_m).norm();
    if (initial_true_error < 0.0) initial_true_error = true_error;
    const double error = (measurement.state.p_N_m - reference_now.p_N_m).norm();
    const double x0_error = (estimate.p_N_m - references[0].p_N_m).norm();
    ++m.steps;
    // e only on a measurement: before the first one arrives the MPC flies on a stand-in.
    if (std::isfinite(error) && simulator.measurementArrived()) {
      ++m.estimate_steps;
      m.mean_error_m += error;
      m.max_error_m = std::max(m.max_error_m, error);
      // The belief on the same steps, so that the two means compare (a NaN x0 counts as its max).
      const double belief = std::isfinite(x0_error) ? x0_error : std::numeric_limits<double>::infinity();
      m.mean_x0_error_m += belief;
      m.max_x0_error_m = std::max(m.max_x0_error_m, belief);
    }
    m.mean_true_error_m += true_error;
    m.max_true_error_m = std::max(m.max_true_error_m, true_error);
    times_us.push_back(info.time_us);
    preparation_us.push_back(info.preparation_time_us);
    feedback_us.push_back(info.feedback_time_us);
    input_us.push_back(input_time_us);
    step_us.push_back(step_time_us);
    period_us.push_back(input_time_us + step_time_us);
    ++m.status_counts[static_cast<int>(info.status)];
    m.fallbacks += info.fallback;
    const unsigned active = simulator.activeFaults();
    if (fr.any) {
      true_errors.push_back(true_error);
      step_times.push_back(t);
      fr.fault_steps += active != 0;
      fr.commands_finite = fr.commands_finite && command.toVector().allFinite();
      fr.max_command_deviation = std::max(fr.max_command_deviation, boundExcess(command, controller_config));
    }
    simulator.submit(command);
    m.mean_command_delay_s += simulator.lastCommandDelay_s();
    if (options.keep_log)
      result.log.push_back({t, simulator.target(), simulator.quadrotor(), truth, estimate, measurement.state.p_N_m, step.frame,
                            reference_now, command, info, error, true_error, x0_error, input_time_us, step_time_us,
                            step.from_estimator ? step.state_time_s : measurement.stamp_s, active,
                            simulator.quadrotor().contact_force_N, simulator.wind_W_mps(), simulator.lastCommandDelay_s()});
    // The flight's end, judged on the truth at this step (the step is counted and logged).
    if (!truth.toVector().allFinite() || truth.p_N_m.norm() > 1000.0) {
      decide(FlightOutcome::kDiverged, t, "", "the relative state left the simulation's range (|p| > 1000 m or not finite)");
      break;
    }
    if (true_error > initial_true_error + options.divergence_error_m) {
      std::snprintf(text, sizeof text, "true error %.3f m beyond the start's %.3f m + %.3g m", true_error, initial_true_error,
                    options.divergence_error_m);
      decide(FlightOutcome::kDiverged, t, "", text);
      break;
    }
    bool on_landing = false;
    const std::string* hit = scene.touched(truth.p_N_m, truth.q_NB, on_landing);
    if (hit) {
      std::snprintf(text, sizeof text, "the body touched '%s' at t = %.2f s", hit->c_str(), t);
      decide(FlightOutcome::kCollision, t, *hit, text);
      break;
    }
    if (on_landing || lowestSkid_m(contact, truth.p_N_m, truth.q_NB) <= 0.0) {
      // Touchdown is contact: a skid on the deck plane, or the body on the landing target.
      Eigen::Vector2d offset = truth.p_N_m.head<2>();
      bool on_pad = offset.norm() <= options.pad_radius_m;
      if (scene.landing) {
        const Eigen::Vector3d local = scene.landing->R.transpose() * (truth.p_N_m - scene.landing->centre);
        on_pad = std::abs(local.x()) <= scene.landing->half.x() && std::abs(local.y()) <= scene.landing->half.y();
        offset = (truth.p_N_m - scene.landing->centre).head<2>();
      }
      m.touchdown = {true, t, offset.norm(), truth.v_N_mps.norm(), on_pad};
      if (!options.stop_at_touchdown || !on_pad) {
        std::snprintf(text, sizeof text, "touched the deck %.3f m from the pad centre at %.2f m/s%s", offset.norm(),
                      truth.v_N_mps.norm(), options.stop_at_touchdown ? ", off the pad" : " during a flight that does not land");
        decide(FlightOutcome::kGroundStrike, t, "deck", text);
      } else if (truth.v_N_mps.norm() > options.touchdown_max_speed_mps) {
        std::snprintf(text, sizeof text, "touched down at %.2f m/s, beyond %.2f m/s", truth.v_N_mps.norm(),
                      options.touchdown_max_speed_mps);
        decide(FlightOutcome::kHardLanding, t, scene.landing ? scene.landing->name : "pad", text);
      } else {
        std::snprintf(text, sizeof text, "touched down %.3f m from the pad centre at %.2f m/s", offset.norm(), truth.v_N_mps.norm());
        decide(FlightOutcome::kLanded, t, scene.landing ? scene.landing->name : "pad", text);
      }
      break;
    }

    simulator.advance(options.control_period_s);
  }
  const double end_t = simulator.time_s();
  if (const estimation::EstimatorCounts* counts = controller.estimatorCounts()) em.counts = *counts;
  if (options.stop_at_touchdown && !m.touchdown.reached) {  // where it was when the flight ended
    const mpc::RelativeState truth = simulator.trueRelativeState();
    m.touchdown = {false, decided ? outcome.time_s : end_t, truth.p_N_m.head<2>().norm(), truth.v_N_mps.norm(), false};
  }
  if (!decided) {
    if (options.stop_at_touchdown) {
      decide(FlightOutcome::kNoTouchdown, end_t, "", "no touchdown in the flight's duration");
    } else {
      decide(FlightOutcome::kCompleted, end_t, "", "flew its duration");
    }
  }
  if (m.steps > 0 && m.fallbacks > options.fallback_failure_fraction * m.steps && !(outcome.outcome == FlightOutcome::kDiverged)) {
    std::snprintf(text, sizeof text, "%d of %d steps fell back (more than %.0f %%)", m.fallbacks, m.steps,
                  100.0 * options.fallback_failure_fraction);
    decide(FlightOutcome::kDiverged, end_t, "", text);
  }
  if (m.steps > 0) {
    if (m.estimate_steps > 0) {
      m.mean_error_m /= m.estimate_steps;
      m.mean_x0_error_m /= m.estimate_steps;
    } else {
      m.mean_error_m = m.max_error_m = m.mean_x0_error_m = m.max_x0_error_m = std::numeric_limits<double>::quiet_NaN();
    }
    m.mean_true_error_m /= m.steps;
    m.mean_command_delay_s /= m.steps;
    const Spread solver = spreadOf(times_us);
    m.solver_time_median_us = solver.median;
    m.solver_time_p99_us = solver.p99;
    m.solver_time_max_us = solver.max;
    m.solver_preparation_us = spreadOf(preparation_us);
    m.solver_feedback_us = spreadOf(feedback_us);
    m.cost = {spreadOf(input_us), spreadOf(step_us), spreadOf(period_us)};
  }
  if (fr.any) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    int count = 0;
    fr.worst_true_error_m = 0.0;
    for (std::size_t k = 0; k < true_errors.size(); ++k) {
      if (step_times[k] >= fr.first_start_s - 1.0 && step_times[k] < fr.first_start_s) sum += true_errors[k], ++count;
      if (step_times[k] >= fr.first_start_s) fr.worst_true_error_m = std::max(fr.worst_true_error_m, true_errors[k]);
    }
    fr.nominal_true_error_m = count > 0 && fr.first_start_s >= 1.0 ? sum / count : nan;
    fr.recovery_s = nan;
    if (std::isfinite(fr.nominal_true_error_m) && flightSucceeded(outcome.outcome)) {
      // The first time after the last fault from which e_true stays in the band for the hold time.
      const double band = fr.nominal_true_error_m + options.recovery_band_m;
      double candidate = nan;
      for (std::size_t k = 0; k < true_errors.size(); ++k) {
        if (step_times[k] < fr.last_end_s) continue;
        if (true_errors[k] > band) candidate = nan;
        else if (std::isnan(candidate)) candidate = step_times[k];
        if (!std::isnan(candidate) && step_times[k] - candidate >= options.recovery_hold_s) break;
      }
      if (!std::isnan(candidate) && end_t - candidate >= options.recovery_hold_s) fr.recovery_s = std::max(0.0, candidate - fr.last_end_s);
    }
  }
  return result;
}

std::string formatFlightLog(const std::vector<FlightLogRow>& log, const std::string& run_json) {
  std::string out = std::string("# format: ") + kFlightLogFormat + "\n";
  if (!run_json.empty()) {
    if (run_json.find('\n') != std::string::npos) throw std::logic_error("formatFlightLog: the run JSON must be one line");
    out += "# run: " + run_json + "\n";
  }
  out +=
      "t,target_w_px,target_w_py,target_w_pz,target_w_qw,target_w_qx,target_w_qy,target_w_qz,"
      "target_w_vx,target_w_vy,target_w_vz,"
      "quad_w_px,quad_w_py,quad_w_pz,quad_w_qw,quad_w_qx,quad_w_qy,quad_w_qz,quad_w_vx,quad_w_vy,quad_w_vz,"
      "quad_b_wx,quad_b_wy,quad_b_wz,quad_thrust_mps2,"
      "rel_true_px,rel_true_py,rel_true_pz,rel_true_vx,rel_true_vy,rel_true_vz,"
      "rel_true_qw,rel_true_qx,rel_true_qy,rel_true_qz,"
      "rel_est_px,rel_est_py,rel_est_pz,rel_est_vx,rel_est_vy,rel_est_vz,"
      "rel_est_qw,rel_est_qx,rel_est_qy,rel_est_qz,"
      "imu_n_fx,imu_n_fy,imu_n_fz,imu_n_wx,imu_n_wy,imu_n_wz,imu_n_betax,imu_n_betay,imu_n_betaz,"
      "ref_px,ref_py,ref_pz,ref_vx,ref_vy,ref_vz,ref_qw,ref_qx,ref_qy,ref_qz,"
      "cmd_thrust_mps2,cmd_wx,cmd_wy,cmd_wz,solver_status,solver_fallback,solver_time_us,sqp_iterations,"
      "qp_iterations,solver_gap,e,e_true,"
      "est_stamp,faults,contact_force_n,wind_w_vx,wind_w_vy,wind_w_vz,cmd_delay_s,"
      "meas_px,meas_py,meas_pz,e_x0,input_time_us,step_time_us\n";
  auto put = [&out](double value) {
    out += formatNumber(value);
    out += ',';
  };
  auto put3 = [&](const Eigen::Vector3d& v) { put(v.x()), put(v.y()), put(v.z()); };
  auto put4 = [&](const Eigen::Quaterniond& q) { put(q.w()), put(q.x()), put(q.y()), put(q.z()); };
  for (const FlightLogRow& r : log) {
    put(r.t_s);
    put3(r.target.position_W_m), put4(r.target.q_WN), put3(r.target.velocity_W_mps);
    put3(r.quadrotor.position_W_m), put4(r.quadrotor.q_WB), put3(r.quadrotor.velocity_W_mps);
    put3(r.quadrotor.rate_B_radps), put(r.quadrotor.thrust_mps2);
    put3(r.truth.p_N_m), put3(r.truth.v_N_mps), put4(r.truth.q_NB);
    put3(r.estimate.p_N_m), put3(r.estimate.v_N_mps), put4(r.estimate.q_NB);
    put3(r.imu.specific_force_N_mps2), put3(r.imu.rate_N_radps), put3(r.imu.angular_accel_N_radps2);
    put3(r.reference.p_N_m), put3(r.reference.v_N_mps), put4(r.reference.q_NB);
    put(r.command.thrust_mps2), put3(r.command.rate_B_radps);
    out += mpc::solveStatusName(r.info.status);
    out += ',';
    put(r.info.fallback ? 1.0 : 0.0), put(r.info.time_us), put(r.info.sqp_iterations), put(r.info.qp_iterations);
    put(r.info.gap_norm);
    put(r.error_m);
    put(r.true_error_m);
    put(r.estimate_stamp_s), put(static_cast<double>(r.faults)), put(r.contact_force_N), put3(r.wind_W_mps);
    put(r.command_delay_s);
    put3(r.measured_p_N_m), put(r.x0_error_m), put(r.input_time_us);
    out += formatNumber(r.step_time_us);
    out += '\n';
  }
  return out;
}

void writeFlightLog(const std::string& path, const std::vector<FlightLogRow>& log, const std::string& run_json) {
  writeFileAtomically(path, formatFlightLog(log, run_json));
}

bool looksLikeFlightLog(const std::string& path) {
  std::ifstream in(path);
  const std::string wanted = std::string("# format: ") + kFlightLogFormat + "\n";
  const std::string wanted_v1 = std::string("# format: ") + kFlightLogFormatV1 + "\n";  // the same length
  std::string first(wanted.size(), '\0');  // a bounded look: the file may have no line end at all
  in.read(first.data(), static_cast<std::streamsize>(first.size()));
  return in.gcount() == static_cast<std::streamsize>(wanted.size()) && (first == wanted || first == wanted_v1);
}

// Streams the lines once (a pipe works) and refuses as it goes: the row limit, non-finite
// values, time that does not increase; a huge log is refused early, in bounded memory.
std::vector<LoggedPose> readFlightLogPoses(InputLines& in, const std::string& path) {
  std::string_view view;
  std::string line;
  int line_number = 0;
  auto where = [&] { return path + ":" + std::to_string(line_number) + ": "; };
  // '#' header lines first (the format line must be one of them), then the column row.
  bool have_format = false;
  while (true) {
    if (!in.next(view)) throw InputError(path + ": no column row: not a flight log");
    line = view;
    ++line_number;
    if (line.empty() || line[0] != '#') break;
    if (line.rfind("# format:", 0) == 0) {
      if (!isFlightLogFormatLine(line))
        throw InputError(where() + "format: expected '" + kFlightLogFormat + "', got '" + line.substr(9) + "'");
      have_format = true;
    }
  }
  if (!have_format)
    throw InputError(path + ":1: the first line must be '# format: " + std::string(kFlightLogFormat) + "': not a flight log");
  std::vector<std::string> names;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    names.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const char* wanted[] = {"t", "rel_true_px", "rel_true_py", "rel_true_pz", "rel_true_qw", "rel_true_qx", "rel_true_qy", "rel_true_qz"};
  std::size_t column[8];
  for (int i = 0; i < 8; ++i) {
    const auto it = std::find(names.begin(), names.end(), wanted[i]);
    if (it == names.end()) throw InputError(where() + "column '" + wanted[i] + "' is missing: not a flight log");
    column[i] = static_cast<std::size_t>(it - names.begin());
  }
  std::vector<LoggedPose> poses;
  std::vector<std::string> fields;
  std::vector<double> numbers;
  while (in.next(view)) {
    line = view;
    ++line_number;
    if (line.empty()) continue;
    if (in.cut()) throw InputError(where() + "the last line has no line end: the file was cut off mid-row");
    if (poses.size() >= kMaxFlightLogRows)
      throw InputError(where() + "more than " + std::to_string(kMaxFlightLogRows) + " rows (an hour at 100 Hz), the limit of a flight log");
    fields.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (fields.size() != names.size())
      throw InputError(where() + "expected " + std::to_string(names.size()) + " values, got " + std::to_string(fields.size()));
    // Every value is checked, not only those read: a NaN means the log is not sound, except
    // in what the controller was given (an estimate under a NaN fault) and the error on it.
    numbers.assign(fields.size(), 0.0);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (names[i] == "solver_status") continue;
      const std::string& text = fields[i];
      char* end = nullptr;
      numbers[i] = std::strtod(text.c_str(), &end);
      const bool may_be_nan = names[i].rfind("rel_est_", 0) == 0 || names[i].rfind("meas_", 0) == 0 || names[i] == "e" || names[i] == "e_x0";
      if (text.empty() || *end != '\0' || !(std::isfinite(numbers[i]) || (may_be_nan && std::isnan(numbers[i]))))
        throw InputError(where() + names[i] + ": expected a finite number, got '" + text + "'");
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = numbers[column[i]];
    if (!poses.empty() && !(v[0] > poses.back().t_s))
      throw InputError(where() + "t: " + formatNumber(v[0]) + " does not increase");
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > 1e-6)
      throw InputError(where() + "rel_true_q: norm " + formatNumber(q.norm()) + ", expected 1");
    poses.push_back({v[0], {v[1], v[2], v[3]}, q});
  }
  if (poses.empty()) throw InputError(path + ": no rows");
  return poses;
}

std::vector<LoggedPose> readFlightLogPoses(const std::string& path) {
  InputLines in(path, kMaxCsvBytes);  // a directory or a device is refused before it is read
  return readFlightLogPoses(in, path);
}

}  // namespace coni::sim
