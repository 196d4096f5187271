#include "coni/sim/quadrotor.hpp"

#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"

namespace coni::sim {
namespace {

// Rigid-body state for RK4: [t (3), tdot (3), q_WB (4), w_B (3), rotor thrusts (4)].
using BodyVector = Eigen::Matrix<double, 17, 1>;

}  // namespace

void QuadrotorConfig::visit(ConfigVisitor& v) {
  v.field("mode", mode, "rate-loop (PID, rotors, limits) or ideal (commands act exactly)");
  v.field("mass_kg", mass_kg, "");
  v.field("thrust_to_weight", thrust_to_weight, "all rotors at full thrust over the weight");
  v.field("inertia_kgm2", inertia_kgm2, "diagonal of the inertia in B");
  v.field("arm_length_m", arm_length_m, "rotor offset from the centre along x and along y");
  v.field("yaw_torque_per_thrust_m", yaw_torque_per_thrust_m, "rotor drag torque per unit rotor thrust");
  v.field("motor_time_constant_s", motor_time_constant_s, "first-order lag of each rotor's thrust");
  v.field("rate_kp_per_s", rate_kp_per_s, "rate PID proportional gain (angular accel per rate error)");
  v.field("rate_ki_per_s2", rate_ki_per_s2, "rate PID integral gain");
  v.field("rate_kd", rate_kd, "rate PID derivative gain (on the measured rate)");
  v.field("rate_integral_limit_rad", rate_integral_limit_rad, "anti-windup clamp of the integral, per axis");
}

void QuadrotorConfig::validate() const {
  if (mode != "rate-loop" && mode != "ideal")
    throw InputError("quadrotor.mode: unknown mode '" + mode + "' (known: rate-loop, ideal)");
  requireField(mass_kg > 0.0, "quadrotor.mass_kg", "> 0", mass_kg);
  requireField(thrust_to_weight > 1.0, "quadrotor.thrust_to_weight", "> 1 to hover", thrust_to_weight);
  for (int i = 0; i < 3; ++i) requireField(inertia_kgm2(i) > 0.0, "quadrotor.inertia_kgm2", "> 0 on each axis", inertia_kgm2(i));
  requireField(arm_length_m > 0.0, "quadrotor.arm_length_m", "> 0", arm_length_m);
  requireField(yaw_torque_per_thrust_m > 0.0, "quadrotor.yaw_torque_per_thrust_m", "> 0", yaw_torque_per_thrust_m);
  requireField(motor_time_constant_s > 0.0, "quadrotor.motor_time_constant_s", "> 0", motor_time_constant_s);
  for (int i = 0; i < 3; ++i) {
    requireField(rate_kp_per_s(i) >= 0.0, "quadrotor.rate_kp_per_s", ">= 0", rate_kp_per_s(i));
    requireField(rate_ki_per_s2(i) >= 0.0, "quadrotor.rate_ki_per_s2", ">= 0", rate_ki_per_s2(i));
    requireField(rate_kd(i) >= 0.0, "quadrotor.rate_kd", ">= 0", rate_kd(i));
  }
  requireField(rate_integral_limit_rad >= 0.0, "quadrotor.rate_integral_limit_rad", ">= 0", rate_integral_limit_rad);
}

double QuadrotorConfig::maxRotorThrust_N() const { return thrust_to_weight * mass_kg * kGravity_mps2 / 4.0; }

Quadrotor::Quadrotor(const QuadrotorConfig& config, const QuadrotorState& initial)
    : config_(config), ideal_(config.mode == "ideal"), state_(initial) {
  config_.validate();
  // Quad-X: rotors at (+l,-l), (-l,+l), (+l,+l), (-l,-l); the first two spin one way, the others the other.
  const double l = config_.arm_length_m, k = config_.yaw_torque_per_thrust_m;
  allocation_ << 1.0, 1.0, 1.0, 1.0,
                 -l, l, l, -l,     // roll torque  = sum y_i f_i
                 -l, l, -l, l,     // pitch torque = -sum x_i f_i
                 k, k, -k, -k;     // yaw torque from rotor drag
  allocation_inverse_ = allocation_.inverse();
  const double hover_rotor_N = config_.mass_kg * kGravity_mps2 / 4.0;
  state_.rotor_thrust_N.setConstant(hover_rotor_N);
  state_.thrust_mps2 = ideal_ ? initial.thrust_mps2 : kGravity_mps2;
  previous_rate_B_radps_ = state_.rate_B_radps;
}

void Quadrotor::step(const mpc::Command& command, double h_s) {
  const Eigen::Vector3d g = gravity_W();
  if (ideal_) {
    // The paper's world model: tddot = R_WB (0, 0, T) + g, q_dot = 1/2 q (x) (0, w).
    const double T = command.thrust_mps2;
    const Eigen::Vector4d body_rate(0.0, command.rate_B_radps.x(), command.rate_B_radps.y(), command.rate_B_radps.z());
    const Eigen::Matrix4d q_dot_matrix = 0.5 * quaternionRightMatrix(body_rate);
    using Vector10 = Eigen::Matrix<double, 10, 1>;
    auto f = [&](const Vector10& x) {
      Vector10 dx;
      const Eigen::Quaterniond q = fromWxyz(x.segment<4>(6));
      dx.segment<3>(0) = x.segment<3>(3);
      dx.segment<3>(3) = T * (q.normalized() * Eigen::Vector3d::UnitZ()) + g;
      dx.segment<4>(6) = q_dot_matrix * x.segment<4>(6);
      return dx;
    };
    Vector10 x;
    x << state_.position_W_m, state_.velocity_W_mps, toWxyz(state_.q_WB);
    const Vector10 k1 = f(x), k2 = f(x + 0.5 * h_s * k1), k3 = f(x + 0.5 * h_s * k2), k4 = f(x + h_s * k3);
    x += (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    state_.position_W_m = x.segment<3>(0);
    state_.velocity_W_mps = x.segment<3>(3);
    state_.q_WB = fromWxyz(x.segment<4>(6)).normalized();
    state_.rate_B_radps = command.rate_B_radps;
    state_.thrust_mps2 = T;
    return;
  }

  // Rate PID (derivative on the measured rate), then torque = J alpha + w x J w, mixed to rotors.
  const Eigen::Vector3d J = config_.inertia_kgm2;
  const Eigen::Vector3d rate = state_.rate_B_radps;
  const Eigen::Vector3d error = command.rate_B_radps - rate;
  rate_error_integral_ = (rate_error_integral_ + h_s * error)
                             .cwiseMax(-config_.rate_integral_limit_rad)
                             .cwiseMin(config_.rate_integral_limit_rad);
  const Eigen::Vector3d rate_derivative = (rate - previous_rate_B_radps_) / h_s;
  previous_rate_B_radps_ = rate;
  const Eigen::Vector3d alpha = config_.rate_kp_per_s.cwiseProduct(error) +
                                config_.rate_ki_per_s2.cwiseProduct(rate_error_integral_) -
                                config_.rate_kd.cwiseProduct(rate_derivative);
  const Eigen::Vector3d torque = J.cwiseProduct(alpha) + rate.cross(J.cwiseProduct(rate));
  Eigen::Vector4d wrench;
  wrench << config_.mass_kg * command.thrust_mps2, torque;
  const double max_rotor_N = config_.maxRotorThrust_N();
  const Eigen::Vector4d rotor_command = (allocation_inverse_ * wrench).cwiseMax(0.0).cwiseMin(max_rotor_N);

  const double mass = config_.mass_kg, tau_motor = config_.motor_time_constant_s;
  auto f = [&](const BodyVector& x) {
    BodyVector dx;
    const Eigen::Quaterniond q = fromWxyz(x.segment<4>(6));
    const Eigen::Vector3d w = x.segment<3>(10);
    const Eigen::Vector4d rotors = x.segment<4>(13);
    const Eigen::Vector4d actual = allocation_ * rotors;
    dx.segment<3>(0) = x.segment<3>(3);
    dx.segment<3>(3) = (actual(0) / mass) * (q.normalized() * Eigen::Vector3d::UnitZ()) + g;
    dx.segment<4>(6) = 0.5 * quaternionRightMatrix(Eigen::Vector4d(0.0, w.x(), w.y(), w.z())) * x.segment<4>(6);
    dx.segment<3>(10) = (actual.tail<3>() - w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
    dx.segment<4>(13) = (rotor_command - rotors) / tau_motor;
    return dx;
  };
  BodyVector x;
  x << state_.position_W_m, state_.velocity_W_mps, toWxyz(state_.q_WB), state_.rate_B_radps, state_.rotor_thrust_N;
  const BodyVector k1 = f(x), k2 = f(x + 0.5 * h_s * k1), k3 = f(x + 0.5 * h_s * k2), k4 = f(x + h_s * k3);
  x += (h_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  state_.position_W_m = x.segment<3>(0);
  state_.velocity_W_mps = x.segment<3>(3);
  state_.q_WB = fromWxyz(x.segment<4>(6)).normalized();
  state_.rate_B_radps = x.segment<3>(10);
  state_.rotor_thrust_N = x.segment<4>(13);
  state_.thrust_mps2 = state_.rotor_thrust_N.sum() / mass;
}

}  // namespace coni::sim
