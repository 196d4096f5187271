#include "lbfgs.hpp"

#include <algorithm>
#include <cmath>

namespace coni::minco {

namespace {
// A zero (or NaN) gradient norm still gives a finite first step.
constexpr double kSmallestGradientNorm = 1e-300;
}  // namespace

const char* lbfgsStatusMessage(LbfgsStatus status) {
  switch (status) {
    case LbfgsStatus::kGradientSmall: return "gradient below tolerance";
    case LbfgsStatus::kCostStationary: return "cost stationary to round-off";
    case LbfgsStatus::kNoDescentAtRoundOff: return "no further descent at round-off (gradient small)";
    case LbfgsStatus::kIterationLimit: return "iteration limit reached";
    case LbfgsStatus::kLineSearchFailed: return "the line search found no descent";
    case LbfgsStatus::kStartNotFinite: return "the starting point's cost is not finite";
  }
  return "unknown";
}

bool lbfgsConverged(LbfgsStatus status) {
  return status == LbfgsStatus::kGradientSmall || status == LbfgsStatus::kCostStationary ||
         status == LbfgsStatus::kNoDescentAtRoundOff;
}

LbfgsInfo lbfgsMinimise(const LbfgsCost& cost, Eigen::VectorXd& x, const LbfgsSettings& settings, LbfgsWorkspace& workspace,
                        const LbfgsProgress& progress) {
  const int n = static_cast<int>(x.size()), memory = settings.memory;
  Eigen::VectorXd &g = workspace.gradient_, &g_new = workspace.new_gradient_, &d = workspace.direction_, &x_new = workspace.new_x_;
  g.resize(n), g_new.resize(n), d.resize(n), x_new.resize(n);
  LbfgsInfo info;
  double f = cost(x, g);
  info.cost = f;
  if (!std::isfinite(f)) {
    info.status = LbfgsStatus::kStartNotFinite;
    return info;
  }
  Eigen::MatrixXd &S = workspace.steps_, &Y = workspace.gradient_changes_;
  S.resize(n, memory), Y.resize(n, memory);
  std::vector<double>& rho = workspace.inverse_curvatures_;
  std::vector<double>& alpha = workspace.alphas_;
  std::vector<double>& history = workspace.history_;
  rho.assign(memory, 0.0), alpha.assign(memory, 0.0), history.assign(settings.stationary_window, 0.0);
  const auto relative = [](double value) { return std::max(1.0, std::abs(value)); };
  int stored = 0, newest = -1;
  for (int iteration = 0;; ++iteration) {
    if (g.lpNorm<Eigen::Infinity>() <= settings.gradient_tolerance * relative(f)) {
      info.status = LbfgsStatus::kGradientSmall;
      return info;
    }
    if (iteration >= settings.max_iterations) {
      info.status = LbfgsStatus::kIterationLimit;
      return info;
    }
    // Two-loop recursion.
    d = -g;
    for (int k = 0; k < stored; ++k) {
      const int m = (newest - k + memory) % memory;
      alpha[m] = rho[m] * S.col(m).dot(d);
      d -= alpha[m] * Y.col(m);
    }
    if (stored > 0) d *= S.col(newest).dot(Y.col(newest)) / Y.col(newest).squaredNorm();
    for (int k = stored - 1; k >= 0; --k) {
      const int m = (newest - k + memory) % memory;
      const double beta = rho[m] * Y.col(m).dot(d);
      d += (alpha[m] - beta) * S.col(m);
    }
    double slope = g.dot(d);
    if (!(slope < 0.0)) {  // not a descent direction: restart from the gradient
      d = -g;
      slope = -g.squaredNorm();
      stored = 0;
    }
    // Without curvature pairs the first step moves the largest coordinate by at most 1.
    double step = stored == 0 ? std::min(1.0, 1.0 / std::max(kSmallestGradientNorm, g.lpNorm<Eigen::Infinity>())) : 1.0;
    double low = 0.0, high = INFINITY, f_new = INFINITY;
    bool accepted = false;
    for (int trial = 0; trial < settings.max_line_search_trials; ++trial) {
      x_new = x + step * d;
      f_new = cost(x_new, g_new);
      if (!std::isfinite(f_new) || f_new > f + settings.sufficient_decrease * step * slope) {
        high = step;
      } else if (g_new.dot(d) < settings.curvature * slope) {
        low = step;
      } else {
        accepted = true;
        break;
      }
      step = std::isinf(high) ? 2.0 * low : 0.5 * (low + high);
      if (!std::isinf(high) && high - low <= settings.bracket_tolerance * high) break;
    }
    if (!accepted) {
      // No Wolfe point: accept a plain decrease if there is one, else stop here.
      if (!(std::isfinite(f_new) && f_new < f)) {
        const bool near = g.lpNorm<Eigen::Infinity>() <= settings.round_off_gradient * relative(f);
        info.status = near ? LbfgsStatus::kNoDescentAtRoundOff : LbfgsStatus::kLineSearchFailed;
        return info;
      }
    }
    const int slot = (newest + 1) % memory;
    S.col(slot) = x_new - x;
    Y.col(slot) = g_new - g;
    const double sy = S.col(slot).dot(Y.col(slot));
    if (sy > settings.min_pair_curvature * S.col(slot).norm() * Y.col(slot).norm()) {
      rho[slot] = 1.0 / sy;
      newest = slot;
      stored = std::min(stored + 1, memory);
    }
    x = x_new;
    g = g_new;
    const int window = static_cast<int>(history.size());
    history[iteration % window] = f_new;
    f = f_new;
    info.cost = f;
    info.iterations = iteration + 1;
    // The oldest cost of the window against the newest.
    if (iteration >= window && std::abs(history[(iteration + 1) % window] - f) <= settings.stationary_change * relative(f) &&
        g.lpNorm<Eigen::Infinity>() <= settings.stationary_gradient * relative(f)) {
      info.status = LbfgsStatus::kCostStationary;
      return info;
    }
    if (progress) progress(info.iterations);
  }
}

}  // namespace coni::minco
