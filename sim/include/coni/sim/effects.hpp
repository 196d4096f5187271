#pragma once
// The realistic effects of the world simulation (docs/simulator.md), each a config section of
// its own that is off by default (the paper's simulation) so that a study can switch them on
// one at a time: wind (drag is the vehicle's, vehicles/vehicle.hpp), model mismatch, the rate loop's gyro, computation and
// transport delay, ground effect, and skid contact with the deck.
// Each field's range is declared with its doc in visit() (`coni sim-config` prints both).
#include <cstdint>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/random.hpp"

namespace coni::sim {

// Wind in W: a mean plus a first-order Gauss-Markov gust per axis (the Dryden spectrum's
// first-order form): gust' = -gust / tau + sigma sqrt(2 / tau) w.
struct WindConfig {
  Eigen::Vector3d mean_W_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d gust_sigma_W_mps = Eigen::Vector3d::Zero();  // stationary 1 sigma per axis
  Eigen::Vector3d gust_time_constant_s{5.0, 5.0, 1.0};          // tau per axis
  void visit(ConfigVisitor& v);
  bool enabled() const { return mean_W_mps.any() || gust_sigma_W_mps.any(); }
};

// The true vehicle differs from its description (what its rate loop and the controller assume).
struct MismatchConfig {
  double mass_error = 0.0;              // true mass = mass_kg (1 + this)
  double thrust_coefficient_error = 0.0;  // each rotor gives (1 + this) times its commanded thrust
  double thrust_curve_nonlinearity = 0.0;  // c in u -> u + c u (1 - u), u = command / max
  Eigen::Vector3d cog_offset_B_m = Eigen::Vector3d::Zero();  // centre of gravity from the rotors' centre
  void visit(ConfigVisitor& v);
  bool enabled() const {
    return mass_error != 0.0 || thrust_coefficient_error != 0.0 || thrust_curve_nonlinearity != 0.0 || cog_offset_B_m.any();
  }
};

// The gyro of the quadrotor's own rate loop: the PID sees rate + bias + white noise.
struct RateGyroConfig {
  double noise_radps = 0.0;                             // 1 sigma per axis per rate-loop sample
  Eigen::Vector3d bias_B_radps = Eigen::Vector3d::Zero();
  void visit(ConfigVisitor& v);
  bool enabled() const { return noise_radps > 0.0 || bias_B_radps.any(); }
};

// The command computed at t applies at t + computation + transport, rounded to the nearest
// simulation step. The computation time is drawn per step from a normal distribution clipped
// to [min_s, max_s].
struct DelayConfig {
  bool computation_enabled = false;
  double computation_mean_s = 0.00458;  // the paper's solve time, 4.58 ms
  double computation_sd_s = 0.0012;     // and its spread, 1.2 ms
  double computation_min_s = 0.001;     // in [0, max_s]
  double computation_max_s = 0.01;      // in [min_s, 0.1]
  double transport_s = 0.0;             // the link from the computer to the rate loop
  void visit(ConfigVisitor& v);
  void validate() const;  // min_s <= max_s
  bool enabled() const { return computation_enabled || transport_s > 0.0; }
};

// Thrust near the deck plane grows as 1 / (1 - (R / 4h)^2) (Cheeseman and Bennett), h the
// rotor plane's height above the deck, held at its value for h = R / 2 closer in.
struct GroundEffectConfig {
  bool enabled = false;
  double rotor_radius_m = 0.0635;  // 5-inch propellers
  void visit(ConfigVisitor& v);
  double gain(double height_m) const;  // the thrust factor at a height above the deck
};

// The skids: four points of B at (+-half_x, +-half_y, -height) (one point when both halves
// are 0). Touchdown is a skid reaching the deck plane z_N = 0. With `enabled`, each skid in
// the plane is pushed out by a spring-damper with Coulomb friction (smoothed below 1 cm/s).
struct ContactConfig {
  bool enabled = false;
  double skid_half_x_m = 0.0;
  double skid_half_y_m = 0.0;
  double skid_height_m = 0.02;   // from the body's centre down to the skids
  double stiffness_N_per_m = 5000.0;  // per skid (stable with the 1 ms step)
  double damping_Ns_per_m = 40.0;     // per skid
  double friction = 0.6;              // Coulomb coefficient
  void visit(ConfigVisitor& v);
  int skidCount() const { return skid_half_x_m == 0.0 && skid_half_y_m == 0.0 ? 1 : 4; }
  Eigen::Vector3d skid_B_m(int i) const;
};

// First-order Gauss-Markov process per axis, exactly discretised: x' = a x + sigma sqrt(1 - a^2) w
// a = exp(-dt / tau). Stationary from the first draw.
class GaussMarkov3 {
 public:
  GaussMarkov3(const Eigen::Vector3d& sigma, const Eigen::Vector3d& time_constant_s, double dt_s, std::uint64_t seed);
  const Eigen::Vector3d& value() const { return value_; }
  const Eigen::Vector3d& step();  // one dt on
 private:
  Eigen::Vector3d a_, drive_, value_;
  RandomStream random_;
};

}  // namespace coni::sim
