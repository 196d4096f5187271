#pragma once
// The target (ground vehicle or deck) in the world frame W: smooth functions of time with
// their exact velocity, acceleration, body rate and angular acceleration.
//
// Every motion is a planar vehicle (speed along its heading, heading) that may also roll,
// pitch and heave: q_WN = Rz(heading) Ry(pitch) Rx(roll). Its horizontal position is the
// integral of its velocity, taken by Gauss-Legendre quadrature to round-off.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/sim/jet.hpp"

namespace coni::sim {

struct SCurveConfig {
  double heading_amplitude_rad = 0.5;  // heading swings +-this about the initial yaw
  double period_s = 16.0;              // of the heading swing; yaw rate alternates sinusoidally
  double speed_amplitude_mps = 0.0;    // speed = speed_mps + A sin(x) - B cos(2x), x = 2 pi t / speed_period_s
  double speed_second_harmonic_mps = 0.0;  // B: with A = 0.19, B = 0.04 and speed_mps 0.15, the paper's
                                           // ring run (mean 0.15 m/s, max 0.38 m/s, never reversing)
  double speed_period_s = 10.0;
  void visit(ConfigVisitor& v);
  double leastSpeed_mps(double speed_mps) const;  // over a period, at the mean speed speed_mps
};

struct RandomMotionConfig {
  double max_speed_mps = 1.0;          // speed stays in [0, max]
  double max_accel_mps2 = 0.5;         // |d speed / dt| after the ramp
  double max_yaw_rate_radps = 0.5;
  double max_yaw_accel_radps2 = 0.5;
  int components = 4;                  // sinusoids each in speed and heading
  void visit(ConfigVisitor& v);
};

struct DeckConfig {
  double roll_amplitude_rad = 0.08;
  double roll_period_s = 7.0;
  double pitch_amplitude_rad = 0.05;
  double pitch_period_s = 9.0;
  double heave_amplitude_m = 0.2;
  double heave_period_s = 8.0;
  void visit(ConfigVisitor& v);
};

struct MotionConfig {
  std::string type = "still";          // still, circle, s-curve, random, deck
  double speed_mps = 1.0;              // v: circle and deck speed, s-curve mean speed
  double yaw_rate_radps = 0.5;         // omega: circle and deck (circle radius v / omega)
  double ramp_s = 2.0;                 // speed (and circle yaw rate) rise smoothly from rest over this
  Eigen::Vector3d initial_position_W_m = Eigen::Vector3d::Zero();
  double initial_yaw_rad = 0.0;
  SCurveConfig s_curve;
  RandomMotionConfig random;
  DeckConfig deck;
  void visit(ConfigVisitor& v);
  void validate() const;  // type known, the s-curve's speed never below 0
};

const std::vector<std::string>& motionTypes();

// Whether a motion of `type` reads `key`, a MotionConfig path ("speed_mps", "s_curve",
// "s_curve.period_s"): still reads type, initial_position_W_m and initial_yaw_rad; circle and
// deck also speed_mps, yaw_rate_radps and ramp_s, and the deck its deck section; s-curve
// speed_mps, ramp_s and s_curve; random ramp_s and random. An option a motion does not read
// would be reported as flown and change nothing, so the command line refuses it.
bool motionReads(const std::string& type, const std::string& key);
// The keys `type` reads, for messages: "speed_mps, ramp_s, s_curve.*, ...".
std::string motionKeysRead(const std::string& type);

// World-frame truth of the target at one instant.
struct TargetState {
  double time_s = 0.0;
  Eigen::Vector3d position_W_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_W_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_W_mps2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WN = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_N_radps = Eigen::Vector3d::Zero();            // Omega, in N
  Eigen::Vector3d angular_accel_N_radps2 = Eigen::Vector3d::Zero();  // beta, in N

  // What a perfect IMU at N's origin reads: f = R_NW (a - g), Omega, beta.
  mpc::FrameMotion exactImu() const;
};

class TargetMotion {
 public:
  // `seed` drives the random motion only. Throws InputError for an invalid config.
  TargetMotion(const MotionConfig& config, std::uint64_t seed);
  // t_s >= 0. Not thread-safe: it caches quadrature knots; give each simulation its own.
  TargetState at(double t_s) const;
  const MotionConfig& config() const { return config_; }

 private:
  enum class Type { kStill, kCircle, kSCurve, kRandom, kDeck };
  struct Sinusoid {
    double amplitude, angular_frequency_radps, phase_rad;
  };
  // Speed and heading as jets (Jet) or as values alone (double): one expression for both,
  // so a value is bit for bit the jet's value; the quadrature needs values only, at a
  // fraction of the jets' cost.
  template <class Scalar> Scalar ramp(const Scalar& t) const;          // 0 -> 1, C2
  template <class Scalar> Scalar rampIntegral(const Scalar& t) const;  // integral of ramp from 0
  template <class Scalar> Scalar speed(const Scalar& t) const;
  template <class Scalar> Scalar heading(const Scalar& t) const;
  Jet roll(const Jet& t) const;
  Jet pitch(const Jet& t) const;
  Jet heave(const Jet& t) const;
  Eigen::Vector2d planarVelocity(double t_s) const;
  Eigen::Vector2d planarDisplacement(double t_s) const;

  MotionConfig config_;
  Type type_;
  std::vector<Sinusoid> random_speed_, random_heading_;
  double random_mean_speed_mps_ = 0.0;
  double knot_step_s_;
  mutable std::vector<Eigen::Vector2d> knot_displacement_W_m_;  // at k * knot_step_s_
};

}  // namespace coni::sim
