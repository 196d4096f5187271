#include "coni/sim/target_motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "coni/common/physics.hpp"
#include "coni/common/random.hpp"
#include "coni/common/rotation.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// A jet's or a plain value's parts, so that one template serves both.
template <class Scalar> Scalar constantOf(double value);
template <> Jet constantOf<Jet>(double value) { return Jet::constant(value); }
template <> double constantOf<double>(double value) { return value; }
double valueOf(const Jet& t) { return t.value(); }
double valueOf(double t) { return t; }

template <class Scalar>
Scalar sinusoid(double amplitude, double angular_frequency, double phase, const Scalar& t) {
  using std::sin;
  return amplitude * sin(angular_frequency * t + phase);
}

// 8-point Gauss-Legendre on [-1, 1]: exact for polynomials of degree 15.
constexpr double kNodes[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
constexpr double kWeights[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

}  // namespace

void SCurveConfig::visit(ConfigVisitor& v) {
  v.field("heading_amplitude_rad", heading_amplitude_rad, "heading swings +- this about the initial yaw",
          Range::closed(0.0, 3.2));
  v.field("period_s", period_s, "period of the heading swing", Range::closed(0.5, 3600.0));
  v.field("speed_amplitude_mps", speed_amplitude_mps, "A in speed = speed_mps + A sin(x) - B cos(2x), x = 2 pi t / speed_period_s",
          Range::closed(0.0, 30.0));
  v.field("speed_second_harmonic_mps", speed_second_harmonic_mps, "B in the speed above", Range::within(30.0));
  v.field("speed_period_s", speed_period_s, "period of the speed variation", Range::closed(0.5, 3600.0));
}

double SCurveConfig::leastSpeed_mps(double speed_mps) const {
  // speed = v - B + A s + 2 B s^2 with s = sin(x) in [-1, 1]: its least value must be >= 0.
  const double v = speed_mps, A = speed_amplitude_mps, B = speed_second_harmonic_mps;
  auto at = [&](double s) { return v - B + A * s + 2.0 * B * s * s; };
  double least = std::min(at(-1.0), at(1.0));
  if (B > 0.0 && std::abs(A / (4.0 * B)) <= 1.0) least = std::min(least, at(-A / (4.0 * B)));
  return least;
}

void RandomMotionConfig::visit(ConfigVisitor& v) {
  v.field("max_speed_mps", max_speed_mps, "speed stays in [0, max]", Range::closed(0.0, 30.0));
  v.field("max_accel_mps2", max_accel_mps2, "bound on |d speed/dt| after the ramp", Range::closed(0.0, 20.0));
  v.field("max_yaw_rate_radps", max_yaw_rate_radps, "bound on |yaw rate|", Range::closed(0.0, 10.0));
  v.field("max_yaw_accel_radps2", max_yaw_accel_radps2, "bound on |yaw acceleration|", Range::closed(0.0, 20.0));
  v.field("components", components, "number of sinusoids in speed and in heading", Range::closed(1, 32));
}

void DeckConfig::visit(ConfigVisitor& v) {
  // A ship in heavy seas rolls up to about 0.3 rad; beyond 0.5 rad no landing deck is flown.
  v.field("roll_amplitude_rad", roll_amplitude_rad, "roll = this * sin(2 pi t / roll_period_s)", Range::within(0.5));
  v.field("roll_period_s", roll_period_s, "", Range::closed(1.0, 3600.0));
  v.field("pitch_amplitude_rad", pitch_amplitude_rad, "pitch = this * sin(2 pi t / pitch_period_s + 1)", Range::within(0.5));
  v.field("pitch_period_s", pitch_period_s, "", Range::closed(1.0, 3600.0));
  v.field("heave_amplitude_m", heave_amplitude_m, "height = this * sin(2 pi t / heave_period_s)", Range::within(10.0));
  v.field("heave_period_s", heave_period_s, "", Range::closed(1.0, 3600.0));
}

void MotionConfig::visit(ConfigVisitor& v) {
  v.field("type", type, "still, circle, s-curve, random or deck");
  v.field("speed_mps", speed_mps, "v: circle and deck speed, s-curve mean speed", Range::closed(0.0, 30.0));
  v.field("yaw_rate_radps", yaw_rate_radps, "omega: circle and deck yaw rate (circle radius v/omega)", Range::within(10.0));
  v.field("ramp_s", ramp_s, "speed (and circle yaw rate) rise smoothly from rest over this time", Range::closed(0.0, 600.0));
  v.field("initial_position_W_m", initial_position_W_m, "target position at t = 0, in W", Range::within(1e6));
  v.field("initial_yaw_rad", initial_yaw_rad, "target heading at t = 0", Range::within(100.0));
  v.section("s_curve", s_curve, "type s-curve");
  v.section("random", random, "type random (seeded by the simulation seed)");
  v.section("deck", deck, "type deck: a circle that also rolls, pitches and heaves");
}

const std::vector<std::string>& motionTypes() {
  static const std::vector<std::string> types = {"still", "circle", "s-curve", "random", "deck"};
  return types;
}

namespace {

// Per motion, the keys it reads below motion. (a section: every key in it); TargetMotion
// reads no other (tests/test_target_motion.cpp changes each key and sees which move it).
const std::vector<std::string>& keysRead(const std::string& type) {
  static const std::vector<std::string> still = {"type", "initial_position_W_m", "initial_yaw_rad"};
  static const std::vector<std::string> circle = {"type", "speed_mps", "yaw_rate_radps", "ramp_s", "initial_position_W_m", "initial_yaw_rad"};
  static const std::vector<std::string> s_curve = {"type", "speed_mps", "ramp_s", "initial_position_W_m", "initial_yaw_rad", "s_curve"};
  static const std::vector<std::string> random = {"type", "ramp_s", "initial_position_W_m", "initial_yaw_rad", "random"};
  static const std::vector<std::string> deck = {"type", "speed_mps", "yaw_rate_radps", "ramp_s", "initial_position_W_m", "initial_yaw_rad", "deck"};
  if (type == "circle") return circle;
  if (type == "s-curve") return s_curve;
  if (type == "random") return random;
  if (type == "deck") return deck;
  return still;
}

}  // namespace

bool motionReads(const std::string& type, const std::string& key) {
  const std::string first = key.substr(0, key.find('.'));
  for (const std::string& read : keysRead(type))
    if (read == first) return true;
  return false;
}

std::string motionKeysRead(const std::string& type) {
  std::string text;
  for (const std::string& read : keysRead(type)) {
    if (read == "type") continue;
    text += (text.empty() ? "" : ", ") + read + (read == "s_curve" || read == "random" || read == "deck" ? ".*" : "");
  }
  return text;
}

void MotionConfig::validate() const {
  bool known = false;
  for (const auto& name : motionTypes()) known = known || name == type;
  if (!known) throw InputError("type: unknown motion '" + type + "' (known: still, circle, s-curve, random, deck)");
  // Every section is checked, flown or not, so that a config never carries nonsense.
  requireField(s_curve.leastSpeed_mps(speed_mps) >= -1e-12, "s_curve.speed_amplitude_mps",
               "small enough that the speed stays >= 0 (least speed shown)", s_curve.leastSpeed_mps(speed_mps));
}

mpc::FrameMotion TargetState::exactImu() const {
  mpc::FrameMotion imu;
  imu.specific_force_N_mps2 = q_WN.conjugate() * (acceleration_W_mps2 - gravity_W());
  imu.rate_N_radps = rate_N_radps;
  imu.angular_accel_N_radps2 = angular_accel_N_radps2;
  return imu;
}

TargetMotion::TargetMotion(const MotionConfig& config, std::uint64_t seed) : config_(config) {
  validateConfig(config_);
  const std::string& t = config_.type;
  type_ = t == "still" ? Type::kStill : t == "circle" ? Type::kCircle : t == "s-curve" ? Type::kSCurve
        : t == "random" ? Type::kRandom : Type::kDeck;
  if (type_ == Type::kStill) config_.speed_mps = 0.0;
  if (type_ == Type::kRandom) {
    // Weights, frequencies and phases drawn once; amplitudes scaled so that every bound holds:
    // sum |A_i| w_i bounds the rate and sum |A_i| w_i^2 its rate.
    RandomStream random(deriveSeed(seed, seed_streams::kMotionSinusoids));
    const RandomMotionConfig& r = config_.random;
    auto draw = [&](std::vector<Sinusoid>& out, double max_value, double max_rate, double max_rate_rate) {
      double sum_weight = 0.0, sum_rate = 0.0, sum_rate_rate = 0.0;
      for (int i = 0; i < r.components; ++i) {
        const Sinusoid s{random.uniform(0.5, 1.0), random.uniform(0.05, 0.6), random.uniform(0.0, kTwoPi)};
        sum_weight += s.amplitude;
        sum_rate += s.amplitude * s.angular_frequency_radps;
        sum_rate_rate += s.amplitude * s.angular_frequency_radps * s.angular_frequency_radps;
        out.push_back(s);
      }
      double scale = std::min(max_rate / sum_rate, max_rate_rate / sum_rate_rate);
      if (max_value > 0.0) scale = std::min(scale, max_value / sum_weight);
      for (auto& s : out) s.amplitude *= scale;
    };
    random_mean_speed_mps_ = 0.5 * r.max_speed_mps;
    draw(random_speed_, 0.5 * r.max_speed_mps, r.max_accel_mps2, std::numeric_limits<double>::infinity());
    draw(random_heading_, 0.0, r.max_yaw_rate_radps, r.max_yaw_accel_radps2);
  }
  // Knots fall on the end of the ramp, where the ramp's third derivative jumps.
  knot_step_s_ = config_.ramp_s > 0.0 ? config_.ramp_s / std::ceil(config_.ramp_s / 0.1) : 0.1;
  knot_displacement_W_m_.push_back(Eigen::Vector2d::Zero());
}

template <class Scalar>
Scalar TargetMotion::ramp(const Scalar& t) const {
  if (config_.ramp_s <= 0.0 || valueOf(t) >= config_.ramp_s) return constantOf<Scalar>(1.0);
  const Scalar tau = (1.0 / config_.ramp_s) * t;
  const Scalar tau3 = tau * tau * tau;
  return tau3 * (10.0 * constantOf<Scalar>(1.0) + (-15.0) * tau + 6.0 * tau * tau);
}

template <class Scalar>
Scalar TargetMotion::rampIntegral(const Scalar& t) const {
  const double T = config_.ramp_s;
  if (T <= 0.0) return t;
  if (valueOf(t) >= T) return t + (-0.5 * T);
  const Scalar tau = (1.0 / T) * t;
  const Scalar tau4 = tau * tau * tau * tau;
  return T * (tau4 * (2.5 * constantOf<Scalar>(1.0) + (-3.0) * tau + tau * tau));
}

template <class Scalar>
Scalar TargetMotion::speed(const Scalar& t) const {
  using std::cos;
  switch (type_) {
    case Type::kStill: return constantOf<Scalar>(0.0);
    case Type::kCircle:
    case Type::kDeck: return config_.speed_mps * ramp(t);
    case Type::kSCurve: {
      const SCurveConfig& s = config_.s_curve;
      const double x_rate = kTwoPi / s.speed_period_s;
      return ramp(t) * (sinusoid(s.speed_amplitude_mps, x_rate, 0.0, t) -
                        s.speed_second_harmonic_mps * cos(2.0 * x_rate * t) + config_.speed_mps);
    }
    case Type::kRandom: {
      Scalar sum = constantOf<Scalar>(random_mean_speed_mps_);
      for (const auto& s : random_speed_) sum = sum + sinusoid(s.amplitude, s.angular_frequency_radps, s.phase_rad, t);
      return ramp(t) * sum;
    }
  }
  return constantOf<Scalar>(0.0);
}

template <class Scalar>
Scalar TargetMotion::heading(const Scalar& t) const {
  Scalar relative = constantOf<Scalar>(0.0);
  switch (type_) {
    case Type::kStill: break;
    case Type::kCircle:
    case Type::kDeck: relative = config_.yaw_rate_radps * rampIntegral(t); break;  // yaw rate = omega * ramp
    case Type::kSCurve:
      relative = sinusoid(config_.s_curve.heading_amplitude_rad, kTwoPi / config_.s_curve.period_s, 0.0, t);
      break;
    case Type::kRandom:
      for (const auto& s : random_heading_)
        relative = relative + sinusoid(s.amplitude, s.angular_frequency_radps, s.phase_rad, t) +
                   (-s.amplitude * std::sin(s.phase_rad));
      break;
  }
  return relative + config_.initial_yaw_rad;
}

Jet TargetMotion::roll(const Jet& t) const {
  if (type_ != Type::kDeck) return Jet::constant(0.0);
  return sinusoid(config_.deck.roll_amplitude_rad, kTwoPi / config_.deck.roll_period_s, 0.0, t);
}

Jet TargetMotion::pitch(const Jet& t) const {
  if (type_ != Type::kDeck) return Jet::constant(0.0);
  return sinusoid(config_.deck.pitch_amplitude_rad, kTwoPi / config_.deck.pitch_period_s, 1.0, t);
}

Jet TargetMotion::heave(const Jet& t) const {
  if (type_ != Type::kDeck) return Jet::constant(0.0);
  return sinusoid(config_.deck.heave_amplitude_m, kTwoPi / config_.deck.heave_period_s, 0.0, t);
}

Eigen::Vector2d TargetMotion::planarVelocity(double t_s) const {
  const double u = speed(t_s), psi = heading(t_s);
  return {u * std::cos(psi), u * std::sin(psi)};
}

Eigen::Vector2d TargetMotion::planarDisplacement(double t_s) const {
  auto integrate = [&](double a, double b) {
    const double half = 0.5 * (b - a), centre = 0.5 * (a + b);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int i = 0; i < 4; ++i)
      sum += kWeights[i] * (planarVelocity(centre - half * kNodes[i]) + planarVelocity(centre + half * kNodes[i]));
    return Eigen::Vector2d(half * sum);
  };
  const std::size_t knot = static_cast<std::size_t>(std::floor(t_s / knot_step_s_));
  while (knot_displacement_W_m_.size() <= knot) {
    const std::size_t k = knot_displacement_W_m_.size();
    knot_displacement_W_m_.push_back(knot_displacement_W_m_.back() +
                                     integrate((k - 1) * knot_step_s_, k * knot_step_s_));
  }
  const double knot_time = knot * knot_step_s_;
  if (!(t_s > knot_time)) return knot_displacement_W_m_[knot];
  if ((type_ == Type::kCircle || type_ == Type::kDeck) && knot_time >= config_.ramp_s) {
    // After the ramp a circle's speed u and yaw rate omega are constant: the arc from a to b
    // is u (b - a) sinc(omega (b - a) / 2) (cos, sin) of the heading at the midpoint, in
    // closed form (two trig calls instead of the quadrature's sixteen; equal to round-off).
    const double length = t_s - knot_time, half_turn = 0.5 * config_.yaw_rate_radps * length;
    const double sinc = std::abs(half_turn) < 1e-4 ? 1.0 - half_turn * half_turn / 6.0 : std::sin(half_turn) / half_turn;
    const double psi = heading(0.5 * (knot_time + t_s));
    const double chord = config_.speed_mps * length * sinc;
    return knot_displacement_W_m_[knot] + chord * Eigen::Vector2d(std::cos(psi), std::sin(psi));
  }
  return knot_displacement_W_m_[knot] + integrate(knot_time, t_s);
}

TargetState TargetMotion::at(double t_s) const {
  if (!(t_s >= 0.0) || !std::isfinite(t_s))
    throw std::invalid_argument("TargetMotion::at: time must be finite and >= 0, got " + std::to_string(t_s));
  const Jet t = Jet::time(t_s);
  const Jet u = speed(t), psi = heading(t), phi = roll(t), theta = pitch(t), z = heave(t);
  const Jet vx = u * cos(psi), vy = u * sin(psi);

  TargetState state;
  state.time_s = t_s;
  const Eigen::Vector2d xy = planarDisplacement(t_s);
  state.position_W_m = config_.initial_position_W_m + Eigen::Vector3d(xy.x(), xy.y(), z.value());
  state.velocity_W_mps = {vx.d[0], vy.d[0], z.d[1]};
  state.acceleration_W_mps2 = {vx.d[1], vy.d[1], z.d[2]};
  // Level motions: the same quaternion without the two identity factors (exact).
  state.q_WN = type_ == Type::kDeck ? quaternionFromYawPitchRoll(psi.value(), theta.value(), phi.value())
                                    : Eigen::Quaterniond(Eigen::AngleAxisd(psi.value(), Eigen::Vector3d::UnitZ()));

  // Body rate of R = Rz(psi) Ry(theta) Rx(phi), in N, as jets so that beta is exact.
  const Jet dphi = phi.derivative(), dtheta = theta.derivative(), dpsi = psi.derivative();
  // Only the deck rolls and pitches; sin(0) = 0 and cos(0) = 1 exactly, so skipping the
  // trig of the others changes nothing.
  const bool level = type_ != Type::kDeck;
  const Jet sin_phi = level ? Jet::constant(0.0) : sin(phi), cos_phi = level ? Jet::constant(1.0) : cos(phi);
  const Jet sin_theta = level ? Jet::constant(0.0) : sin(theta), cos_theta = level ? Jet::constant(1.0) : cos(theta);
  const Jet wx = dphi - sin_theta * dpsi;
  const Jet wy = cos_phi * dtheta + sin_phi * cos_theta * dpsi;
  const Jet wz = cos_phi * cos_theta * dpsi - sin_phi * dtheta;
  state.rate_N_radps = {wx.d[0], wy.d[0], wz.d[0]};
  state.angular_accel_N_radps2 = {wx.d[1], wy.d[1], wz.d[1]};
  return state;
}

}  // namespace coni::sim
