#include "coni/sim/effects.hpp"

#include <algorithm>
#include <cmath>

namespace coni::sim {

void WindConfig::visit(ConfigVisitor& v) {
  v.field("mean_W_mps", mean_W_mps, "mean wind in W; 0 with no gusts = off");
  v.field("gust_sigma_W_mps", gust_sigma_W_mps, "gusts: stationary 1 sigma per axis of a first-order Gauss-Markov process");
  v.field("gust_time_constant_s", gust_time_constant_s, "gusts: correlation time per axis (Dryden: length scale / airspeed)");
}

void WindConfig::validate() const {
  requireEach(mean_W_mps, -20.0, 20.0, "wind.mean_W_mps", "within +-20 on each axis");
  requireEach(gust_sigma_W_mps, 0.0, 10.0, "wind.gust_sigma_W_mps", "in [0, 10] on each axis");
  requireEach(gust_time_constant_s, 0.01, 1000.0, "wind.gust_time_constant_s", "in [0.01, 1000] on each axis");
}

void MismatchConfig::visit(ConfigVisitor& v) {
  v.field("mass_error", mass_error, "true mass = quadrotor.mass_kg (1 + this)");
  v.field("thrust_coefficient_error", thrust_coefficient_error, "each rotor gives (1 + this) times the thrust asked of it");
  v.field("thrust_curve_nonlinearity", thrust_curve_nonlinearity,
          "c: a rotor asked for u of its maximum gives u + c u (1 - u) (rate-loop mode)");
  v.field("cog_offset_B_m", cog_offset_B_m, "centre of gravity from the rotors' centre, in B (rate-loop mode)");
}

void MismatchConfig::validate() const {
  requireField(std::abs(mass_error) <= 0.5, "mismatch.mass_error", "within +-0.5", mass_error);
  requireField(std::abs(thrust_coefficient_error) <= 0.5, "mismatch.thrust_coefficient_error", "within +-0.5",
               thrust_coefficient_error);
  requireField(std::abs(thrust_curve_nonlinearity) <= 0.9, "mismatch.thrust_curve_nonlinearity", "within +-0.9",
               thrust_curve_nonlinearity);
  requireEach(cog_offset_B_m, -0.05, 0.05, "mismatch.cog_offset_B_m", "within +-0.05 on each axis");
}

void RateGyroConfig::visit(ConfigVisitor& v) {
  v.field("noise_radps", noise_radps, "1 sigma per axis of the rate loop's gyro, per rate-loop sample; 0 = off");
  v.field("bias_B_radps", bias_B_radps, "its bias, in B");
}

void RateGyroConfig::validate() const {
  requireField(noise_radps >= 0.0 && noise_radps <= 1.0, "rate_gyro.noise_radps", "in [0, 1]", noise_radps);
  requireEach(bias_B_radps, -0.5, 0.5, "rate_gyro.bias_B_radps", "within +-0.5 on each axis");
}

void DelayConfig::visit(ConfigVisitor& v) {
  v.field("computation_enabled", computation_enabled, "the command applies after a drawn solve time");
  v.field("computation_mean_s", computation_mean_s, "mean solve time (the paper's 4.58 ms)");
  v.field("computation_sd_s", computation_sd_s, "its standard deviation (the paper's 1.2 ms)");
  v.field("computation_min_s", computation_min_s, "the draw is clipped to [min, max]");
  v.field("computation_max_s", computation_max_s, "");
  v.field("transport_s", transport_s, "fixed delay from the computer to the rate loop; 0 = off");
}

void DelayConfig::validate() const {
  requireField(computation_max_s >= 0.0 && computation_max_s <= 0.1, "delay.computation_max_s", "in [0, 0.1]", computation_max_s);
  requireField(computation_min_s >= 0.0 && computation_min_s <= computation_max_s, "delay.computation_min_s",
               "in [0, computation_max_s]", computation_min_s);
  requireField(computation_mean_s >= 0.0 && computation_mean_s <= 0.1, "delay.computation_mean_s", "in [0, 0.1]",
               computation_mean_s);
  requireField(computation_sd_s >= 0.0 && computation_sd_s <= 0.1, "delay.computation_sd_s", "in [0, 0.1]", computation_sd_s);
  requireField(transport_s >= 0.0 && transport_s <= 0.1, "delay.transport_s", "in [0, 0.1]", transport_s);
}

void GroundEffectConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "thrust grows as 1 / (1 - (R / 4h)^2) near the deck plane");
  v.field("rotor_radius_m", rotor_radius_m, "R, the propeller radius");
}

void GroundEffectConfig::validate() const {
  requireField(rotor_radius_m > 0.0 && rotor_radius_m <= 0.5, "ground_effect.rotor_radius_m", "in (0, 0.5]", rotor_radius_m);
}

double GroundEffectConfig::gain(double height_m) const {
  if (!enabled) return 1.0;
  const double ratio = rotor_radius_m / (4.0 * std::max(height_m, 0.5 * rotor_radius_m));
  return 1.0 / (1.0 - ratio * ratio);
}

void ContactConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "skids in the deck plane are pushed out (spring-damper, Coulomb friction)");
  v.field("skid_half_x_m", skid_half_x_m, "skids at (+-half_x, +-half_y, -height) in B; both halves 0: one point");
  v.field("skid_half_y_m", skid_half_y_m, "");
  v.field("skid_height_m", skid_height_m, "from the body's centre down to the skids; touchdown is a skid on the deck");
  v.field("stiffness_N_per_m", stiffness_N_per_m, "per skid");
  v.field("damping_Ns_per_m", damping_Ns_per_m, "per skid, on the normal speed");
  v.field("friction", friction, "Coulomb coefficient");
}

void ContactConfig::validate() const {
  requireField(skid_half_x_m >= 0.0 && skid_half_x_m <= 0.5, "contact.skid_half_x_m", "in [0, 0.5]", skid_half_x_m);
  requireField(skid_half_y_m >= 0.0 && skid_half_y_m <= 0.5, "contact.skid_half_y_m", "in [0, 0.5]", skid_half_y_m);
  requireField(skid_height_m >= 0.0 && skid_height_m <= 0.5, "contact.skid_height_m", "in [0, 0.5]", skid_height_m);
  requireField(stiffness_N_per_m >= 10.0 && stiffness_N_per_m <= 1e5, "contact.stiffness_N_per_m", "in [10, 1e5]",
               stiffness_N_per_m);
  requireField(damping_Ns_per_m >= 0.0 && damping_Ns_per_m <= 1000.0, "contact.damping_Ns_per_m", "in [0, 1000]",
               damping_Ns_per_m);
  requireField(friction >= 0.0 && friction <= 2.0, "contact.friction", "in [0, 2]", friction);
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
