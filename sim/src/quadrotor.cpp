#include "coni/sim/quadrotor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::sim {
namespace {

// Rigid-body state for RK4: [t (3), tdot (3), q_WB (4), w_B (3), rotor thrusts (4)].
using BodyVector = Eigen::Matrix<double, 17, 1>;

// A rotor commanded to f gives (1 + error) max (u + c u (1 - u)), u = f / max, times what a
// fault leaves of it (`factor`).
Eigen::Vector4d producedRotorThrust_N(const Eigen::Vector4d& rotors_N, double max_rotor_N, double curve,
                                      const Eigen::Vector4d& factor) {
  const Eigen::Array4d u = rotors_N.array() / max_rotor_N;
  return (max_rotor_N * (u + curve * u * (1.0 - u))).matrix().cwiseProduct(factor);
}

}  // namespace

void QuadrotorConfig::visit(ConfigVisitor& v) {
  v.field("mode", mode, "rate-loop (PID, rotors, limits) or ideal (commands act exactly)");
}

void QuadrotorConfig::validate() const {
  if (mode != "rate-loop" && mode != "ideal")
    throw InputError("mode: unknown mode '" + mode + "' (known: rate-loop, ideal)");
}

Quadrotor::Quadrotor(const QuadrotorConfig& config, const vehicles::VehicleDescription& vehicle, const QuadrotorState& initial,
                     const QuadrotorEffects& effects, std::uint64_t seed)
    : config_(config), vehicle_(vehicle), effects_(effects), ideal_(config.mode == "ideal"), gyro_noise_(deriveSeed(seed, seed_streams::kQuadrotorGyroNoise)),
      state_(initial) {
  validateConfig(config_);
  validateConfig(vehicle_);
  validateConfig(effects_.mismatch);
  validateConfig(effects_.rate_gyro);
  validateConfig(effects_.ground_effect);
  validateConfig(effects_.contact);
  // Quad-X: rotors at (+l,-l), (-l,+l), (+l,+l), (-l,-l); the first two spin one way, the others the other.
  const double l = vehicle_.arm_length_m, k = vehicle_.yaw_torque_per_thrust_m;
  allocation_ << 1.0, 1.0, 1.0, 1.0,
                 -l, l, l, -l,     // roll torque  = sum y_i f_i
                 -l, l, -l, l,     // pitch torque = -sum x_i f_i
                 k, k, -k, -k;     // yaw torque from rotor drag
  allocation_inverse_ = allocation_.inverse();
  // About the true centre of gravity c: roll = sum (y_i - c_y) f_i, pitch = -sum (x_i - c_x) f_i.
  const Eigen::Vector3d c = effects_.mismatch.cog_offset_B_m;
  true_allocation_ = allocation_;
  true_allocation_.row(1).array() -= c.y();
  true_allocation_.row(2).array() += c.x();
  true_mass_kg_ = vehicle_.mass_kg * (1.0 + effects_.mismatch.mass_error);
  use_drag_ = vehicle_.drag.any();
  gyro_effects_ = effects_.rate_gyro.enabled();
  mismatch_ = effects_.mismatch.enabled();
  max_rotor_N_ = vehicle_.maxRotorThrust_N();
  mass_ratio_ = vehicle_.mass_kg / true_mass_kg_;
  restart(initial);
}

void Quadrotor::reset(const QuadrotorState& state) { restart(state); }

void Quadrotor::restart(const QuadrotorState& initial) {
  state_ = initial;
  const double hover_rotor_N = vehicle_.mass_kg * kGravity_mps2 / 4.0;
  state_.rotor_thrust_N.setConstant(hover_rotor_N);
  state_.thrust_mps2 = ideal_ ? initial.thrust_mps2 : actualThrust_mps2(state_.rotor_thrust_N, Eigen::Vector4d::Constant(1.0 + effects_.mismatch.thrust_coefficient_error), 1.0);
  rate_error_integral_.setZero();
  previous_rate_B_radps_ = state_.rate_B_radps;
}

namespace {

// The deck plane z_N = 0 over one step, moving with N: its pose extrapolated from the step's
// start (second order in position, first in attitude; errors of order jerk h^3 over 1 ms).
struct DeckAt {
  const TargetState* deck;
  Eigen::Vector3d p_W, v_W;
  Eigen::Matrix3d R_WN;
  Eigen::Vector3d omega_W;
  void at(double tau) {
    p_W = deck->position_W_m + tau * deck->velocity_W_mps + 0.5 * tau * tau * deck->acceleration_W_mps2;
    v_W = deck->velocity_W_mps + tau * deck->acceleration_W_mps2;
    omega_W = deck->q_WN * deck->rate_N_radps;
    const Eigen::Matrix3d R0 = deck->q_WN.toRotationMatrix();
    Eigen::Matrix3d skew;
    skew << 0.0, -omega_W.z(), omega_W.y(), omega_W.z(), 0.0, -omega_W.x(), -omega_W.y(), omega_W.x(), 0.0;
    R_WN = R0 + tau * skew * R0;
  }
};

}  // namespace

void Quadrotor::step(const mpc::Command& command, double h_s, const Environment& environment) {
  const Eigen::Vector3d g = gravity_W();
  const vehicles::VehicleDrag& drag = vehicle_.drag;
  const ContactConfig& contact = effects_.contact;
  const bool use_drag = use_drag_;
  const bool use_deck = environment.deck != nullptr;
  const bool use_ground_effect = use_deck && effects_.ground_effect.enabled;
  const Eigen::Vector3d wind = environment.wind_W_mps;
  const double mass_ratio = mass_ratio_;
  const double thrust_factor = 1.0 + effects_.mismatch.thrust_coefficient_error;

  // Skids near the deck: contact is evaluated inside the step only then (a skid moves less
  // than 0.1 m in one step below 100 m/s). Ground effect changes slowly: its gain is taken at
  // the step's start and held over the step.
  bool near_deck = false;
  double ground_gain = 1.0;
  if (use_deck) {
    const Eigen::Quaterniond q_NW = environment.deck->q_WN.conjugate();
    const Eigen::Vector3d centre_N = q_NW * (state_.position_W_m - environment.deck->position_W_m);
    if (use_ground_effect) ground_gain = effects_.ground_effect.gain(centre_N.z());
    const double reach = contact.skid_B_m(0).norm();
    double lowest = centre_N.z() - reach;
    if (lowest < 0.1) {
      lowest = std::numeric_limits<double>::infinity();
      for (int i = 0; i < contact.skidCount(); ++i)
        lowest = std::min(lowest, centre_N.z() + (q_NW * (state_.q_WB * contact.skid_B_m(i))).z());
    }
    state_.lowest_skid_height_m = lowest;
    near_deck = contact.enabled && lowest < 0.1;
  }
  DeckAt deck{environment.deck, {}, {}, {}, {}};

  // Force per unit true mass and torque (in B) of drag and contact at one stage.
  auto external = [&](double tau, const Eigen::Vector3d& t_W, const Eigen::Vector3d& v_W, const Eigen::Quaterniond& q_WB,
                      const Eigen::Vector3d& w_B, Eigen::Vector3d& accel_W, Eigen::Vector3d& torque_B, double& normal_N,
                      double& thrust_gain) {
    accel_W.setZero();
    torque_B.setZero();
    normal_N = 0.0;
    thrust_gain = 1.0;
    if (use_drag) {
      const Eigen::Vector3d air_W = v_W - wind;
      const Eigen::Vector3d air_B = q_WB.conjugate() * air_W;
      accel_W -= q_WB * drag.rotor_drag_B_per_s.cwiseProduct(air_B);
      accel_W -= drag.body_drag_per_m * air_W.norm() * air_W;
    }
    if (!near_deck) return;
    deck.at(tau);
    const Eigen::Matrix3d R_NW = deck.R_WN.transpose();
    const Eigen::Matrix3d R_WB = q_WB.toRotationMatrix();
    const Eigen::Vector3d w_W = R_WB * w_B;
    for (int i = 0; i < contact.skidCount(); ++i) {
      const Eigen::Vector3d arm_W = R_WB * contact.skid_B_m(i);
      const Eigen::Vector3d point_W = t_W + arm_W;
      const double height = (R_NW * (point_W - deck.p_W)).z();
      if (height >= 0.0) continue;
      const Eigen::Vector3d deck_point_v_W = deck.v_W + deck.omega_W.cross(point_W - deck.p_W);
      const Eigen::Vector3d slip_N = R_NW * (v_W + w_W.cross(arm_W) - deck_point_v_W);
      const double normal = std::max(0.0, -contact.stiffness_N_per_m * height - contact.damping_Ns_per_m * slip_N.z());
      if (normal == 0.0) continue;
      // Coulomb friction, smoothed below 1 cm/s of slip so that a body at rest stays at rest.
      const Eigen::Vector2d slip = slip_N.head<2>();
      const Eigen::Vector2d friction = -contact.friction * normal * slip / std::sqrt(slip.squaredNorm() + 1e-4);
      const Eigen::Vector3d force_W = deck.R_WN * Eigen::Vector3d(friction.x(), friction.y(), normal);
      accel_W += force_W / true_mass_kg_;
      torque_B += contact.skid_B_m(i).cross(R_WB.transpose() * force_W);
      normal_N += normal;
    }
  };

  if (ideal_) {
    // The paper's world model: tddot = R_WB (0, 0, T) + g, q_dot = 1/2 q (x) (0, w); the
    // commanded rates act exactly, so contact torques do not turn the body.
    const double T = command.thrust_mps2 * thrust_factor * mass_ratio;
    const Eigen::Vector4d body_rate(0.0, command.rate_B_radps.x(), command.rate_B_radps.y(), command.rate_B_radps.z());
    const Eigen::Matrix4d q_dot_matrix = 0.5 * quaternionRightMatrix(body_rate);
    using Vector10 = Eigen::Matrix<double, 10, 1>;
    double normal = 0.0;
    auto f = [&](const Vector10& x, double tau) {
      Vector10 dx;
      const Eigen::Quaterniond q = fromWxyz(x.segment<4>(6)).normalized();
      Eigen::Vector3d accel = Eigen::Vector3d::Zero(), torque;
      double gain = 1.0;
      if (use_drag || near_deck) external(tau, x.segment<3>(0), x.segment<3>(3), q, command.rate_B_radps, accel, torque, normal, gain);
      dx.segment<3>(0) = x.segment<3>(3);
      dx.segment<3>(3) = (gain * ground_gain * T) * (q * Eigen::Vector3d::UnitZ()) + g + accel;
      dx.segment<4>(6) = q_dot_matrix * x.segment<4>(6);
      return dx;
    };
    Vector10 x;
    x << state_.position_W_m, state_.velocity_W_mps, toWxyz(state_.q_WB);
    const Vector10 k1 = f(x, 0.0), k2 = f(x + 0.5 * h_s * k1, 0.5 * h_s), k3 = f(x + 0.5 * h_s * k2, 0.5 * h_s),
                   k4 = f(x + h_s * k3, h_s);
    x += (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    state_.position_W_m = x.segment<3>(0);
    state_.velocity_W_mps = x.segment<3>(3);
    state_.q_WB = fromWxyz(x.segment<4>(6)).normalized();
    state_.rate_B_radps = command.rate_B_radps;
    state_.thrust_mps2 = ground_gain * T;  // the true force over the true mass
    state_.contact_force_N = normal;
    return;
  }

  // Rate PID on the measured rate (derivative on it, clamped integral), then
  // torque = J alpha + w x J w, mixed to rotors with the nominal allocation.
  const Eigen::Vector3d J = vehicle_.inertia_kgm2;
  const vehicles::RateLoopGains& gains = vehicle_.rate_loop;
  const Eigen::Vector3d rate = state_.rate_B_radps;
  Eigen::Vector3d measured = rate;
  if (gyro_effects_)
    measured += effects_.rate_gyro.bias_B_radps + gyro_noise_.gaussian3(effects_.rate_gyro.noise_radps);
  const Eigen::Vector3d error = command.rate_B_radps - measured;
  rate_error_integral_ = (rate_error_integral_ + h_s * error)
                             .cwiseMax(-gains.integral_limit_rad)
                             .cwiseMin(gains.integral_limit_rad);
  const Eigen::Vector3d rate_derivative = (measured - previous_rate_B_radps_) / h_s;
  previous_rate_B_radps_ = measured;
  const Eigen::Vector3d alpha = gains.kp_per_s.cwiseProduct(error) + gains.ki_per_s2.cwiseProduct(rate_error_integral_) -
                                gains.kd.cwiseProduct(rate_derivative);
  const Eigen::Vector3d torque = J.cwiseProduct(alpha) + measured.cross(J.cwiseProduct(measured));
  Eigen::Vector4d wrench;
  wrench << vehicle_.mass_kg * command.thrust_mps2, torque;
  const double max_rotor_N = max_rotor_N_;
  const Eigen::Vector4d rotor_command = (allocation_inverse_ * wrench).cwiseMax(0.0).cwiseMin(max_rotor_N);

  const double curve = effects_.mismatch.thrust_curve_nonlinearity;
  const bool exact_rotors = !mismatch_ && (environment.rotor_factor.array() == 1.0).all();
  const Eigen::Vector4d rotor_factor = environment.rotor_factor * thrust_factor;
  const double mass = true_mass_kg_, tau_motor = vehicle_.motor_time_constant_s;
  double normal = 0.0;
  auto f = [&](const BodyVector& x, double tau) {
    BodyVector dx;
    const Eigen::Quaterniond q = fromWxyz(x.segment<4>(6)).normalized();
    const Eigen::Vector3d w = x.segment<3>(10);
    const Eigen::Vector4d rotors = x.segment<4>(13);
    Eigen::Vector4d actual;
    if (exact_rotors) {
      actual = allocation_ * rotors;
    } else {
      actual = true_allocation_ * producedRotorThrust_N(rotors, max_rotor_N, curve, rotor_factor);
    }
    Eigen::Vector3d accel = Eigen::Vector3d::Zero(), contact_torque = Eigen::Vector3d::Zero();
    double gain = 1.0;
    if (use_drag || near_deck) external(tau, x.segment<3>(0), x.segment<3>(3), q, w, accel, contact_torque, normal, gain);
    dx.segment<3>(0) = x.segment<3>(3);
    dx.segment<3>(3) = (gain * ground_gain * actual(0) / mass) * (q * Eigen::Vector3d::UnitZ()) + g + accel;
    dx.segment<4>(6) = 0.5 * quaternionRightMatrix(Eigen::Vector4d(0.0, w.x(), w.y(), w.z())) * x.segment<4>(6);
    dx.segment<3>(10) = (actual.tail<3>() + contact_torque - w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
    dx.segment<4>(13) = (rotor_command - rotors) / tau_motor;
    return dx;
  };
  BodyVector x;
  x << state_.position_W_m, state_.velocity_W_mps, toWxyz(state_.q_WB), state_.rate_B_radps, state_.rotor_thrust_N;
  const BodyVector k1 = f(x, 0.0), k2 = f(x + 0.5 * h_s * k1, 0.5 * h_s), k3 = f(x + 0.5 * h_s * k2, 0.5 * h_s),
                   k4 = f(x + h_s * k3, h_s);
  x += (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  state_.position_W_m = x.segment<3>(0);
  state_.velocity_W_mps = x.segment<3>(3);
  state_.q_WB = fromWxyz(x.segment<4>(6)).normalized();
  state_.rate_B_radps = x.segment<3>(10);
  state_.rotor_thrust_N = x.segment<4>(13);
  state_.thrust_mps2 = actualThrust_mps2(state_.rotor_thrust_N, rotor_factor, ground_gain);
  state_.contact_force_N = normal;
}

// What the rotors at these (lagged, commanded) thrusts produce along z_B, per unit true mass:
// the thrust curve, each rotor's coefficient and what a fault leaves, and ground effect, as
// the body's dynamics above take them (contact adds no thrust).
double Quadrotor::actualThrust_mps2(const Eigen::Vector4d& rotor_thrust_N, const Eigen::Vector4d& rotor_factor,
                                    double ground_gain) const {
  const Eigen::Vector4d produced = producedRotorThrust_N(rotor_thrust_N, max_rotor_N_,
                                                         effects_.mismatch.thrust_curve_nonlinearity, rotor_factor);
  return ground_gain * produced.sum() / true_mass_kg_;
}

}  // namespace coni::sim
