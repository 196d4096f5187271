#pragma once
// Private to minco/: L-BFGS with a weak-Wolfe line search (Lewis and Overton's bisection,
// robust on costs that are only C1, as an augmented Lagrangian is), for the planner's time
// allocation. Settings with their defaults, a status and its message, an info struct and a
// workspace kept between calls, as GCOPTER's lbfgs.hpp and hpipm/OSQP have them.
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace coni::minco {

struct LbfgsSettings {
  // Correction pairs kept for the inverse-Hessian approximation: 8, inside the 3 to 20 that
  // Nocedal and Wright (chapter 7) find enough in practice, and what the planner is tuned with.
  int memory = 8;
  // Iterations before kIterationLimit. The planner sets it to what is left of its budget
  // before every round.
  int max_iterations = 1000;
  // Converged (kGradientSmall) when |g|_inf <= gradient_tolerance * max(1, |f|): relative, so
  // that one value serves costs of every size (the planner's is jerk energy plus rho times the
  // total time), and the absolute floor 1 keeps a cost near 0 from asking for a 0 gradient.
  double gradient_tolerance = 1e-6;
  // Evaluations one line search may spend: enough to double the first step 60 times, or to
  // halve a bracket past double's resolution (2^-52), whichever the search needs.
  int max_line_search_trials = 60;
  // Armijo's sufficient decrease, f(x + s d) <= f + c1 s g'd: the small c1 that Nocedal and
  // Wright (chapter 3) suggest, so that the condition only refuses steps that gain almost nothing.
  double sufficient_decrease = 1e-4;
  // The weak Wolfe curvature condition, g(x + s d)'d >= c2 g'd: 0.9, the value for
  // quasi-Newton directions, under which the unit step is mostly accepted at once.
  double curvature = 0.9;
  // The bisection gives up when its bracket is this narrow relative to its upper end: the
  // round-off of a double (2.2e-16), past which it evaluates the same points again.
  double bracket_tolerance = 1e-16;
  // When the line search finds no decrease at all, a gradient below this (relative, as
  // gradient_tolerance) is taken as converged at round-off (kNoDescentAtRoundOff): the cost's
  // rounding then hides what descent is left; a larger one points to a wrong gradient.
  double round_off_gradient = 1e-3;
  // A correction pair is kept only if its curvature s'y exceeds this times |s| |y|: positive
  // beyond round-off, so that the approximation stays positive definite.
  double min_pair_curvature = 1e-16;
  // Converged (kCostStationary) when the cost has changed by at most stationary_change
  // (relative) over the last stationary_window iterations and the gradient is below
  // stationary_gradient (relative): progress has stopped at round-off short of
  // gradient_tolerance. Ten iterations tell a stall from one short step; 1e-13 is a few
  // hundred round-offs of the cost; the gradient condition keeps a stall far from a
  // stationary point from counting.
  int stationary_window = 10;
  double stationary_change = 1e-13;
  double stationary_gradient = 1e-4;
};

enum class LbfgsStatus {
  kGradientSmall,        // converged: the gradient is below gradient_tolerance
  kCostStationary,       // converged: the cost stalled at round-off with a small gradient
  kNoDescentAtRoundOff,  // converged: no decrease along the direction, the gradient small
  kIterationLimit,       // stopped at max_iterations; x is the last iterate
  kLineSearchFailed,     // no decrease along the direction and the gradient not small
  kStartNotFinite,       // the cost at the starting point is not finite; x unchanged
};
// What the status says, e.g. "gradient below tolerance".
const char* lbfgsStatusMessage(LbfgsStatus status);
bool lbfgsConverged(LbfgsStatus status);

struct LbfgsInfo {
  LbfgsStatus status = LbfgsStatus::kStartNotFinite;
  int iterations = 0;  // accepted steps
  double cost = 0.0;   // at the returned x
};

// The cost at x, its gradient written into `gradient` (resized by the cost). A non-finite
// cost marks a point outside the domain: the line search steps back from it.
using LbfgsCost = std::function<double(const Eigen::VectorXd& x, Eigen::VectorXd& gradient)>;
// Called after every step that does not end the run, with the iterations so far.
using LbfgsProgress = std::function<void(int iterations)>;

class LbfgsWorkspace;

// Minimises `cost` from x (which it overwrites with the last iterate). It throws nothing of
// its own: a cost that cannot be evaluated returns a non-finite value instead.
LbfgsInfo lbfgsMinimise(const LbfgsCost& cost, Eigen::VectorXd& x, const LbfgsSettings& settings, LbfgsWorkspace& workspace,
                        const LbfgsProgress& progress = nullptr);

// The buffers of one problem size, kept between calls (the planner calls lbfgsMinimise once
// an augmented-Lagrangian round): opaque.
class LbfgsWorkspace {
  friend LbfgsInfo lbfgsMinimise(const LbfgsCost&, Eigen::VectorXd&, const LbfgsSettings&, LbfgsWorkspace&, const LbfgsProgress&);
  Eigen::VectorXd gradient_, new_gradient_, direction_, new_x_;
  Eigen::MatrixXd steps_, gradient_changes_;  // S and Y, one pair a column, a ring
  std::vector<double> inverse_curvatures_, alphas_, history_;
};

}  // namespace coni::minco
