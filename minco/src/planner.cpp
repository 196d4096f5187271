#include "coni/minco/planner.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"
#include "coni/flatness/flatness.hpp"
#include "lbfgs.hpp"

namespace coni::minco {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kSlack = 1e-9;           // relative: round-off of a limit met exactly
constexpr double kMinimumDuration_s = 1e-3;
constexpr double kFeasibilityTolerance = 1e-5;  // sampled limits, relative (the stretch does the rest)

// ---------------------------------------------------------------------------------------------
// Limit kinds: one table for the optimiser's samples, the exact check and the messages.

enum Kind { kSpeed, kAccel, kHorizontalSpeed, kVerticalSpeed, kHorizontalAccel, kVerticalAccel, kThrustMax, kThrustMin, kTilt, kKinds };

struct KindInfo {
  const char* field;
  int order, axes;  // kinematic kinds: derivative order, axes (1 = x, 2 = y, 4 = z)
};

constexpr std::array<KindInfo, kKinds> kKindInfo = {{{"max_speed_mps", 1, 7},
                                                     {"max_accel_mps2", 2, 7},
                                                     {"max_horizontal_speed_mps", 1, 3},
                                                     {"max_vertical_speed_mps", 1, 4},
                                                     {"max_horizontal_accel_mps2", 2, 3},
                                                     {"max_vertical_accel_mps2", 2, 4},
                                                     {"thrust_max_mps2", 0, 0},
                                                     {"thrust_min_mps2", 0, 0},
                                                     {"max_rate_xy_radps", 0, 0}}};

double limitOf(const Limits& l, int kind) {
  switch (kind) {
    case kSpeed: return l.max_speed_mps;
    case kAccel: return l.max_accel_mps2;
    case kHorizontalSpeed: return l.max_horizontal_speed_mps;
    case kVerticalSpeed: return l.max_vertical_speed_mps;
    case kHorizontalAccel: return l.max_horizontal_accel_mps2;
    case kVerticalAccel: return l.max_vertical_accel_mps2;
    case kThrustMax: return l.thrust_max_mps2;
    case kThrustMin: return l.thrust_min_mps2;
    case kTilt: return l.max_tilt_rate_radps;
  }
  return 0.0;
}

const Extremum& extremumOf(const TrajectoryExtrema& e, int kind) {
  switch (kind) {
    case kSpeed: return e.speed_mps;
    case kAccel: return e.accel_mps2;
    case kHorizontalSpeed: return e.horizontal_speed_mps;
    case kVerticalSpeed: return e.vertical_speed_mps;
    case kHorizontalAccel: return e.horizontal_accel_mps2;
    case kVerticalAccel: return e.vertical_accel_mps2;
    case kThrustMax: return e.thrust_max_mps2;
    case kThrustMin: return e.thrust_min_mps2;
    default: return e.tilt_rate_radps;
  }
}

Eigen::Vector3d masked(const Eigen::Vector3d& v, int axes) {
  return {(axes & 1) ? v.x() : 0.0, (axes & 2) ? v.y() : 0.0, (axes & 4) ? v.z() : 0.0};
}

bool broken(int kind, double value, double limit) {
  if (limit <= 0.0) return false;
  return kind == kThrustMin ? value < limit * (1.0 - kSlack) : value > limit * (1.0 + kSlack);
}

std::string describe(int kind, const Extremum& extremum, double limit) {
  char text[200];
  std::snprintf(text, sizeof text, "limits.%s: %.4g at t = %.3f s %s %.4g", kKindInfo[kind].field, extremum.value,
                extremum.time_s, kind == kThrustMin ? "is below" : "exceeds", limit);
  return text;
}

// The exact extremum of one kind (only what a set limit needs).
Extremum exactExtremum(const Trajectory& trajectory, int kind, double limit) {
  if (kind <= kVerticalAccel) return maximumNorm(trajectory, kKindInfo[kind].order, kKindInfo[kind].axes);
  if (kind == kThrustMax) return thrustExtremum(trajectory, true);
  if (kind == kThrustMin) return thrustExtremum(trajectory, false);
  // The tilt rate: the exact predicate at the limit decides; the value reported is the
  // worst point's (Dinkelbach's maximum only when broken, for the message).
  const TiltExcess excess = tiltRateExcess(trajectory, limit);
  if (excess.excess <= 0.0) return {excess.tilt_rate_radps, excess.time_s};
  return maximumTiltRate(trajectory);
}

struct Violation {
  int kind = -1;
  Extremum extremum;
  double limit = 0.0;
};

// Every set limit broken by `trajectory`, exactly.
std::vector<Violation> violations(const Trajectory& trajectory, const Limits& limits) {
  std::vector<Violation> out;
  for (int kind = 0; kind < kKinds; ++kind) {
    const double limit = limitOf(limits, kind);
    if (limit <= 0.0) continue;
    const Extremum e = exactExtremum(trajectory, kind, limit);
    if (broken(kind, e.value, limit)) out.push_back({kind, e, limit});
  }
  return out;
}

// The time stretch that would meet a broken limit if the trajectory scaled exactly (as a lap
// or a rest-to-rest trajectory does): speeds fall by 1/k, accelerations by 1/k^2, jerk by 1/k^3.
double neededStretch(const Trajectory& trajectory, const Violation& v) {
  const double ratio = v.extremum.value / v.limit;
  const KindInfo& info = kKindInfo[v.kind];
  if (v.kind <= kVerticalAccel) return info.order == 1 ? ratio : std::sqrt(ratio);
  if (v.kind == kTilt) return std::cbrt(ratio);
  // Thrust: |s a - g| = limit for s = 1/k^2, at the worst point's acceleration a.
  const Eigen::Vector3d a = trajectory.evaluate(v.extremum.time_s, 2);
  const double A = a.squaredNorm(), B = 2.0 * kGravity_mps2 * a.z(), C = kGravity_mps2 * kGravity_mps2 - v.limit * v.limit;
  if (A <= 0.0) return 1.01;
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return 1.01;
  const double r1 = (-B - std::sqrt(disc)) / (2.0 * A), r2 = (-B + std::sqrt(disc)) / (2.0 * A);
  double s = -1.0;
  for (double r : {r2, r1})  // the largest root below 1 (T_max), the smallest above 0 (T_min)
    if (r > 0.0 && r < 1.0 && (v.kind == kThrustMax ? r > s : (s < 0.0 || r < s))) s = r;
  return s > 0.0 ? 1.0 / std::sqrt(s) : 1.01;
}

// ---------------------------------------------------------------------------------------------
// The smooth positive map of a free variable to a duration (GCOPTER's): C2, T(0) = 1.

double durationOf(double tau) { return tau > 0.0 ? (0.5 * tau + 1.0) * tau + 1.0 : 1.0 / ((0.5 * tau - 1.0) * tau + 1.0); }
double durationSlope(double tau) {
  if (tau > 0.0) return tau + 1.0;
  const double q = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (q * q);
}
double variableOf(double duration) {
  return duration >= 1.0 ? std::sqrt(2.0 * duration - 1.0) - 1.0 : 1.0 - std::sqrt(2.0 / duration - 1.0);
}

// ---------------------------------------------------------------------------------------------
// The augmented-Lagrangian objective in the free variables.

class Objective {
 public:
  explicit Objective(const PlanProblem& problem)
      : problem_(problem), pieces_(static_cast<int>(problem.waypoints.cols()) + 1), samples_(problem.samples_per_piece) {
    for (int kind = 0; kind < kKinds; ++kind) {
      const double limit = limitOf(problem.limits, kind);
      if (limit > 0.0) kinds_.push_back(kind), inverse_squared_.push_back(1.0 / (limit * limit));
    }
    sample_count_ = pieces_ * samples_ + 1;
    multipliers_.assign(static_cast<std::size_t>(sample_count_) * kinds_.size(), 0.0);
    values_.assign(multipliers_.size(), 0.0);
    dF_dc_.setZero(6 * pieces_, 3);
    dF_dT_.setZero(pieces_);
    durations_.resize(pieces_);
    waypoints_ = problem.waypoints;
  }

  int timeVariables() const { return problem_.time_mode == TimeMode::kFixed ? 0 : pieces_; }
  int size() const { return timeVariables() + (problem_.free_waypoints ? 3 * (pieces_ - 1) : 0); }
  bool constrained() const { return !kinds_.empty(); }
  double penalty() const { return penalty_; }
  void setPenalty(double rho) { penalty_ = rho; }
  std::vector<double>& multipliers() { return multipliers_; }
  const std::vector<double>& values() const { return values_; }
  int evaluations() const { return evaluations_; }
  int extraSamples() const { return static_cast<int>(extra_.size()); }
  // More samples (piece, fraction of its duration), where the exact check found a limit broken
  // between the regular ones; their multipliers start at 0.
  void addSample(int piece, double fraction) {
    extra_.emplace_back(piece, fraction);
    multipliers_.resize(multipliers_.size() + kinds_.size(), 0.0);
    values_.resize(multipliers_.size(), 0.0);
  }

  Eigen::VectorXd initialPoint(const Eigen::VectorXd& durations) const {
    Eigen::VectorXd z(size());
    if (problem_.time_mode == TimeMode::kOptimise)
      for (int i = 0; i < pieces_; ++i) z(i) = variableOf(std::max(durations(i) - kMinimumDuration_s, 1e-6));
    if (problem_.time_mode == TimeMode::kTotal)
      for (int i = 0; i < pieces_; ++i) z(i) = variableOf(durations(i) / durations.mean());
    // Free waypoints as offsets in units of their radius, q = q0 + r w, |w| <= 1: one scale
    // for every variable.
    if (problem_.free_waypoints) z.tail(3 * (pieces_ - 1)).setZero();
    return z;
  }

  // The durations and waypoints a point stands for.
  void unpack(const Eigen::VectorXd& z, Eigen::VectorXd& durations, Eigen::Matrix3Xd& waypoints) const {
    durations.resize(pieces_);
    if (problem_.time_mode == TimeMode::kFixed) durations = problem_.durations;
    if (problem_.time_mode == TimeMode::kOptimise)
      for (int i = 0; i < pieces_; ++i) durations(i) = kMinimumDuration_s + durationOf(z(i));
    if (problem_.time_mode == TimeMode::kTotal) {
      double sum = 0.0;
      for (int i = 0; i < pieces_; ++i) sum += (durations(i) = durationOf(z(i)));
      durations *= problem_.total_duration_s / sum;
    }
    waypoints = problem_.waypoints;
    if (problem_.free_waypoints)
      waypoints += problem_.free_radius_m * Eigen::Map<const Eigen::Matrix3Xd>(z.data() + timeVariables(), 3, pieces_ - 1);
  }

  void solveMinco(MinimumJerk& minco, const Eigen::VectorXd& durations, const Eigen::Matrix3Xd& waypoints) const {
    if (problem_.periodic) minco.solvePeriodic(problem_.head.position, waypoints, durations);
    else minco.solve(problem_.head, problem_.tail, waypoints, durations);
  }

  // The objective (energy [+ rho T] + augmented-Lagrangian terms) and its gradient.
  double evaluate(const Eigen::VectorXd& z, Eigen::VectorXd& gradient) {
    ++evaluations_;
    unpack(z, durations_, waypoints_);
    if (!durations_.allFinite() || durations_.maxCoeff() > 1e6) return INFINITY;
    solveMinco(minco_, durations_, waypoints_);
    const bool optimise = problem_.time_mode == TimeMode::kOptimise;
    double value = minco_.energy() + (optimise ? problem_.rho * durations_.sum() : 0.0);
    minco_.energyGradient(energy_gradient_);
    Eigen::VectorXd& dT = energy_gradient_.durations;
    if (optimise) dT.array() += problem_.rho;
    value += sampledTerms();
    if (any_active_) {
      minco_.propagate(dF_dc_, dF_dT_, penalty_gradient_);
      dT += penalty_gradient_.durations;
      energy_gradient_.waypoints += penalty_gradient_.waypoints;
    }
    // Chain rule to the free variables.
    gradient.resize(size());
    if (optimise)
      for (int i = 0; i < pieces_; ++i) gradient(i) = dT(i) * durationSlope(z(i));
    if (problem_.time_mode == TimeMode::kTotal) {
      double sum = 0.0;
      for (int i = 0; i < pieces_; ++i) sum += durationOf(z(i));
      const double mean_gradient = dT.dot(durations_) / problem_.total_duration_s;
      for (int i = 0; i < pieces_; ++i)
        gradient(i) = problem_.total_duration_s * durationSlope(z(i)) / sum * (dT(i) - mean_gradient);
    }
    if (problem_.free_waypoints) {
      gradient.tail(3 * (pieces_ - 1)) =
          problem_.free_radius_m * Eigen::Map<const Eigen::VectorXd>(energy_gradient_.waypoints.data(), 3 * (pieces_ - 1));
      value += waypointTerms(z, gradient);
    }
    return std::isfinite(value) && gradient.allFinite() ? value : INFINITY;
  }

  // The largest violation of the sampled limits (and the free waypoints' balls) and of
  // complementarity, relative.
  double violation() const {
    double worst = 0.0;
    for (std::size_t k = 0; k < values_.size(); ++k)
      worst = std::max(worst, std::abs(std::min(-values_[k], multipliers_[k] / penalty_)));
    for (std::size_t k = 0; k < ball_values_.size(); ++k)
      worst = std::max(worst, std::abs(std::min(-ball_values_[k], ball_multipliers_[k] / penalty_)));
    return worst;
  }
  void updateMultipliers() {
    for (std::size_t k = 0; k < multipliers_.size(); ++k) multipliers_[k] = std::max(0.0, multipliers_[k] + penalty_ * values_[k]);
    for (std::size_t k = 0; k < ball_multipliers_.size(); ++k)
      ball_multipliers_[k] = std::max(0.0, ball_multipliers_[k] + penalty_ * ball_values_[k]);
  }
  bool constrainedAtAll() const { return !kinds_.empty() || problem_.free_waypoints; }
  double maxSampledViolation() const {
    double worst = 0.0;
    for (double g : values_) worst = std::max(worst, g);
    return worst;
  }

 private:
  // Each free waypoint stays within free_radius_m of where it was given: |w|^2 <= 1, a term of
  // the augmented Lagrangian like the limits (its gradient added to `gradient`).
  double waypointTerms(const Eigen::VectorXd& z, Eigen::VectorXd& gradient) {
    const int count = pieces_ - 1;
    ball_values_.resize(count, 0.0);
    ball_multipliers_.resize(count, 0.0);
    const double rho = penalty_;
    double total = 0.0;
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d d = z.segment<3>(timeVariables() + 3 * i);
      const double g = d.squaredNorm() - 1.0, lambda = ball_multipliers_[i], shifted = g + lambda / rho;
      ball_values_[i] = g;
      if (!(shifted > 0.0)) {
        total -= 0.5 * lambda * lambda / rho;
        continue;
      }
      total += 0.5 * rho * (shifted * shifted - (lambda / rho) * (lambda / rho));
      gradient.segment<3>(timeVariables() + 3 * i) += rho * shifted * 2.0 * d;
    }
    return total;
  }

  // The sampled limits' terms, their partials into dF_dc_ and dF_dT_, and values_.
  double sampledTerms() {
    any_active_ = false;
    if (kinds_.empty()) return 0.0;
    dF_dc_.setZero();
    dF_dT_.setZero();
    double total = 0.0;
    const int K = samples_;
    std::size_t index = 0;
    for (int i = 0; i < pieces_; ++i) {
      const Eigen::Matrix<double, 6, 3> c = minco_.coefficients().middleRows<6>(6 * i);
      for (int s = (i == 0 ? 0 : 1); s <= K; ++s) total += sampleTerms(i, c, static_cast<double>(s) / K, index);
    }
    for (const auto& [piece, fraction] : extra_)
      total += sampleTerms(piece, minco_.coefficients().middleRows<6>(6 * piece), fraction, index);
    return total;
  }

  // One sample at `fraction` of piece i: its terms, partials and values (from values_[index]).
  double sampleTerms(int i, const Eigen::Matrix<double, 6, 3>& c, double fraction, std::size_t& index) {
    const int kinds = static_cast<int>(kinds_.size());
    const double rho = penalty_;
    const double T = durations_(i), tau = fraction * T;
    double total = 0.0;
    Eigen::Vector3d v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero(), j = Eigen::Vector3d::Zero(), snap = Eigen::Vector3d::Zero();
    for (int n = 5; n >= 1; --n) {
      v = v * tau + n * c.row(n).transpose();
      if (n >= 2) a = a * tau + (n * (n - 1)) * c.row(n).transpose();
      if (n >= 3) j = j * tau + (n * (n - 1) * (n - 2)) * c.row(n).transpose();
      if (n >= 4) snap = snap * tau + (n * (n - 1) * (n - 2) * (n - 3)) * c.row(n).transpose();
    }
    // Values first (cheap); gradients only where a term is active.
    const Eigen::Vector3d f(a.x(), a.y(), a.z() + kGravity_mps2);
    const double f2 = f.squaredNorm();
    const double tilt2 = j.cross(f).squaredNorm() / (f2 * f2);
    Eigen::Vector3d gv = Eigen::Vector3d::Zero(), ga = Eigen::Vector3d::Zero(), gj = Eigen::Vector3d::Zero();
    bool active = false, have_map = false;
    flatness::TiltRateMap map;
    for (int q = 0; q < kinds; ++q, ++index) {
      const int kind = kinds_[q];
      const double inv2 = inverse_squared_[q];
      double g;
      if (kind <= kVerticalAccel) {
        const KindInfo& info = kKindInfo[kind];
        g = masked(info.order == 1 ? v : a, info.axes).squaredNorm() * inv2 - 1.0;
      } else {
        g = kind == kThrustMax ? f2 * inv2 - 1.0 : kind == kThrustMin ? 1.0 - f2 * inv2 : tilt2 * inv2 - 1.0;
      }
      values_[index] = g;
      const double lambda = multipliers_[index];
      const double shifted = g + lambda / rho;
      if (!(shifted > 0.0)) {
        total -= 0.5 * lambda * lambda / rho;
        continue;
      }
      total += 0.5 * rho * (shifted * shifted - (lambda / rho) * (lambda / rho));
      const double mu = rho * shifted * inv2;
      active = true;
      if (kind <= kVerticalAccel) {
        const KindInfo& info = kKindInfo[kind];
        (info.order == 1 ? gv : ga) += 2.0 * mu * masked(info.order == 1 ? v : a, info.axes);
        continue;
      }
      // Thrust and tilt rate: through the flatness map's gradients.
      if (!have_map) map = flatness::thrustAndTiltRate(a, j), have_map = true;
      if (kind == kThrustMax) ga += mu * map.dthrust_squared_da;
      else if (kind == kThrustMin) ga -= mu * map.dthrust_squared_da;
      else ga += mu * map.dtilt_rate_squared_da, gj += mu * map.dtilt_rate_squared_dj;
    }
    if (!active) return total;
    any_active_ = true;
    // Into the coefficients (d/dc_n of v, a, j at tau) and the duration (the sample moves with it).
    const double P[5] = {1.0, tau, tau * tau, tau * tau * tau, tau * tau * tau * tau};
    for (int n = 1; n < 6; ++n) {
      Eigen::Vector3d row = (n * P[n - 1]) * gv;
      if (n >= 2) row += (n * (n - 1) * P[n - 2]) * ga;
      if (n >= 3) row += (n * (n - 1) * (n - 2) * P[n - 3]) * gj;
      dF_dc_.row(6 * i + n) += row.transpose();
    }
    dF_dT_(i) += fraction * (gv.dot(a) + ga.dot(j) + gj.dot(snap));
    return total;
  }

  const PlanProblem& problem_;
  int pieces_, samples_, sample_count_ = 0;
  std::vector<int> kinds_;
  std::vector<std::pair<int, double>> extra_;
  std::vector<double> inverse_squared_, multipliers_, values_, ball_multipliers_, ball_values_;
  double penalty_ = 1.0;
  bool any_active_ = false;
  int evaluations_ = 0;
  MinimumJerk minco_;
  MinimumJerk::Gradient energy_gradient_, penalty_gradient_;
  Eigen::MatrixX3d dF_dc_;
  Eigen::VectorXd dF_dT_, durations_;
  Eigen::Matrix3Xd waypoints_;
};

// ---------------------------------------------------------------------------------------------

void requireBoundaryWithinLimits(const BoundaryState& state, const char* which, const Limits& limits) {
  for (int kind = 0; kind <= kVerticalAccel; ++kind) {
    const double limit = limitOf(limits, kind);
    const double value = masked(kKindInfo[kind].order == 1 ? state.velocity : state.acceleration, kKindInfo[kind].axes).norm();
    if (limit > 0.0 && value > limit * (1.0 + kSlack))
      throw InputError(std::string("limits.") + kKindInfo[kind].field + ": " + formatNumber(limit) + " is below the " + which +
                       "'s " + formatNumber(value) + ": no trajectory can start or end there");
  }
  const double thrust = (state.acceleration - gravity_W()).norm();
  if (limits.thrust_max_mps2 > 0.0 && thrust > limits.thrust_max_mps2 * (1.0 + kSlack))
    throw InputError("limits.thrust_max_mps2: " + formatNumber(limits.thrust_max_mps2) + " is below the " + which +
                     "'s thrust " + formatNumber(thrust));
  if (limits.thrust_min_mps2 > 0.0 && thrust < limits.thrust_min_mps2 * (1.0 - kSlack))
    throw InputError("limits.thrust_min_mps2: " + formatNumber(limits.thrust_min_mps2) + " is above the " + which +
                     "'s thrust " + formatNumber(thrust));
}

void validate(const PlanProblem& problem) {
  const int pieces = static_cast<int>(problem.waypoints.cols()) + 1;
  if (pieces > kMaxPieces)
    throw InputError("waypoints: " + std::to_string(pieces - 1) + " waypoints exceed the budget of " +
                     std::to_string(kMaxPieces - 1) + " (" + std::to_string(kMaxPieces) + " pieces)");
  if (problem.periodic && pieces < 2) throw InputError("waypoints: a periodic trajectory needs at least one waypoint");
  if (!problem.waypoints.allFinite() || !problem.head.position.allFinite() || !problem.head.velocity.allFinite() ||
      !problem.head.acceleration.allFinite() || !problem.tail.position.allFinite() || !problem.tail.velocity.allFinite() ||
      !problem.tail.acceleration.allFinite())
    throw InputError("waypoints, start, goal: every value must be finite");
  if (problem.free_waypoints && !(problem.free_radius_m > 0.0 && problem.free_radius_m <= 100.0))
    throw InputError("free_waypoints_radius_m: must be in (0, 100], got " + formatNumber(problem.free_radius_m));
  if (problem.free_waypoints) {  // free waypoints must not be able to meet (a piece of zero length)
    for (int i = 0; i < pieces; ++i) {
      const Eigen::Vector3d a = i == 0 ? problem.head.position : problem.waypoints.col(i - 1);
      const Eigen::Vector3d b = i == pieces - 1 ? (problem.periodic ? problem.head.position : problem.tail.position) : problem.waypoints.col(i);
      const double room = (b - a).norm() / ((i == 0 || i == pieces - 1) ? 1.0 : 2.0);
      if (!(problem.free_radius_m < room))
        throw InputError("free_waypoints_radius_m: " + formatNumber(problem.free_radius_m) + " m lets the ends of piece " +
                         std::to_string(i) + " (" + formatNumber(std::round((b - a).norm() * 1000.0) / 1000.0) +
                         " m apart) meet: use less than " + formatNumber(std::floor(room * 1000.0) / 1000.0) + " m");
    }
  }
  if (problem.samples_per_piece < 2 || problem.samples_per_piece > 64)
    throw InputError("samples_per_piece: must be in [2, 64], got " + std::to_string(problem.samples_per_piece));
  if (problem.time_mode == TimeMode::kFixed) {
    if (problem.durations.size() != pieces)
      throw InputError("time.durations_s: " + std::to_string(problem.durations.size()) + " durations for " +
                       std::to_string(pieces) + " pieces (waypoints + 1)");
    for (int i = 0; i < pieces; ++i)
      if (!(problem.durations(i) > 0.0) || !(problem.durations(i) <= kMaxDuration_s))
        throw InputError("time.durations_s[" + std::to_string(i) + "]: must be in (0, " + formatNumber(kMaxDuration_s) +
                         "], got " + formatNumber(problem.durations(i)));
    if (!(problem.durations.sum() <= kMaxDuration_s))
      throw InputError("time.durations_s: their sum " + formatNumber(problem.durations.sum()) + " s exceeds the budget of " +
                       formatNumber(kMaxDuration_s) + " s");
  }
  if (problem.time_mode == TimeMode::kTotal && !(problem.total_duration_s > 0.0 && problem.total_duration_s <= kMaxDuration_s))
    throw InputError("time.total_s: must be in (0, " + formatNumber(kMaxDuration_s) + "], got " +
                     formatNumber(problem.total_duration_s));
  if (!(problem.rho > 0.0 && std::isfinite(problem.rho))) throw InputError("time.rho: must be > 0, got " + formatNumber(problem.rho));
  for (int kind = 0; kind < kKinds; ++kind)
    if (!(limitOf(problem.limits, kind) >= 0.0) || !std::isfinite(limitOf(problem.limits, kind)))
      throw InputError(std::string("limits.") + kKindInfo[kind].field + ": must be >= 0, got " +
                       formatNumber(limitOf(problem.limits, kind)));
  const Limits& l = problem.limits;
  if (l.thrust_max_mps2 > 0.0 && !(l.thrust_max_mps2 > kGravity_mps2))
    throw InputError("limits.thrust_max_mps2: must exceed gravity (9.81) to hover, got " + formatNumber(l.thrust_max_mps2));
  if (l.thrust_min_mps2 > 0.0 && !(l.thrust_min_mps2 < kGravity_mps2))
    throw InputError("limits.thrust_min_mps2: must be below gravity (9.81) to hover, got " + formatNumber(l.thrust_min_mps2));
  if (!problem.periodic) {
    requireBoundaryWithinLimits(problem.head, "start", l);
    requireBoundaryWithinLimits(problem.tail, "goal", l);
  }
  // A path the speed limit cannot cover within the budget: refused before any work.
  if (l.max_speed_mps > 0.0) {
    double length = 0.0;
    Eigen::Vector3d previous = problem.head.position;
    for (int i = 0; i < problem.waypoints.cols(); ++i) length += (problem.waypoints.col(i) - previous).norm(), previous = problem.waypoints.col(i);
    length += ((problem.periodic ? problem.head.position : problem.tail.position) - previous).norm();
    if (length / l.max_speed_mps > kMaxDuration_s)
      throw InputError("limits.max_speed_mps: " + formatNumber(l.max_speed_mps) + " m/s over the " + formatNumber(std::round(length)) +
                       " m path needs more than the budget of " + formatNumber(kMaxDuration_s) + " s");
  }
}

// Initial durations: each leg at half the speed limit (1 m/s without one), at least 0.5 s.
Eigen::VectorXd initialDurations(const PlanProblem& problem) {
  const int pieces = static_cast<int>(problem.waypoints.cols()) + 1;
  Eigen::Matrix3Xd points(3, pieces + 1);
  points.col(0) = problem.head.position;
  points.middleCols(1, pieces - 1) = problem.waypoints;
  points.col(pieces) = problem.periodic ? problem.head.position : problem.tail.position;
  const Limits& limits = problem.limits;
  const double cruise = limits.max_speed_mps > 0.0 ? 0.5 * limits.max_speed_mps : 1.0;
  const double accel = limits.max_accel_mps2 > 0.0 ? 0.5 * limits.max_accel_mps2 : 2.0;
  Eigen::VectorXd durations(pieces);
  for (int i = 0; i < pieces; ++i) {
    const double distance = (points.col(i + 1) - points.col(i)).norm();
    durations(i) = std::max({0.5, distance / cruise, std::sqrt(4.0 * distance / accel)});
  }
  if (problem.time_mode == TimeMode::kFixed) durations = problem.durations;
  if (problem.time_mode == TimeMode::kTotal) durations *= problem.total_duration_s / durations.sum();
  return durations;
}

void solveWith(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, const Eigen::VectorXd& durations) {
  if (problem.periodic) minco.solvePeriodic(problem.head.position, waypoints, durations);
  else minco.solve(problem.head, problem.tail, waypoints, durations);
}

void stretch(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, double factor) {
  const Eigen::VectorXd durations = minco.durations() * factor;
  solveWith(minco, problem, waypoints, durations);
}

// Uniform stretching until no limit is broken. Returns false if it could not (rounds or budget).
bool stretchUntilFeasible(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, PlanInfo& info,
                          std::vector<Violation>& remaining) {
  for (int round = 0; round < 60; ++round) {
    if (round > 0) remaining = violations(minco.trajectory(), problem.limits);  // round 0: the caller's
    if (remaining.empty()) return true;
    double factor = 1.0;
    for (const Violation& v : remaining) factor = std::max(factor, neededStretch(minco.trajectory(), v));
    // Just past what the exact ratios ask, and at least a little more each round (a trajectory
    // with fixed moving ends does not scale exactly).
    factor = std::max(factor, 1.0) * (1.0 + 1e-7 * std::pow(4.0, round));
    if (minco.durations().sum() * factor > kMaxDuration_s) return false;
    stretch(minco, problem, waypoints, factor);
    info.stretch_factor *= factor;
    ++info.stretch_rounds;
    if (problem.progress) problem.progress({"stretching", round + 1, 0.0, remaining.front().extremum.value / remaining.front().limit - 1.0});
  }
  remaining = violations(minco.trajectory(), problem.limits);
  return remaining.empty();
}

struct Optimised {
  Eigen::VectorXd durations;
  Eigen::Matrix3Xd waypoints;
  PlanInfo info;
  std::vector<Violation> remaining;  // what the exact check still finds broken
};

Optimised optimise(const PlanProblem& problem, const Clock::time_point& started) {
  Optimised out;
  Objective objective(problem);
  Eigen::VectorXd z = objective.initialPoint(initialDurations(problem));
  Eigen::VectorXd scratch;
  const double f0 = objective.evaluate(z, scratch);
  objective.setPenalty(std::max(1.0, std::isfinite(f0) ? std::abs(f0) : 1.0));
  int iterations = 0, outer = 0;
  bool converged = false;
  std::string message;
  double previous_violation = INFINITY;
  const LbfgsCost cost = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) { return objective.evaluate(x, g); };
  LbfgsProgress report;
  if (problem.progress)
    report = [&](int inner) {
      if ((iterations + inner) % 10 == 0)
        problem.progress({"optimising", iterations + inner,
                          std::chrono::duration<double>(Clock::now() - started).count(), objective.maxSampledViolation()});
    };
  LbfgsSettings settings;
  LbfgsWorkspace workspace;
  // Augmented-Lagrangian rounds until the sampled limits are met and the iterate is stationary.
  auto solve = [&] {
    converged = false;
    for (int round = 0; round < 40; ++round, ++outer) {
      settings.max_iterations = problem.max_iterations - iterations;
      const LbfgsInfo inner = lbfgsMinimise(cost, z, settings, workspace, report);
      const bool inner_converged = lbfgsConverged(inner.status);
      const std::string inner_message = lbfgsStatusMessage(inner.status);
      iterations += inner.iterations;
      objective.evaluate(z, scratch);  // the constraint values at the accepted point
      const double violation = objective.violation();
      if (!objective.constrainedAtAll()) {
        converged = inner_converged;
        message = inner_message;
        return;
      }
      if (inner_converged && violation <= kFeasibilityTolerance) {
        converged = true;
        message = inner_message + "; sampled limits met";
        return;
      }
      if (iterations >= problem.max_iterations || (!inner_converged && inner.iterations == 0)) {
        char text[160];
        if (violation > kFeasibilityTolerance)
          std::snprintf(text, sizeof text, "%s after %d iterations; sampled limits off by %.3g (relative)", inner_message.c_str(),
                        iterations, violation);
        else
          std::snprintf(text, sizeof text, "%s after %d iterations", inner_message.c_str(), iterations);
        message = text;
        return;
      }
      // Multiplier update, and a larger penalty when the violation did not shrink enough.
      objective.updateMultipliers();
      if (violation > 0.25 * previous_violation) objective.setPenalty(std::min(objective.penalty() * 10.0, 1e14));
      previous_violation = violation;
      message = "augmented Lagrangian rounds exhausted; sampled limits off by " + formatNumber(violation);
    }
  };
  // Where the exact check finds a limit broken between the samples, sample there too and
  // solve again (warm), so that the stretch after the optimiser stays small.
  MinimumJerk minco;
  for (int refinement = 0;; ++refinement) {
    solve();
    objective.unpack(z, out.durations, out.waypoints);
    if (problem.free_waypoints)  // the ball exactly, not to the optimiser's tolerance
      for (int i = 0; i < out.waypoints.cols(); ++i) {
        const Eigen::Vector3d d = out.waypoints.col(i) - problem.waypoints.col(i);
        if (d.norm() > problem.free_radius_m) out.waypoints.col(i) = problem.waypoints.col(i) + problem.free_radius_m / d.norm() * d;
      }
    solveWith(minco, problem, out.waypoints, out.durations);
    out.remaining = violations(minco.trajectory(), problem.limits);
    const Trajectory trajectory = minco.trajectory();
    std::vector<const Violation*> worth;  // those a stretch of more than 0.1 % would fix
    for (const Violation& v : out.remaining)
      if (neededStretch(trajectory, v) > 1.001) worth.push_back(&v);
    if (worth.empty() || !converged || refinement >= 3 ||
        objective.extraSamples() + static_cast<int>(worth.size()) > 4 * (problem.waypoints.cols() + 1))
      break;
    for (const Violation* violation : worth) {
      const Violation& v = *violation;
      const int piece = trajectory.pieceAt(v.extremum.time_s);
      const double T = trajectory.durations()[piece];
      objective.addSample(piece, std::clamp((v.extremum.time_s - trajectory.pieceStart(piece)) / T, 0.0, 1.0));
    }
    previous_violation = INFINITY;
  }
  out.info.status = converged ? PlanStatus::kConverged : PlanStatus::kNotConverged;
  out.info.solver_message = message;
  out.info.iterations = iterations;
  out.info.outer_iterations = outer + 1;
  out.info.evaluations = objective.evaluations();
  return out;
}

void finish(PlanResult& result, const MinimumJerk& minco, const PlanProblem& problem) {
  result.trajectory = minco.trajectory();
  result.info.extrema = trajectoryExtrema(result.trajectory);
  result.info.energy = minco.energy();
  result.head = minco.joint(0);
  result.tail = minco.joint(minco.pieces());
  result.info.binding.clear();
  for (int kind = 0; kind < kKinds; ++kind) {
    const double limit = limitOf(problem.limits, kind);
    if (limit <= 0.0) continue;
    const Extremum& e = extremumOf(result.info.extrema, kind);
    const bool binds = kind == kThrustMin ? e.value <= limit * (1.0 + 1e-3) : e.value >= limit * (1.0 - 1e-3);
    if (binds) result.info.binding.push_back({kKindInfo[kind].field, e.value, limit, e.time_s});
  }
}

// The shortest feasible duration, for the message of a fixed or total time that is too short.
double shortestFeasibleDuration(const PlanProblem& problem, const Eigen::VectorXd& durations, const Eigen::Matrix3Xd& waypoints) {
  MinimumJerk minco;
  if (problem.time_mode == TimeMode::kFixed) {
    // With the given proportions: the least uniform stretch that meets every limit.
    auto feasible = [&](double k) {
      solveWith(minco, problem, waypoints, durations * k);
      return violations(minco.trajectory(), problem.limits).empty();
    };
    double high = 1.0;
    while (!feasible(high)) {
      high *= 1.5;
      if (durations.sum() * high > kMaxDuration_s) return INFINITY;
    }
    double low = high / 1.5;
    for (int i = 0; i < 40 && high - low > 1e-6 * high; ++i) (feasible(0.5 * (low + high)) ? high : low) = 0.5 * (low + high);
    return durations.sum() * high;
  }
  // Total: the fastest the limits allow, as an optimisation dominated by time.
  PlanProblem fastest = problem;
  fastest.time_mode = TimeMode::kOptimise;
  fastest.rho = 1e4;
  fastest.progress = nullptr;
  try {
    return planTrajectory(fastest).trajectory.duration();
  } catch (const InputError&) {
    return INFINITY;
  }
}

}  // namespace

const char* planStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kConverged: return "converged";
    case PlanStatus::kNotConverged: return "not-converged";
    case PlanStatus::kNothingToSolve: return "nothing-to-solve";
  }
  return "unknown";
}

std::string firstViolation(const TrajectoryExtrema& extrema, const Limits& limits) {
  for (int kind = 0; kind < kKinds; ++kind) {
    const double limit = limitOf(limits, kind);
    const Extremum& e = extremumOf(extrema, kind);
    if (broken(kind, e.value, limit)) return describe(kind, e, limit);
  }
  return "";
}

PlanResult stretchPlan(const PlanProblem& problem, const PlanResult& plan, double factor) {
  PlanResult result = plan;
  MinimumJerk minco;
  const Eigen::VectorXd durations =
      Eigen::Map<const Eigen::VectorXd>(plan.trajectory.durations().data(), plan.trajectory.pieces()) * factor;
  if (!(durations.sum() <= kMaxDuration_s))
    throw InputError("the trajectory would last " + formatNumber(durations.sum()) + " s, above the budget of " +
                     formatNumber(kMaxDuration_s) + " s");
  solveWith(minco, problem, plan.waypoints, durations);
  result.info.stretch_factor *= factor;
  ++result.info.stretch_rounds;
  std::vector<Violation> remaining = violations(minco.trajectory(), problem.limits);
  if (!stretchUntilFeasible(minco, problem, plan.waypoints, result.info, remaining)) {
    if (remaining.empty())
      throw InputError("the limits need a trajectory longer than the budget of " + formatNumber(kMaxDuration_s) + " s");
    throw InputError(describe(remaining.front().kind, remaining.front().extremum, remaining.front().limit) +
                     ": stretching the durations did not meet the limit");
  }
  finish(result, minco, problem);
  return result;
}

PlanResult planTrajectory(const PlanProblem& problem) {
  const auto started = Clock::now();
  validate(problem);
  PlanResult result;
  const bool anything_free = problem.time_mode != TimeMode::kFixed || problem.free_waypoints;
  Eigen::VectorXd durations = initialDurations(problem);
  result.waypoints = problem.waypoints;
  MinimumJerk minco;
  std::vector<Violation> remaining;
  if (anything_free) {
    Optimised optimised = optimise(problem, started);
    durations = optimised.durations;
    result.waypoints = optimised.waypoints;
    result.info = optimised.info;
    remaining = std::move(optimised.remaining);
    solveWith(minco, problem, result.waypoints, durations);
  } else {
    result.info.status = PlanStatus::kNothingToSolve;
    solveWith(minco, problem, result.waypoints, durations);
    remaining = violations(minco.trajectory(), problem.limits);
  }

  if (!remaining.empty()) {
    if (problem.time_mode != TimeMode::kOptimise) {
      const Violation& v = remaining.front();
      const double shortest = shortestFeasibleDuration(problem, durations, result.waypoints);
      std::string text = describe(v.kind, v.extremum, v.limit) +
                         (problem.time_mode == TimeMode::kFixed ? " with the fixed durations" : " within time.total_s");
      if (std::isfinite(shortest))
        text += ": the shortest feasible " + std::string(problem.time_mode == TimeMode::kFixed ? "total of these durations (scaled alike)"
                                                                                               : "total time") +
                " is about " + formatNumber(std::ceil(shortest * 1000.0) / 1000.0) + " s";
      else
        text += ": no feasible duration within the budget of " + formatNumber(kMaxDuration_s) + " s";
      throw InputError(text);
    }
    if (!stretchUntilFeasible(minco, problem, result.waypoints, result.info, remaining)) {
      if (remaining.empty())
        throw InputError("the limits need a trajectory longer than the budget of " + formatNumber(kMaxDuration_s) + " s");
      const Violation& v = remaining.front();
      throw InputError(describe(v.kind, v.extremum, v.limit) + ": stretching the durations did not meet the limit");
    }
  }
  if (!(minco.durations().sum() <= kMaxDuration_s))
    throw InputError("the trajectory would last " + formatNumber(minco.durations().sum()) + " s, above the budget of " +
                     formatNumber(kMaxDuration_s) + " s (limits too tight, or time.rho too small)");
  finish(result, minco, problem);
  result.info.solve_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace coni::minco
