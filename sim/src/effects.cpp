#include "coni/sim/effects.hpp"

#include <algorithm>
#include <cmath>

namespace coni::sim {

void WindConfig::visit(ConfigVisitor& v) {
  v.field("mean_W_mps", mean_W_mps, "mean wind in W; 0 with no gusts = off", Range::within(20.0));
  v.field("gust_sigma_W_mps", gust_sigma_W_mps, "gusts: stationary 1 sigma per axis of a first-order Gauss-Markov process",
          Range::closed(0.0, 10.0));
  v.field("gust_time_constant_s", gust_time_constant_s, "gusts: correlation time per axis (Dryden: length scale / airspeed)",
          Range::closed(0.01, 1000.0));
}

void MismatchConfig::visit(ConfigVisitor& v) {
  v.field("mass_error", mass_error, "true mass = quadrotor.mass_kg (1 + this)", Range::within(0.5));
  v.field("thrust_coefficient_error", thrust_coefficient_error, "each rotor gives (1 + this) times the thrust asked of it",
          Range::within(0.5));
  v.field("thrust_curve_nonlinearity", thrust_curve_nonlinearity,
          "c: a rotor asked for u of its maximum gives u + c u (1 - u) (rate-loop mode)", Range::within(0.9));
  v.field("cog_offset_B_m", cog_offset_B_m, "centre of gravity from the rotors' centre, in B (rate-loop mode)",
          Range::within(0.05));
}

void RateGyroConfig::visit(ConfigVisitor& v) {
  v.field("noise_radps", noise_radps, "1 sigma per axis of the rate loop's gyro, per rate-loop sample; 0 = off",
          Range::closed(0.0, 1.0));
  v.field("bias_B_radps", bias_B_radps, "its bias, in B", Range::within(0.5));
}

void DelayConfig::visit(ConfigVisitor& v) {
  v.field("computation_enabled", computation_enabled, "the command applies after a drawn solve time");
  v.field("computation_mean_s", computation_mean_s, "mean solve time (the paper's 4.58 ms)", Range::closed(0.0, 0.1));
  v.field("computation_sd_s", computation_sd_s, "its standard deviation (the paper's 1.2 ms)", Range::closed(0.0, 0.1));
  v.field("computation_min_s", computation_min_s, "the draw is clipped to [min, max]", Range::closed(0.0, 0.1));
  v.field("computation_max_s", computation_max_s, "", Range::closed(0.0, 0.1));
  v.field("transport_s", transport_s, "fixed delay from the computer to the rate loop; 0 = off", Range::closed(0.0, 0.1));
}

void DelayConfig::validate() const {
  requireField(computation_min_s <= computation_max_s, "computation_min_s", "in [0, computation_max_s]", computation_min_s);
}

void GroundEffectConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "thrust grows as 1 / (1 - (R / 4h)^2) near the deck plane");
  v.field("rotor_radius_m", rotor_radius_m, "R, the propeller radius", Range::openLow(0.0, 0.5));
}

double GroundEffectConfig::gain(double height_m) const {
  if (!enabled) return 1.0;
  const double ratio = rotor_radius_m / (4.0 * std::max(height_m, 0.5 * rotor_radius_m));
  return 1.0 / (1.0 - ratio * ratio);
}

void ContactConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "skids in the deck plane are pushed out (spring-damper, Coulomb friction)");
  v.field("skid_half_x_m", skid_half_x_m, "skids at (+-half_x, +-half_y, -height) in B; both halves 0: one point",
          Range::closed(0.0, 0.5));
  v.field("skid_half_y_m", skid_half_y_m, "", Range::closed(0.0, 0.5));
  v.field("skid_height_m", skid_height_m, "from the body's centre down to the skids; touchdown is a skid on the deck",
          Range::closed(0.0, 0.5));
  v.field("stiffness_N_per_m", stiffness_N_per_m, "per skid", Range::closed(10.0, 1e5));
  v.field("damping_Ns_per_m", damping_Ns_per_m, "per skid, on the normal speed", Range::closed(0.0, 1000.0));
  v.field("friction", friction, "Coulomb coefficient", Range::closed(0.0, 2.0));
}

Eigen::Vector3d ContactConfig::skid_B_m(int i) const {
  const double sx = (i & 1) ? -skid_half_x_m : skid_half_x_m, sy = (i & 2) ? -skid_half_y_m : skid_half_y_m;
  return {sx, sy, -skid_height_m};
}

GaussMarkov3::GaussMarkov3(const Eigen::Vector3d& sigma, const Eigen::Vector3d& time_constant_s, double dt_s,
                           std::uint64_t seed)
    : random_(seed) {
  for (int i = 0; i < 3; ++i) {
    a_(i) = std::exp(-dt_s / time_constant_s(i));
    drive_(i) = sigma(i) * std::sqrt(1.0 - a_(i) * a_(i));
  }
  const Eigen::Vector3d w = random_.gaussian3(1.0);
  value_ = sigma.cwiseProduct(w);  // stationary from the start
}

const Eigen::Vector3d& GaussMarkov3::step() {
  const Eigen::Vector3d w = random_.gaussian3(1.0);
  value_ = a_.cwiseProduct(value_) + drive_.cwiseProduct(w);
  return value_;
}

}  // namespace coni::sim
