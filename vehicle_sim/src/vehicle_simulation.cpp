#include "coni/vehicle_sim/vehicle_simulation.hpp"

#include <algorithm>
#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/px4/wire_frames.hpp"

namespace coni::vehicle_sim {
namespace {

constexpr std::uint8_t kComponent = px4::kAutopilotComponent;  // every system here sends as component 1
constexpr const char* kTrackingText = "coni: tracking";
// On the deck: the lowest skid this close to the deck plane (the contact model's springs
// compress about a millimetre at rest).
constexpr double kOnDeck_m = 0.005;
// The hold's gains (holdCommand): position and velocity (critically damped at about 1.4 rad/s),
// a bound on its horizontal acceleration, the attitude loop and its rate bound.
constexpr double kHoldPosition_per_s2 = 2.0, kHoldVelocity_per_s = 2.8, kHoldMaxAccel_mps2 = 3.0;
constexpr double kHoldAttitude_per_s = 6.0, kHoldMaxRate_radps = 3.0;
// The autopilot's TIMESYNC requests whose replies are still matched.
constexpr std::size_t kOutstandingRequests = 16;
// A setpoint thrust above hover lifts a grounded vehicle off the deck again.
constexpr double kLiftOffFraction = 1.0;

long periodSteps(double rate_hz, double step_s) {
  return rate_hz > 0.0 ? std::max(1L, std::lround(1.0 / (rate_hz * step_s))) : 0L;
}

double lowestSkid_m(const sim::ContactConfig& contact, const mpc::RelativeState& relative) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < contact.skidCount(); ++k) lowest = std::min(lowest, (relative.p_N_m + relative.q_NB * contact.skid_B_m(k)).z());
  return lowest;
}

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

sim::SimulatorConfig heldAtStart(sim::SimulatorConfig config, const Eigen::Vector3d& start_N_m) {
  config.start_from_reference = false;
  config.initial_position_N_m = start_N_m;
  config.initial_velocity_N_mps.setZero();
  config.initial_rotation_N_rad.setZero();
  return config;
}

}  // namespace

void StreamRates::visit(ConfigVisitor& v) {
  v.field("autopilot_imu_hz", autopilot_imu_hz, "HIGHRES_IMU of the quadrotor (Hz)", Range::closed(1.0, 1000.0));
  v.field("attitude_hz", attitude_hz, "ATTITUDE_QUATERNION (Hz)", Range::closed(1.0, 1000.0));
  v.field("local_odometry_hz", local_odometry_hz, "the autopilot's ODOMETRY in local NED (Hz; 0: off)", Range::closed(0.0, 1000.0));
  v.field("timesync_hz", timesync_hz, "the autopilot's own TIMESYNC requests (Hz; 0: off)", Range::closed(0.0, 100.0));
}

void VehicleSimOptions::visit(ConfigVisitor& v) {
  v.field("start_N_m", start_N_m, "held here (relative to the target) until setpoints are obeyed (m)", Range::within(100.0));
  v.section("rates", rates, "the autopilot's streams");
  v.field("stop_odometry_at_s", stop_odometry_at_s, "test hook: the localisation's stream stops at this time (s; NaN: never)");
  v.field("stop_target_imu_at_s", stop_target_imu_at_s, "test hook: the target IMU's stream stops at this time (s; NaN: never)");
  v.field("target_boot_age_s", target_boot_age_s, "the target's time since boot at simulation time 0 (s)", Range::closed(0.0, 1e7));
  v.field("unix_at_start_s", unix_at_start_s, "the UNIX time at simulation time 0 (s)", Range::closed(0.0, 1e10));
  v.field("measurement_period_s", measurement_period_s, "the paper's estimate (localisation.rate_hz 0) drawn at this period (s)",
          Range::closed(1e-3, 1.0));
  v.field("flight_duration_s", flight_duration_s, "e_true measured over this from \"coni: tracking\" (s)", Range::openLow(0.0, 3600.0));
  v.field("landing", landing, "the flight ends at touchdown");
  v.field("pad_radius_m", pad_radius_m, "a touchdown within this of N's origin is on the pad (m)", Range::openLow(0.0, 10.0));
  v.field("touchdown_max_speed_mps", touchdown_max_speed_mps, "a touchdown faster than this is hard (m/s)",
          Range::openLow(0.0, 10.0));
  v.field("forward_heartbeats", forward_heartbeats, "forward other components' HEARTBEATs, as PX4 does");
  v.field("truth_period_s", truth_period_s, "a truth-log row this often (s)", Range::closed(1e-3, 1.0));
  v.field("keep_truth", keep_truth, "keep the truth log");
}

// The test hooks' stop times: NaN (never) or at least 0, which no declared range says.
void VehicleSimOptions::validate() const {
  requireField(std::isnan(stop_odometry_at_s) || stop_odometry_at_s >= 0.0, "stop_odometry_at_s", "at least 0 (NaN: never)",
               stop_odometry_at_s);
  requireField(std::isnan(stop_target_imu_at_s) || stop_target_imu_at_s >= 0.0, "stop_target_imu_at_s", "at least 0 (NaN: never)",
               stop_target_imu_at_s);
}

VehicleSimulation::VehicleSimulation(const sim::SimulatorConfig& simulator, const AutopilotConfig& autopilot,
                                     const VehicleSimOptions& options)
    : config_(heldAtStart(simulator, options.start_N_m)),
      options_(options),
      simulator_((validateConfig(options), config_)),
      autopilot_(autopilot),
      imu_period_steps_(periodSteps(options.rates.autopilot_imu_hz, config_.step_s)),
      attitude_period_steps_(periodSteps(options.rates.attitude_hz, config_.step_s)),
      odometry_period_steps_(periodSteps(options.rates.local_odometry_hz, config_.step_s)),
      timesync_period_steps_(periodSteps(options.rates.timesync_hz, config_.step_s)),
      measurement_period_steps_(config_.localisation.rate_hz > 0.0 ? 1 : periodSteps(1.0 / options.measurement_period_s, config_.step_s)),
      truth_period_steps_(periodSteps(1.0 / options.truth_period_s, config_.step_s)) {
  simulator_.keepImuSamples(true);
  held_relative_ = simulator_.trueRelativeState();
  previous_velocity_W_mps_ = simulator_.quadrotor().velocity_W_mps;
  local_origin_W_m_ = simulator_.quadrotor().position_W_m;
  // The streams' first messages at time 0, as a system that has just come up.
  autopilot_.tick(0.0);
  emitAutopilot();
}

void VehicleSimulation::emit(std::uint8_t system, const OutgoingMessage& message) {
  outgoing_.push_back({system, kComponent, message});
}

void VehicleSimulation::emitAutopilot() {
  for (AutopilotMessage& message : autopilot_.takeMessages()) {
    std::visit(
        [&](auto& m) {
          using M = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<M, mavlink::Heartbeat>) ++sent_.autopilot_heartbeat;
          if constexpr (std::is_same_v<M, mavlink::CommandAck>) ++sent_.acks;
          if constexpr (std::is_same_v<M, mavlink::Statustext>) ++sent_.statustexts;
          emit(Autopilot::kSystemId, m);
        },
        message);
  }
}

std::vector<Outgoing> VehicleSimulation::takeOutgoing() {
  std::vector<Outgoing> out;
  out.swap(outgoing_);
  return out;
}

double VehicleSimulation::meanTrueError_m() const {
  return true_error_steps_ > 0 ? true_error_sum_m_ / static_cast<double>(true_error_steps_)
                               : std::numeric_limits<double>::quiet_NaN();
}

void VehicleSimulation::receive(const mavlink::Frame& frame, double t_s) {
  ++received_.frames;
  const std::uint8_t system = frame.header.system_id, component = frame.header.component_id;
  // Our own three systems' frames (a link that loops back): ignored.
  if (component == kComponent && (system == Autopilot::kSystemId || system == kTargetSystem || system == kLocalisationSystem)) {
    ++received_.echoes;
    return;
  }
  mavlink::SetAttitudeTarget setpoint;
  mavlink::CommandLong command;
  mavlink::Heartbeat heartbeat;
  mavlink::Statustext text;
  mavlink::Timesync timesync;
  if (mavlink::decode(frame, setpoint)) {
    if (setpoint.target_system == Autopilot::kSystemId &&
        (setpoint.target_component == px4::kAutopilotComponent || setpoint.target_component == 0)) {
      ++received_.setpoints;
      // What a test asserts never happens: a rate or thrust that is not a number.
      if (!std::isfinite(setpoint.body_roll_rate_radps) || !std::isfinite(setpoint.body_pitch_rate_radps) ||
          !std::isfinite(setpoint.body_yaw_rate_radps) || !std::isfinite(setpoint.thrust_normalised))
        ++received_.setpoints_non_finite;
      setpoint_times_s_.push_back(t_s);
      autopilot_.setpoint(setpoint, t_s);
    } else {
      ++received_.setpoints_not_ours;
    }
  } else if (mavlink::decode(frame, command)) {
    ++received_.commands;
    autopilot_.command(command, system, component, t_s);
  } else if (mavlink::decode(frame, heartbeat)) {
    ++received_.heartbeats;
    if (heartbeat.type == px4::kTypeOnboardController || component == px4::kOnboardComputerComponent)
      autopilot_.missionComputerHeartbeat(t_s);
    if (options_.forward_heartbeats) {
      outgoing_.push_back({system, component, heartbeat});
      ++sent_.forwarded_heartbeats;
    }
  } else if (mavlink::decode(frame, text)) {
    ++received_.statustexts;
    texts_.push_back({t_s, system, component, text.severity, statustextText(text)});
    if (!tracking_start_s_ && texts_.back().text == kTrackingText) tracking_start_s_ = t_s;
    // The next phase coni announces (landing, minimum thrust, an abort) ends what the reference covers.
    else if (tracking_start_s_ && !tracking_end_s_ && texts_.back().text.rfind("coni: ", 0) == 0) tracking_end_s_ = t_s;
  } else if (mavlink::decode(frame, timesync)) {
    const auto now_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
    if (timesync.tc1_ns == 0) {
      ++received_.timesync_requests;
      if (timesync.target_system == 0 || timesync.target_system == Autopilot::kSystemId) {
        mavlink::Timesync answer;
        answer.tc1_ns = now_ns;
        answer.ts1_ns = timesync.ts1_ns;
        answer.target_system = system;
        answer.target_component = component;
        ++sent_.timesync_answers;
        emit(Autopilot::kSystemId, answer);
      }
    } else {
      ++received_.timesync_replies;
      // A reply to one of ours carries our request's ts1 (our boot time in ns) back.
      const double sent_s = static_cast<double>(timesync.ts1_ns) * 1e-9;
      if (sent_s <= t_s && t_s - sent_s < kOutstandingRequests / std::max(options_.rates.timesync_hz, 1.0))
        round_trips_s_.push_back(t_s - sent_s);
    }
  } else {
    ++received_.other;
  }
  emitAutopilot();
}

void VehicleSimulation::advanceTo(double t_s) {
  while (simulator_.time_s() + step_s() <= t_s + 1e-9) worldStep();
}

mpc::Command VehicleSimulation::commandNow() {
  const sim::QuadrotorState& quad = simulator_.quadrotor();
  const bool on_deck = lowestSkid_m(config_.contact, simulator_.trueRelativeState()) <= kOnDeck_m;
  const std::optional<mavlink::SetAttitudeTarget>& setpoint = autopilot_.newestSetpoint();
  const double hover_throttle = config_.vehicle.hover_throttle;
  Phase next = phase_;
  if (autopilot_.obeysSetpoints() && setpoint) {
    const mpc::Command asked = px4::commandFromSetpoint(*setpoint, hover_throttle);
    // A vehicle on the deck stays there until the setpoint lifts it.
    next = phase_ == Phase::kGrounded && asked.thrust_mps2 <= kLiftOffFraction * kGravity_mps2 ? Phase::kGrounded : Phase::kOffboard;
  } else if (!flew_) {
    next = Phase::kHeld;
  } else if (autopilot_.armed()) {
    next = phase_ == Phase::kGrounded ? Phase::kGrounded : Phase::kHold;
  } else {
    next = on_deck || phase_ == Phase::kGrounded ? Phase::kGrounded : Phase::kMotorsOff;
  }
  if (next == Phase::kHold && phase_ != Phase::kHold) {
    hold_W_m_ = quad.position_W_m;
    hold_yaw_rad_ = yawOf(quad.q_WB);
  }
  if (next == Phase::kGrounded && phase_ != Phase::kGrounded) {
    // Where it stands: on the deck, at rest relative to it.
    held_relative_ = simulator_.trueRelativeState();
    held_relative_.v_N_mps.setZero();
    held_relative_.p_N_m.z() -= std::min(0.0, lowestSkid_m(config_.contact, held_relative_));
  }
  if (next == Phase::kOffboard) flew_ = true;
  phase_ = next;
  switch (phase_) {
    case Phase::kOffboard: return px4::commandFromSetpoint(*setpoint, hover_throttle);
    case Phase::kHold: return holdCommand(quad, hold_W_m_, hold_yaw_rad_, config_.vehicle.maxThrust_mps2());
    case Phase::kMotorsOff: return mpc::Command{0.0, Eigen::Vector3d::Zero()};
    case Phase::kHeld:
    case Phase::kGrounded: {
      // Held: what the vehicle asks is hover (the rotors idle on the deck).
      mpc::Command idle;
      if (phase_ == Phase::kGrounded && setpoint && autopilot_.obeysSetpoints())
        idle = px4::commandFromSetpoint(*setpoint, hover_throttle);
      else if (phase_ == Phase::kGrounded && !autopilot_.armed())
        idle.thrust_mps2 = 0.0;
      return idle;
    }
  }
  return {};
}

mpc::Command VehicleSimulation::holdCommand(const sim::QuadrotorState& quad, const Eigen::Vector3d& hold_W_m, double hold_yaw_rad,
                                            double thrust_max_mps2) {
  Eigen::Vector3d accel = kHoldPosition_per_s2 * (hold_W_m - quad.position_W_m) - kHoldVelocity_per_s * quad.velocity_W_mps;
  const double horizontal = accel.head<2>().norm();
  if (horizontal > kHoldMaxAccel_mps2) accel.head<2>() *= kHoldMaxAccel_mps2 / horizontal;
  accel.z() = std::clamp(accel.z(), -kHoldMaxAccel_mps2, kHoldMaxAccel_mps2);
  const Eigen::Vector3d thrust_W = accel - gravity_W();
  const Eigen::Vector3d z_des = thrust_W.normalized();
  const Eigen::Vector3d heading(std::cos(hold_yaw_rad), std::sin(hold_yaw_rad), 0.0);
  const Eigen::Vector3d y_des = z_des.cross(heading).normalized();
  Eigen::Matrix3d R_des;
  R_des << y_des.cross(z_des), y_des, z_des;
  const Eigen::Quaterniond q_des(R_des);
  const Eigen::Vector3d error_B = rotationVectorFromQuaternion(quad.q_WB.conjugate() * q_des);
  mpc::Command command;
  command.rate_B_radps = (kHoldAttitude_per_s * error_B).cwiseMax(-kHoldMaxRate_radps).cwiseMin(kHoldMaxRate_radps);
  // The thrust along the body's z as it is: no push while it points away.
  command.thrust_mps2 = std::clamp(thrust_W.dot(quad.q_WB * Eigen::Vector3d::UnitZ()), 0.0, thrust_max_mps2);
  return command;
}

void VehicleSimulation::worldStep() {
  applied_ = commandNow();
  simulator_.advance(applied_, step_s());
  if (phase_ == Phase::kHeld) simulator_.placeQuadrotor(held_relative_);
  if (phase_ == Phase::kGrounded) simulator_.placeQuadrotor(held_relative_);
  ++step_index_;
  afterStep();
}

void VehicleSimulation::judge(const mpc::RelativeState& truth, double t) {
  if (!tracking_start_s_ || touchdown_.reached || phase_ == Phase::kHeld) return;
  const double lowest = lowestSkid_m(config_.contact, truth);
  if (lowest > 0.0) return;
  touchdown_.reached = true;
  touchdown_.t_s = t;
  touchdown_.track_t_s = t - *tracking_start_s_;
  touchdown_.position_error_m = truth.p_N_m.head<2>().norm();
  touchdown_.speed_mps = truth.v_N_mps.norm();
  touchdown_.on_pad = touchdown_.position_error_m <= options_.pad_radius_m;
  touchdown_.soft = touchdown_.speed_mps <= options_.touchdown_max_speed_mps;
}

void VehicleSimulation::afterStep() {
  const double t = simulator_.time_s();
  const sim::QuadrotorState& quad = simulator_.quadrotor();
  const mpc::RelativeState truth = simulator_.trueRelativeState();

  // The deck is solid: without a contact model, a vehicle reaching it stays where it touched.
  judge(truth, t);
  if (!config_.contact.enabled && phase_ != Phase::kHeld && phase_ != Phase::kGrounded && lowestSkid_m(config_.contact, truth) <= 0.0) {
    phase_ = Phase::kGrounded;
    held_relative_ = truth;
    held_relative_.v_N_mps.setZero();
    held_relative_.p_N_m.z() -= lowestSkid_m(config_.contact, truth);
    simulator_.placeQuadrotor(held_relative_);
  }

  const bool on_deck = phase_ == Phase::kGrounded || lowestSkid_m(config_.contact, simulator_.trueRelativeState()) <= kOnDeck_m;
  autopilot_.landDetector(on_deck, applied_.thrust_mps2 / kGravity_mps2, t);
  autopilot_.tick(t);
  emitAutopilot();

  const auto boot_usec = static_cast<std::uint64_t>(std::llround(t * 1e6));
  if (step_index_ % imu_period_steps_ == 0) {
    // The accelerometer's specific force: the world acceleration over the last period (the
    // mean an IMU's integrated velocity gives), less gravity, in B.
    const double period = static_cast<double>(imu_period_steps_) * step_s();
    const Eigen::Vector3d accel_W = (quad.velocity_W_mps - previous_velocity_W_mps_) / period;
    previous_velocity_W_mps_ = quad.velocity_W_mps;
    ++sent_.autopilot_imu;
    emit(Autopilot::kSystemId, px4::highresImuFromFlu(quad.q_WB.conjugate() * (accel_W - gravity_W()), quad.rate_B_radps, boot_usec));
  }
  if (step_index_ % attitude_period_steps_ == 0) {
    mavlink::AttitudeQuaternion attitude;
    attitude.time_boot_ms = static_cast<std::uint32_t>(boot_usec / 1000);
    const Eigen::Quaterniond q = px4::nedFrdFromWorldFlu(quad.q_WB);
    attitude.q1 = static_cast<float>(q.w());
    attitude.q2 = static_cast<float>(q.x());
    attitude.q3 = static_cast<float>(q.y());
    attitude.q4 = static_cast<float>(q.z());
    const Eigen::Vector3d w = px4::flipFluFrd(quad.rate_B_radps);
    attitude.rollspeed_radps = static_cast<float>(w.x());
    attitude.pitchspeed_radps = static_cast<float>(w.y());
    attitude.yawspeed_radps = static_cast<float>(w.z());
    ++sent_.attitude;
    emit(Autopilot::kSystemId, attitude);
  }
  if (odometry_period_steps_ > 0 && step_index_ % odometry_period_steps_ == 0) {
    // The autopilot's own estimate in its local NED frame (origin where it booted), velocity
    // in the body's FRD axes: not the relative state.
    mavlink::Odometry local;
    local.time_usec = boot_usec;
    local.frame_id = px4::kFrameLocalNed;
    local.child_frame_id = px4::kFrameBodyFrd;
    const Eigen::Vector3d p = px4::nedFromWorld(quad.position_W_m - local_origin_W_m_);
    const Eigen::Vector3d v = px4::flipFluFrd(Eigen::Vector3d(quad.q_WB.conjugate() * quad.velocity_W_mps));
    const Eigen::Quaterniond q = px4::nedFrdFromWorldFlu(quad.q_WB);
    const Eigen::Vector3d w = px4::flipFluFrd(quad.rate_B_radps);
    local.x_m = static_cast<float>(p.x());
    local.y_m = static_cast<float>(p.y());
    local.z_m = static_cast<float>(p.z());
    local.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    local.vx_mps = static_cast<float>(v.x());
    local.vy_mps = static_cast<float>(v.y());
    local.vz_mps = static_cast<float>(v.z());
    local.rollspeed_radps = static_cast<float>(w.x());
    local.pitchspeed_radps = static_cast<float>(w.y());
    local.yawspeed_radps = static_cast<float>(w.z());
    local.pose_covariance[0] = local.velocity_covariance[0] = std::numeric_limits<float>::quiet_NaN();
    ++sent_.local_odometry;
    emit(Autopilot::kSystemId, local);
  }
  if (timesync_period_steps_ > 0 && step_index_ % timesync_period_steps_ == 0) {
    mavlink::Timesync request;
    request.tc1_ns = 0;
    request.ts1_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    ++sent_.timesync_requests;
    emit(Autopilot::kSystemId, request);
  }

  // The target's IMU samples and the localisation's measurements, each when it arrives.
  for (const sim::ImuSample& sample : simulator_.pollImuSamples()) {
    if (!std::isnan(options_.stop_target_imu_at_s) && t >= options_.stop_target_imu_at_s) {
      ++sent_.imu_samples_withheld;
      continue;
    }
    const auto usec = static_cast<std::uint64_t>(std::llround((options_.target_boot_age_s + sample.stamp_s) * 1e6));
    ++sent_.target_imu;
    emit(kTargetSystem, px4::highresImuFromFlu(sample.specific_force_mps2, sample.rate_radps, usec));
  }
  if (step_index_ % measurement_period_steps_ == 0) {
    for (const sim::RelativeMeasurement& m : simulator_.pollMeasurements()) {
      if (!std::isnan(options_.stop_odometry_at_s) && t >= options_.stop_odometry_at_s) {
        ++sent_.measurements_withheld;
        continue;
      }
      const auto usec = static_cast<std::uint64_t>(std::llround((options_.unix_at_start_s + m.stamp_s) * 1e6));
      ++sent_.odometry;
      emit(kLocalisationSystem, px4::odometryFromRelativeState(m.state, usec));
    }
  }

  if (step_index_ % truth_period_steps_ != 0) return;
  TruthRow row;
  row.t_s = t;
  row.target = simulator_.target();
  row.quadrotor = quad;
  row.truth = simulator_.trueRelativeState();
  row.command = applied_;
  row.custom_mode = autopilot_.customMode();
  row.armed = autopilot_.armed();
  row.obeying = phase_ == Phase::kOffboard;
  row.failsafe = autopilot_.inFailsafe();
  row.held = phase_ == Phase::kHeld || phase_ == Phase::kGrounded;
  if (tracking_start_s_ && options_.reference) {
    const double track_t = t - *tracking_start_s_;
    row.track_t_s = track_t;
    const bool counted = track_t <= options_.flight_duration_s + 1e-9 && !(tracking_end_s_ && *tracking_end_s_ < t) &&
                         !(options_.landing && touchdown_.reached && touchdown_.t_s < t);
    row.reference_N_m = options_.reference->at(track_t, false).p_N_m;
    row.true_error_m = (row.truth.p_N_m - row.reference_N_m).norm();
    if (counted) {
      true_error_sum_m_ += row.true_error_m;
      max_true_error_m_ = std::max(max_true_error_m_, row.true_error_m);
      ++true_error_steps_;
    }
  } else if (tracking_start_s_) {
    row.track_t_s = t - *tracking_start_s_;
  }
  if (options_.keep_truth) truth_.push_back(row);
}

}  // namespace coni::vehicle_sim
