#include "objective.hpp"

#include <algorithm>
#include <cmath>

#include "coni/common/physics.hpp"
#include "coni/flatness/flatness.hpp"
#include "limit_kinds.hpp"

namespace coni::minco {

namespace {

// A floor under every duration (kOptimise): the map alone reaches 0 as tau -> -infinity,
// where MINCO's system is singular.
constexpr double kMinimumPieceDuration_s = 1e-3;
// The inverse map needs a positive duration above the minimum.
constexpr double kSmallestMappedDuration_s = 1e-6;
// A trial point with a piece this long is outside the domain (the budget is 3600 s in all):
// the line search's doubling can reach it, and MINCO's solve there keeps no digits.
constexpr double kLongestPieceDuration_s = 1e6;

// The smooth positive map of a free variable to a duration (GCOPTER's): C2, T(0) = 1,
// quadratic growth for tau > 0, 1/quadratic decay towards 0 for tau < 0.
double durationOf(double tau) { return tau > 0.0 ? (0.5 * tau + 1.0) * tau + 1.0 : 1.0 / ((0.5 * tau - 1.0) * tau + 1.0); }
double durationSlope(double tau) {
  if (tau > 0.0) return tau + 1.0;
  const double q = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (q * q);
}
double variableOf(double duration) {
  return duration >= 1.0 ? std::sqrt(2.0 * duration - 1.0) - 1.0 : 1.0 - std::sqrt(2.0 / duration - 1.0);
}

// The PHR term of a constraint g <= 0 with multiplier lambda under penalty rho:
// rho/2 (max(0, g + lambda/rho)^2 - (lambda/rho)^2). Its gradient is rho * shifted * dg where active.
struct PhrTerm {
  double value, shifted;
  bool active;
};
PhrTerm phrTerm(double g, double lambda, double rho) {
  const double shifted = g + lambda / rho;
  if (!(shifted > 0.0)) return {-(0.5 * lambda * lambda / rho), shifted, false};
  return {0.5 * rho * (shifted * shifted - (lambda / rho) * (lambda / rho)), shifted, true};
}

// Of constraints g <= 0 with multipliers lambda: the largest violation of g <= 0 or of
// complementarity (lambda g = 0), and the multiplier update.
double worstViolation(const std::vector<double>& g, const std::vector<double>& lambda, double rho, double worst) {
  for (std::size_t k = 0; k < g.size(); ++k) worst = std::max(worst, std::abs(std::min(-g[k], lambda[k] / rho)));
  return worst;
}
void updatePhrMultipliers(std::vector<double>& lambda, const std::vector<double>& g, double rho) {
  for (std::size_t k = 0; k < lambda.size(); ++k) lambda[k] = std::max(0.0, lambda[k] + rho * g[k]);
}

}  // namespace

void solveMinco(MinimumJerk& minco, const PlanProblem& problem, const Eigen::Matrix3Xd& waypoints, const Eigen::VectorXd& durations) {
  if (problem.periodic) minco.solvePeriodic(problem.head.position, waypoints, durations);
  else minco.solve(problem.head, problem.tail, waypoints, durations);
}

PlanObjective::PlanObjective(const PlanProblem& problem)
    : problem_(problem), pieces_(static_cast<int>(problem.waypoints.cols()) + 1), samples_(problem.samples_per_piece) {
  for (int kind = 0; kind < kLimitKinds; ++kind) {
    const double limit = limitOf(problem.limits, kind);
    if (limit > 0.0) kinds_.push_back(kind), inverse_squared_.push_back(1.0 / (limit * limit));
  }
  const std::size_t samples = static_cast<std::size_t>(pieces_) * samples_ + 1;
  multipliers_.assign(samples * kinds_.size(), 0.0);
  values_.assign(multipliers_.size(), 0.0);
  dF_dc_.setZero(6 * pieces_, 3);
  dF_dT_.setZero(pieces_);
  durations_.resize(pieces_);
  waypoints_ = problem.waypoints;
}

void PlanObjective::addSample(int piece, double fraction) {
  extra_.emplace_back(piece, fraction);
  multipliers_.resize(multipliers_.size() + kinds_.size(), 0.0);
  values_.resize(multipliers_.size(), 0.0);
}

Eigen::VectorXd PlanObjective::initialPoint(const Eigen::VectorXd& durations) const {
  Eigen::VectorXd z(size());
  if (problem_.time_mode == TimeMode::kOptimise)
    for (int i = 0; i < pieces_; ++i) z(i) = variableOf(std::max(durations(i) - kMinimumPieceDuration_s, kSmallestMappedDuration_s));
  if (problem_.time_mode == TimeMode::kTotal)
    for (int i = 0; i < pieces_; ++i) z(i) = variableOf(durations(i) / durations.mean());
  // Free waypoints as offsets in units of their radius, q = q0 + r w, |w| <= 1: one scale
  // for every variable.
  if (problem_.free_waypoints) z.tail(3 * (pieces_ - 1)).setZero();
  return z;
}

void PlanObjective::unpack(const Eigen::VectorXd& z, Eigen::VectorXd& durations, Eigen::Matrix3Xd& waypoints) const {
  durations.resize(pieces_);
  if (problem_.time_mode == TimeMode::kFixed) durations = problem_.durations;
  if (problem_.time_mode == TimeMode::kOptimise)
    for (int i = 0; i < pieces_; ++i) durations(i) = kMinimumPieceDuration_s + durationOf(z(i));
  if (problem_.time_mode == TimeMode::kTotal) {
    double sum = 0.0;
    for (int i = 0; i < pieces_; ++i) sum += (durations(i) = durationOf(z(i)));
    durations *= problem_.total_duration_s / sum;
  }
  waypoints = problem_.waypoints;
  if (problem_.free_waypoints)
    waypoints += problem_.free_radius_m * Eigen::Map<const Eigen::Matrix3Xd>(z.data() + timeVariables(), 3, pieces_ - 1);
}

double PlanObjective::evaluate(const Eigen::VectorXd& z, Eigen::VectorXd& gradient) {
  ++evaluations_;
  unpack(z, durations_, waypoints_);
  if (!durations_.allFinite() || durations_.maxCoeff() > kLongestPieceDuration_s) return INFINITY;
  solveMinco(minco_, problem_, waypoints_, durations_);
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

double PlanObjective::violation() const {
  return worstViolation(ball_values_, ball_multipliers_, penalty_, worstViolation(values_, multipliers_, penalty_, 0.0));
}

void PlanObjective::updateMultipliers() {
  updatePhrMultipliers(multipliers_, values_, penalty_);
  updatePhrMultipliers(ball_multipliers_, ball_values_, penalty_);
}

double PlanObjective::maxSampledViolation() const {
  double worst = 0.0;
  for (double g : values_) worst = std::max(worst, g);
  return worst;
}

// Each free waypoint stays within free_radius_m of where it was given: |w|^2 <= 1, a term of
// the augmented Lagrangian like the limits (its gradient added to `gradient`).
double PlanObjective::waypointTerms(const Eigen::VectorXd& z, Eigen::VectorXd& gradient) {
  const int count = pieces_ - 1;
  ball_values_.resize(count, 0.0);
  ball_multipliers_.resize(count, 0.0);
  const double rho = penalty_;
  double total = 0.0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d d = z.segment<3>(timeVariables() + 3 * i);
    const double g = d.squaredNorm() - 1.0;
    ball_values_[i] = g;
    const PhrTerm term = phrTerm(g, ball_multipliers_[i], rho);
    total += term.value;
    if (term.active) gradient.segment<3>(timeVariables() + 3 * i) += rho * term.shifted * 2.0 * d;
  }
  return total;
}

// The sampled limits' terms, their partials into dF_dc_ and dF_dT_, and values_.
double PlanObjective::sampledTerms() {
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
double PlanObjective::sampleTerms(int i, const Eigen::Matrix<double, 6, 3>& c, double fraction, std::size_t& index) {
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
      const LimitKindInfo& info = kLimitKindInfo[kind];
      g = masked(info.order == 1 ? v : a, info.axes).squaredNorm() * inv2 - 1.0;
    } else {
      g = kind == kThrustMax ? f2 * inv2 - 1.0 : kind == kThrustMin ? 1.0 - f2 * inv2 : tilt2 * inv2 - 1.0;
    }
    values_[index] = g;
    const PhrTerm term = phrTerm(g, multipliers_[index], rho);
    total += term.value;
    if (!term.active) continue;
    const double mu = rho * term.shifted * inv2;
    active = true;
    if (kind <= kVerticalAccel) {
      const LimitKindInfo& info = kLimitKindInfo[kind];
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

}  // namespace coni::minco
