#include "coni/minco/planner.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "coni/common/error.hpp"

namespace coni::minco {
namespace {

constexpr double kMinimumDuration_s = 0.02;
constexpr double kSlack = 1e-9;

// One sampled limit: sum over `axes` of (derivative `order`)^2 <= bound, at tau = fraction * T_piece.
struct SampledLimit {
  int piece, order, axes;
  double fraction, bound;
};

// Every kind of limit once: its spec field, value, derivative order and axes.
struct LimitKind {
  const char* field;
  double limit;
  int order, axes;  // axes: 1 = x, 2 = y, 4 = z
};

std::array<LimitKind, 6> limitKinds(const Limits& l) {
  return {{{"max_speed_mps", l.max_speed_mps, 1, 7},
           {"max_accel_mps2", l.max_accel_mps2, 2, 7},
           {"max_horizontal_speed_mps", l.max_horizontal_speed_mps, 1, 3},
           {"max_vertical_speed_mps", l.max_vertical_speed_mps, 1, 4},
           {"max_horizontal_accel_mps2", l.max_horizontal_accel_mps2, 2, 3},
           {"max_vertical_accel_mps2", l.max_vertical_accel_mps2, 2, 4}}};
}

Eigen::Vector3d masked(const Eigen::Vector3d& v, int axes) {
  return {(axes & 1) ? v.x() : 0.0, (axes & 2) ? v.y() : 0.0, (axes & 4) ? v.z() : 0.0};
}

const Extremum& extremumOf(const TrajectoryExtrema& e, int order, int axes) {
  if (order == 1) return axes == 7 ? e.speed_mps : axes == 3 ? e.horizontal_speed_mps : e.vertical_speed_mps;
  return axes == 7 ? e.accel_mps2 : axes == 3 ? e.horizontal_accel_mps2 : e.vertical_accel_mps2;
}

std::vector<SampledLimit> sampledLimits(int pieces, const Limits& limits, int samples) {
  std::vector<SampledLimit> out;
  for (const LimitKind& kind : limitKinds(limits)) {
    if (kind.limit <= 0.0) continue;
    for (int piece = 0; piece < pieces; ++piece)
      for (int k = 0; k <= samples; ++k)
        out.push_back({piece, kind.order, kind.axes, static_cast<double>(k) / samples, kind.limit * kind.limit});
  }
  return out;
}

// The decision vector: durations, then free waypoints (3 each), then seam v and a.
class Layout {
 public:
  Layout(const PlanProblem& problem)
      : problem_(problem), pieces_(static_cast<int>(problem.waypoints.cols()) + 1) {}
  int pieces() const { return pieces_; }
  int waypointOffset() const { return pieces_; }
  int seamOffset() const { return pieces_ + (problem_.free_waypoints ? 3 * (pieces_ - 1) : 0); }
  int size() const { return seamOffset() + (problem_.periodic ? 6 : 0); }

  void unpack(const double* z, Eigen::VectorXd& durations, Eigen::Matrix3Xd& waypoints, BoundaryState& head,
              BoundaryState& tail) const {
    durations = Eigen::Map<const Eigen::VectorXd>(z, pieces_);
    waypoints = problem_.waypoints;
    if (problem_.free_waypoints) waypoints = Eigen::Map<const Eigen::Matrix3Xd>(z + waypointOffset(), 3, pieces_ - 1);
    head = problem_.head;
    tail = problem_.tail;
    if (problem_.periodic) {
      head.velocity = tail.velocity = Eigen::Map<const Eigen::Vector3d>(z + seamOffset());
      head.acceleration = tail.acceleration = Eigen::Map<const Eigen::Vector3d>(z + seamOffset() + 3);
    }
  }

  void pack(const MinimumJerk::Gradient& g, double* out) const {
    Eigen::Map<Eigen::VectorXd>(out, pieces_) = g.durations;
    if (problem_.free_waypoints) Eigen::Map<Eigen::Matrix3Xd>(out + waypointOffset(), 3, pieces_ - 1) = g.waypoints;
    if (problem_.periodic) {
      Eigen::Map<Eigen::Vector3d>(out + seamOffset()) = g.head.col(1) + g.tail.col(1);
      Eigen::Map<Eigen::Vector3d>(out + seamOffset() + 3) = g.head.col(2) + g.tail.col(2);
    }
  }

 private:
  const PlanProblem& problem_;
  int pieces_;
};

class AllocationProblem final : public Ipopt::TNLP {
 public:
  AllocationProblem(const PlanProblem& problem, const Eigen::VectorXd& initial_z)
      : problem_(problem), layout_(problem), limits_(sampledLimits(layout_.pieces(), problem.limits, problem.samples_per_piece)),
        best_z_(initial_z) {}

  const Eigen::VectorXd& solution() const { return best_z_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = layout_.size();
    m = constraintCount();
    nnz_jac_g = n * m;  // every sample depends on every variable through the banded solve
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) x_l[i] = -2e19, x_u[i] = 2e19;
    for (int i = 0; i < layout_.pieces(); ++i) {
      x_l[i] = kMinimumDuration_s;
      if (problem_.time_mode == TimeMode::kFixed) x_l[i] = x_u[i] = problem_.durations(i);
    }
    for (std::size_t k = 0; k < limits_.size(); ++k) g_l[k] = -2e19, g_u[k] = limits_[k].bound;
    if (problem_.time_mode == TimeMode::kTotal) g_l[m - 1] = g_u[m - 1] = problem_.total_duration_s;
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    Eigen::Map<Eigen::VectorXd>(x, n) = best_z_;
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Number& value) override {
    update(z);
    value = minco_.energy() + problem_.rho * durations_.sum() * (problem_.time_mode == TimeMode::kOptimise ? 1.0 : 0.0);
    return std::isfinite(value);
  }

  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Number* gradient) override {
    update(z);
    Eigen::MatrixX3d dF_dc = Eigen::MatrixX3d::Zero(6 * layout_.pieces(), 3);
    Eigen::VectorXd dF_dT = Eigen::VectorXd::Zero(layout_.pieces());
    minco_.addEnergyPartials(dF_dc, dF_dT);
    if (problem_.time_mode == TimeMode::kOptimise) dF_dT.array() += problem_.rho;
    layout_.pack(minco_.propagate(dF_dc, dF_dT), gradient);
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number* z, bool, Ipopt::Index m, Ipopt::Number* g) override {
    update(z);
    for (std::size_t k = 0; k < limits_.size(); ++k) g[k] = sampledValue(limits_[k]);
    if (problem_.time_mode == TimeMode::kTotal) g[m - 1] = durations_.sum();
    return true;
  }

  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* z, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* columns, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int k = 0; k < m; ++k)
        for (int j = 0; j < n; ++j) rows[k * n + j] = k, columns[k * n + j] = j;
      return true;
    }
    update(z);
    Eigen::MatrixX3d dF_dc(6 * layout_.pieces(), 3);
    Eigen::VectorXd dF_dT(layout_.pieces());
    for (std::size_t k = 0; k < limits_.size(); ++k) {
      dF_dc.setZero();
      dF_dT.setZero();
      sampledPartials(limits_[k], dF_dc, dF_dT);
      layout_.pack(minco_.propagate(dF_dc, dF_dT), values + k * n);
    }
    if (problem_.time_mode == TimeMode::kTotal) {
      double* row = values + (m - 1) * n;
      for (int j = 0; j < n; ++j) row[j] = j < layout_.pieces() ? 1.0 : 0.0;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* z, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    const Eigen::Map<const Eigen::VectorXd> solution(z, n);
    if (solution.allFinite() && (solution.head(layout_.pieces()).array() > 0.0).all()) best_z_ = solution;
  }

 private:
  int constraintCount() const {
    return static_cast<int>(limits_.size()) + (problem_.time_mode == TimeMode::kTotal ? 1 : 0);
  }

  void update(const double* z) {
    const Eigen::Map<const Eigen::VectorXd> zv(z, layout_.size());
    if (has_point_ && zv == point_) return;
    point_ = zv;
    has_point_ = true;
    Eigen::Matrix3Xd waypoints;
    BoundaryState head, tail;
    layout_.unpack(z, durations_, waypoints, head, tail);
    minco_.solve(head, tail, waypoints, durations_);
  }

  double sampledValue(const SampledLimit& s) const {
    const Eigen::Matrix<double, 6, 3> c = minco_.coefficients().middleRows<6>(6 * s.piece);
    return masked(evaluatePiece(c, s.fraction * durations_(s.piece), s.order), s.axes).squaredNorm();
  }

  void sampledPartials(const SampledLimit& s, Eigen::MatrixX3d& dF_dc, Eigen::VectorXd& dF_dT) const {
    const Eigen::Matrix<double, 6, 3> c = minco_.coefficients().middleRows<6>(6 * s.piece);
    const double tau = s.fraction * durations_(s.piece);
    const Eigen::Vector3d d = masked(evaluatePiece(c, tau, s.order), s.axes);
    for (int j = s.order; j < 6; ++j) {
      double factor = 1.0;
      for (int k = 0; k < s.order; ++k) factor *= j - k;
      factor *= std::pow(tau, j - s.order);
      dF_dc.row(6 * s.piece + j) = 2.0 * factor * d.transpose();
    }
    // The sample moves with its piece: tau = fraction * T.
    dF_dT(s.piece) = 2.0 * d.dot(evaluatePiece(c, tau, s.order + 1)) * s.fraction;
  }

  const PlanProblem& problem_;
  Layout layout_;
  std::vector<SampledLimit> limits_;
  Eigen::VectorXd best_z_, point_, durations_;
  bool has_point_ = false;
  MinimumJerk minco_;
};

std::string describe(const char* field, const Extremum& extremum, double limit) {
  char text[200];
  std::snprintf(text, sizeof text, "limits.%s: %.4g at t = %.3f s exceeds %.4g", field, extremum.value, extremum.time_s,
                limit);
  return text;
}

// The time stretch that would bring every maximum to its limit if the trajectory scaled
// exactly: the largest speed ratio, or square root of an acceleration ratio (stretching
// time by k divides speeds by k and accelerations by k^2).
double stretchFactor(const Trajectory& trajectory, const Limits& limits) {
  double factor = 1.0;
  for (const LimitKind& kind : limitKinds(limits)) {
    if (kind.limit <= 0.0) continue;
    const double ratio = maximumNorm(trajectory, kind.order, kind.axes).value / kind.limit;
    factor = std::max(factor, kind.order == 1 ? ratio : std::sqrt(ratio));
  }
  return factor;
}

void requireBoundaryWithinLimits(const BoundaryState& state, const char* which, const Limits& limits) {
  for (const LimitKind& kind : limitKinds(limits)) {
    const double value = masked(kind.order == 1 ? state.velocity : state.acceleration, kind.axes).norm();
    if (kind.limit > 0.0 && value > kind.limit * (1.0 + kSlack))
      throw InputError(std::string("limits.") + kind.field + ": " + formatNumber(kind.limit) + " is below the " + which +
                       "'s " + formatNumber(value) + ": no trajectory can start or end there");
  }
}

}  // namespace

const char* planStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kAcceptable: return "acceptable";
    case PlanStatus::kSolverStopped: return "solver-stopped";
    case PlanStatus::kNothingToSolve: return "nothing-to-solve";
  }
  return "unknown";
}

std::string firstViolation(const TrajectoryExtrema& extrema, const Limits& limits) {
  for (const LimitKind& kind : limitKinds(limits)) {
    const Extremum& extremum = extremumOf(extrema, kind.order, kind.axes);
    if (kind.limit > 0.0 && extremum.value > kind.limit * (1.0 + kSlack)) return describe(kind.field, extremum, kind.limit);
  }
  return "";
}

PlanResult planTrajectory(const PlanProblem& problem) {
  const auto started = std::chrono::steady_clock::now();
  const int pieces = static_cast<int>(problem.waypoints.cols()) + 1;
  const Limits& limits = problem.limits;
  if (problem.time_mode == TimeMode::kFixed) {
    if (problem.durations.size() != pieces)
      throw InputError("time.durations_s: " + std::to_string(problem.durations.size()) + " durations for " +
                       std::to_string(pieces) + " pieces (waypoints + 1)");
    for (int i = 0; i < pieces; ++i)
      if (!(problem.durations(i) > 0.0))
        throw InputError("time.durations_s[" + std::to_string(i) + "]: must be > 0, got " + formatNumber(problem.durations(i)));
  }
  if (problem.time_mode == TimeMode::kTotal && !(problem.total_duration_s > 0.0))
    throw InputError("time.total_s: must be > 0, got " + formatNumber(problem.total_duration_s));
  if (!problem.periodic) {
    requireBoundaryWithinLimits(problem.head, "start", limits);
    requireBoundaryWithinLimits(problem.tail, "goal", limits);
  }

  // Initial durations: each leg at half the speed limit (1 m/s without one), at least 0.5 s.
  Eigen::Matrix3Xd points(3, pieces + 1);
  points.col(0) = problem.head.position;
  points.middleCols(1, pieces - 1) = problem.waypoints;
  points.col(pieces) = problem.periodic ? problem.head.position : problem.tail.position;
  const double cruise = limits.max_speed_mps > 0.0 ? 0.5 * limits.max_speed_mps : 1.0;
  const double accel = limits.max_accel_mps2 > 0.0 ? 0.5 * limits.max_accel_mps2 : 2.0;
  Eigen::VectorXd durations(pieces);
  for (int i = 0; i < pieces; ++i) {
    const double distance = (points.col(i + 1) - points.col(i)).norm();
    durations(i) = std::max({0.5, distance / cruise, std::sqrt(4.0 * distance / accel)});
  }
  if (problem.time_mode == TimeMode::kFixed) durations = problem.durations;
  if (problem.time_mode == TimeMode::kTotal) durations *= problem.total_duration_s / durations.sum();

  const Layout layout(problem);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(layout.size());
  z.head(pieces) = durations;
  if (problem.free_waypoints)
    Eigen::Map<Eigen::Matrix3Xd>(z.data() + layout.waypointOffset(), 3, pieces - 1) = problem.waypoints;

  PlanResult result;
  const bool anything_free = problem.time_mode != TimeMode::kFixed || problem.free_waypoints || problem.periodic;
  if (anything_free) {
    Ipopt::SmartPtr<AllocationProblem> nlp = new AllocationProblem(problem, z);
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");  // no banner: libraries never print
    app->Options()->SetStringValue("hessian_approximation", "limited-memory");
    app->Options()->SetNumericValue("tol", 1e-8);
    app->Options()->SetIntegerValue("max_iter", problem.max_iterations);
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("Ipopt failed to initialise");
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
    z = nlp->solution();
    result.info.iterations = Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
    result.info.status = status == Ipopt::Solve_Succeeded ? PlanStatus::kSolved
                         : status == Ipopt::Solved_To_Acceptable_Level ? PlanStatus::kAcceptable
                                                                        : PlanStatus::kSolverStopped;
    result.info.solver_message = "ipopt status " + std::to_string(static_cast<int>(status));
  }

  Eigen::VectorXd final_durations;
  layout.unpack(z.data(), final_durations, result.waypoints, result.head, result.tail);
  MinimumJerk minco;
  minco.solve(result.head, result.tail, result.waypoints, final_durations);

  // Stretch time until no limit is broken between the samples. All pieces by one factor: a
  // piece's maxima also depend on its neighbours through the shared joint states, so
  // stretching one piece alone can make it worse. With boundary states at rest (and the seam
  // of a periodic trajectory slowed alike) the scaling is exact: speeds fall by 1/k and
  // accelerations by 1/k^2, so one round usually suffices.
  for (int round = 0; round < 100; ++round) {
    const std::string violation = firstViolation(trajectoryExtrema(minco.trajectory()), limits);
    if (violation.empty()) break;
    if (problem.time_mode != TimeMode::kOptimise)
      throw InputError(violation + (problem.time_mode == TimeMode::kFixed ? " with the fixed durations" : " within time.total_s"));
    const double factor = stretchFactor(minco.trajectory(), limits) * (1.0 + 1e-6);
    final_durations *= factor;
    if (problem.periodic) {
      result.head.velocity /= factor;
      result.head.acceleration /= factor * factor;
      result.tail.velocity = result.head.velocity;
      result.tail.acceleration = result.head.acceleration;
    }
    minco.solve(result.head, result.tail, result.waypoints, final_durations);
    result.info.stretch_rounds = round + 1;
  }
  result.trajectory = minco.trajectory();
  result.info.extrema = trajectoryExtrema(result.trajectory);
  const std::string violation = firstViolation(result.info.extrema, limits);
  if (!violation.empty()) throw InputError(violation + ": stretching the durations did not meet the limit");
  result.info.energy = minco.energy();
  result.info.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace coni::minco
