#include "coni/mpc/controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>

#include "small_kernels.hpp"

namespace coni::mpc {

namespace {

struct NamedStatus {
  SolveStatus status;
  const char* name;
};
constexpr NamedStatus kStatusNames[] = {
    {SolveStatus::kSolved, "solved"},
    {SolveStatus::kMaxIterations, "max-iterations"},
    {SolveStatus::kQpFailed, "qp-failed"},
    {SolveStatus::kNonFinite, "non-finite"},
    {SolveStatus::kInvalidInput, "invalid-input"},
    {SolveStatus::kSolverFailed, "solver-failed"},
};
// One name for every status, in the enum's order: a status added without its name fails here.
constexpr bool namesEveryStatusInOrder() {
  if (std::size(kStatusNames) != kSolveStatusCount) return false;
  for (int s = 0; s < kSolveStatusCount; ++s)
    if (kStatusNames[s].status != static_cast<SolveStatus>(s)) return false;
  return true;
}
static_assert(namesEveryStatusInOrder());

}  // namespace

const char* solveStatusName(SolveStatus status) {
  const int s = static_cast<int>(status);
  return s >= 0 && s < kSolveStatusCount ? kStatusNames[s].name : "unknown";
}

namespace {

bool finite(const RelativeState& s) {
  return s.p_N_m.allFinite() && s.v_N_mps.allFinite() && s.q_NB.coeffs().allFinite() && s.q_NB.norm() > 0.5;
}
bool finite(const FrameMotion& f) {
  return f.specific_force_N_mps2.allFinite() && f.rate_N_radps.allFinite() && f.angular_accel_N_radps2.allFinite() &&
         f.drag_N_per_s.allFinite();
}
using namespace kernels;
typedef double v2 __attribute__((vector_size(16)));
typedef std::int64_t i4 __attribute__((vector_size(32)));
typedef std::int64_t i2 __attribute__((vector_size(16)));

// |a| lane by lane: the sign bit cleared (exact).
CONI_INLINE v4 magnitude(v4 a) {
  const i4 no_sign = {INT64_MAX, INT64_MAX, INT64_MAX, INT64_MAX};
  return (v4)((i4)a & no_sign);
}
CONI_INLINE v2 magnitude(v2 a) {
  const i2 no_sign = {INT64_MAX, INT64_MAX};
  return (v2)((i2)a & no_sign);
}

// Every value of every reference finite: 0 x is 0 for a finite x and NaN for an infinity or a
// NaN, so one sum of them all is 0 exactly when all are finite, whatever the order of the sum
// (or an FMA's fusing). A reference is 14 doubles and nothing else (the static_assert), so
// the window's storage is read as one array, four values a vector.
static_assert(sizeof(StageReference) == 14 * sizeof(double), "StageReference: p, v, q, u and no padding");
CONI_INLINE void finiteValuesBody(const unsigned char* bytes, int n, bool& finite) {
  auto value4 = [&](int i) CONI_INLINE_LAMBDA {
    v4 v;
    std::memcpy(&v, bytes + i * sizeof(double), sizeof v);
    return v;
  };
  v4 sum0 = broadcast(0.0), sum1 = broadcast(0.0);
  int i = 0;
  for (; i + 8 <= n; i += 8) sum0 += 0.0 * value4(i), sum1 += 0.0 * value4(i + 4);
  for (; i + 4 <= n; i += 4) sum0 += 0.0 * value4(i);
  double rest = 0.0;
  for (; i < n; ++i) {
    double v;
    std::memcpy(&v, bytes + i * sizeof(double), sizeof v);
    rest += 0.0 * v;
  }
  const v4 sum = sum0 + sum1;
  finite = ((sum[0] + sum[1]) + (sum[2] + sum[3])) + rest == 0.0;
}

CONI_KERNEL_VARIANTS(finiteValues, (const unsigned char* bytes, int n, bool& finite), (bytes, n, finite))

bool finite(const std::vector<StageReference>& references) {
  bool all = true;
  if (!references.empty())
    finiteValues(reinterpret_cast<const unsigned char*>(references.data()), static_cast<int>(references.size()) * 14, all);
  return all;
}

// max over k < N of max |d_k|, as the loop of std::max over d.cwiseAbs().maxCoeff() gives it:
// with every d finite the largest magnitude (a max is exact, so any order), four-wide;
// otherwise that loop itself, whose NaN handling depends on the order.
CONI_INLINE void largestGapBody(const QpStage* stages, int N, double& largest) {
  v4 top = broadcast(0.0), nonfinite = broadcast(0.0);
  v2 top2 = {0.0, 0.0}, nonfinite2 = {0.0, 0.0};
  for (int k = 0; k < N; ++k) {
    const double* d = stages[k].d.data();
    const v4 a = magnitude(load(d)), b = magnitude(load(d + 4));
    v2 c;
    std::memcpy(&c, d + 8, sizeof c);
    c = magnitude(c);
    top = top > a ? top : a;
    top = top > b ? top : b;
    top2 = top2 > c ? top2 : c;
    nonfinite += 0.0 * a + 0.0 * b;
    nonfinite2 += 0.0 * c;
  }
  const v2 both = nonfinite2 + v2{nonfinite[0] + nonfinite[1], nonfinite[2] + nonfinite[3]};
  if (both[0] + both[1] != 0.0) {
    largest = 0.0;
    for (int k = 0; k < N; ++k) largest = std::max(largest, stages[k].d.cwiseAbs().maxCoeff());
    return;
  }
  const double t = std::max(std::max(top[0], top[1]), std::max(top[2], top[3]));
  largest = std::max(t, std::max(top2[0], top2[1]));
}

// The QP's step added to the plan (x_k += dx_k, u_k += du_k: the same sums, four-wide) and
// the largest |dx|, |du| in `step`: NaN if any of them is not finite (the sum of their 0 x),
// which the max alone could drop. No rounding but the sums, so both variants give the same.
CONI_INLINE void applyStepBody(StateVector* x, InputVector* u, const StateVector* dx, const InputVector* du, int N,
                               double& step) {
  v4 largest = broadcast(0.0), nonfinite = broadcast(0.0);
  v2 largest2 = {0.0, 0.0}, nonfinite2 = {0.0, 0.0};
  auto add4 = [&](double* y, const double* d) CONI_INLINE_LAMBDA {
    const v4 a = load(d);
    store(y, load(y) + a);
    const v4 m = magnitude(a);
    largest = largest > m ? largest : m;
    nonfinite += 0.0 * a;
  };
  for (int k = 0; k <= N; ++k) {
    double* y = x[k].data();
    const double* d = dx[k].data();
    add4(y, d);
    add4(y + 4, d + 4);
    v2 a, b;  // the last two
    std::memcpy(&a, d + 8, sizeof a);
    std::memcpy(&b, y + 8, sizeof b);
    b += a;
    std::memcpy(y + 8, &b, sizeof b);
    const v2 m = magnitude(a);
    largest2 = largest2 > m ? largest2 : m;
    nonfinite2 += 0.0 * a;
    if (k < N) add4(u[k].data(), du[k].data());
  }
  double result = std::max(largest2[0], largest2[1]) + (nonfinite2[0] + nonfinite2[1]);
  for (int i = 0; i < 4; ++i) result = std::max(result, largest[i]) + nonfinite[i];
  step = result;
}

CONI_KERNEL_VARIANTS(largestGap, (const QpStage* stages, int N, double& largest), (stages, N, largest))

CONI_KERNEL_VARIANTS(applyStep,
                     (StateVector* x, InputVector* u, const StateVector* dx, const InputVector* du, int N, double& step),
                     (x, u, dx, du, N, step))

// Each u_k clipped to [lower, upper] as cwiseMax().cwiseMin() does it, std::max then
// std::min lane by lane (no rounding; a NaN stays NaN, for the checks after).
CONI_INLINE void clipInputsBody(InputVector* u, int N, const InputVector& lower, const InputVector& upper) {
  const v4 lo = load(lower.data()), hi = load(upper.data());
  for (int k = 0; k < N; ++k) {
    v4 a = load(u[k].data());
    a = a < lo ? lo : a;
    a = hi < a ? hi : a;
    store(u[k].data(), a);
  }
}

CONI_KERNEL_VARIANTS(clipInputs, (InputVector* u, int N, const InputVector& lower, const InputVector& upper),
                     (u, N, lower, upper))

// dst = src for two plans of one horizon: their vectors' storage copied whole (Eigen's
// fixed-size vectors are plain doubles, so the bytes are the values), not vector by vector.
void copyPlan(const Plan& src, Plan& dst) {
  static_assert(sizeof(StateVector) == kStateSize * sizeof(double) && sizeof(InputVector) == kInputSize * sizeof(double));
  std::memcpy(dst.x.front().data(), src.x.front().data(), src.x.size() * sizeof(StateVector));
  std::memcpy(dst.u.front().data(), src.u.front().data(), src.u.size() * sizeof(InputVector));
}

CONI_INLINE v2 load2(const double* p) {
  v2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
CONI_INLINE void store2(double* p, v2 v) { std::memcpy(p, &v, sizeof v); }

// q / |q| as Eigen's segment<4>(6).normalize() gives it in the baseline: the squared norm
// summed two-wide, (q0^2 + q2^2) + (q1^2 + q3^2), its square root, four divisions.
CONI_INLINE void normaliseAttitudeBody(double& q0, double& q1, double& q2, double& q3) {
  const double norm = std::sqrt((q0 * q0 + q2 * q2) + (q1 * q1 + q3 * q3));
  if (norm > 0.0) q0 /= norm, q1 /= norm, q2 /= norm, q3 /= norm;
}

void normaliseAttitude(StateVector& x) { normaliseAttitudeBody(x(6), x(7), x(8), x(9)); }

// One interpolation of the shift in one pass: x_k = (1 - s) x_k + s x_k+1 (x_N's next is
// `beyond`), u_k likewise for k < N - 1, each x_k's q normalised right after it when
// `normalise` (x_k+1 is read before it is touched). Each entry two products and a sum,
// as Eigen's expression has them.
CONI_INLINE void interpolatePlanBody(StateVector* x, InputVector* u, const StateVector& beyond, int N, double s,
                                     bool normalise) {
  const double r = 1.0 - s;
  const v4 r4 = broadcast(r), s4 = broadcast(s);
  const v2 r2 = {r, r}, s2 = {s, s};
  for (int k = 0; k <= N; ++k) {
    double* a = x[k].data();
    const double* b = k < N ? x[k + 1].data() : beyond.data();
    const v4 lo = r4 * load(a) + s4 * load(b);
    v4 mid = r4 * load(a + 4) + s4 * load(b + 4);
    v2 hi = r2 * load2(a + 8) + s2 * load2(b + 8);
    if (normalise) {
      double q0 = mid[2], q1 = mid[3], q2 = hi[0], q3 = hi[1];
      normaliseAttitudeBody(q0, q1, q2, q3);
      mid[2] = q0, mid[3] = q1, hi[0] = q2, hi[1] = q3;
    }
    store(a, lo);
    store(a + 4, mid);
    store2(a + 8, hi);
    if (k + 1 < N) store(u[k].data(), r4 * load(u[k].data()) + s4 * load(u[k + 1].data()));
  }
}

// Built for AVX2 without FMA, so that no product and sum is fused: the AVX2 variant gives
// the baseline's bits (the kernels' AVX2 + FMA variants would not).
#if CONI_KERNEL_DISPATCH
__attribute__((target("avx2"), noinline)) void interpolatePlanAvx2(StateVector* x, InputVector* u, const StateVector& beyond,
                                                                    int N, double s, bool normalise) {
  interpolatePlanBody(x, u, beyond, N, s, normalise);
}
__attribute__((noinline)) void interpolatePlanBaseline(StateVector* x, InputVector* u, const StateVector& beyond, int N,
                                                       double s, bool normalise) {
  interpolatePlanBody(x, u, beyond, N, s, normalise);
}
void interpolatePlan(StateVector* x, InputVector* u, const StateVector& beyond, int N, double s, bool normalise) {
  if (avx2Fma()) interpolatePlanAvx2(x, u, beyond, N, s, normalise);
  else interpolatePlanBaseline(x, u, beyond, N, s, normalise);
}
#else
void interpolatePlan(StateVector* x, InputVector* u, const StateVector& beyond, int N, double s, bool normalise) {
  interpolatePlanBody(x, u, beyond, N, s, normalise);
}
#endif

}  // namespace

Controller::Controller(const ControllerConfig& config)
    : ocp_(config), solver_(*parseSolverKind(ocp_.config().solver)) {  // ocp_ checked the name
  const int N = ocp_.horizon();
  qp_settings_.max_iterations = ocp_.config().qp_max_iterations;
  qp_settings_.compute_residual_on_exit = false;  // a check of the solve, not needed for the command
  qp_.stages.resize(N + 1);
  qp_solver_.resize(N);
  qp_solution_.resize(N);
  plan_.resize(N);
  good_plan_.resize(N);
}

void Controller::initialise(const StateVector& x0, const std::vector<StageReference>& references) {
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  plan_.x[0] = x0;
  for (int k = 0; k < N; ++k) {
    plan_.u[k] = references[k].u.cwiseMax(c.lowerBound()).cwiseMin(c.upperBound());
    plan_.x[k + 1] = discreteStep(plan_.x[k], plan_.u[k], ocp_.frame(k), c.step_s, c.substeps);
  }
  for (auto& a : qp_solution_.active) a = BoundSet{0, 0, 0, 0};
  have_plan_ = true;
}

void Controller::shift(double elapsed_s) {
  // The plan moves on by elapsed / step of a shooting interval (the controller runs faster
  // than the interval): interpolate each node towards the next. Bounds are convex, so the
  // shifted inputs stay feasible.
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  double remaining = std::max(0.0, elapsed_s) / c.step_s;
  if (!(remaining > 1e-12)) {
    for (auto& x : plan_.x) normaliseAttitude(x);
    return;
  }
  while (remaining > 1e-12) {
    const double s = std::min(1.0, remaining);
    remaining -= s;
    const StateVector beyond = discreteStep(plan_.x[N], plan_.u[N - 1], ocp_.frame(N), c.step_s, c.substeps);
    // The attitudes are normalised once, in the last interpolation's pass.
    interpolatePlan(plan_.x.data(), plan_.u.data(), beyond, N, s, !(remaining > 1e-12));
  }
}

void Controller::prepare(double t_s, const FrameMotion& imu, const std::vector<StageReference>& references,
                         const Eigen::Vector3d& world_fixed_N_mps2) {
  ocp_.setFrame(imu, world_fixed_N_mps2);
  references_ = &references;
  step_time_s_ = t_s;
  if (have_plan_) shift(t_s - plan_time_s_);
  plan_time_s_ = t_s;
  // Linearise at the shifted plan; the initial-state deviation is set in feedback().
  if (have_plan_) ocp_.linearise(plan_, references, plan_.x[0], qp_);
  prepared_ = true;
}

Command Controller::finish(const InputVector& u) const {
  const ControllerConfig& c = ocp_.config();
  const InputVector clamped = u.allFinite() ? InputVector(u.cwiseMax(c.lowerBound()).cwiseMin(c.upperBound()))
                                            : Command{}.toVector();
  return {clamped(0), clamped.tail<3>()};
}

Command Controller::fallback(double t_s, SolveInfo& info, SolveStatus status) {
  info.status = status;
  info.fallback = true;
  if (!have_good_) {
    have_plan_ = false;
    return finish(Command{}.toVector());  // hover
  }
  // The last good plan, shifted to now; it also becomes the warm start again.
  copyPlan(good_plan_, plan_);
  plan_time_s_ = good_time_s_;
  shift(t_s - good_time_s_);
  plan_time_s_ = t_s;
  have_plan_ = true;
  return finish(plan_.u[0]);
}

Command Controller::feedback(const RelativeState& estimate, SolveInfo& info) {
  const ControllerConfig& c = ocp_.config();
  const int N = ocp_.horizon();
  const std::vector<StageReference>& references = *references_;
  const StateVector x0 = estimate.toVector();
  if (!have_plan_) {
    initialise(x0, references);
    ocp_.linearise(plan_, references, x0, qp_);
  }
  if (solver_ == SolverKind::kIpopt) {
    int iterations = 0;
    if (!solveWithIpopt(ocp_, references, x0, plan_, iterations)) return fallback(step_time_s_, info, SolveStatus::kSolverFailed);
    info.sqp_iterations = iterations;
    info.gap_norm = ocp_.dynamicsResidual(plan_, x0);
  } else {
    const int iterations = solver_ == SolverKind::kRti ? 1 : c.sqp_max_iterations;
    bool converged = false;
    for (int iteration = 0; iteration < iterations && !converged; ++iteration) {
      if (iteration > 0) ocp_.linearise(plan_, references, x0, qp_);
      qp_.dx0 = x0 - plan_.x[0];
      largestGap(qp_.stages.data(), N, info.gap_norm);
      const QpInfo qp_info = qp_solver_.solve(qp_, qp_solution_, qp_settings_);
      info.qp_iterations += qp_info.iterations;
      info.sqp_iterations = iteration + 1;
      if (qp_info.status == QpStatus::kNonFinite) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
      if (qp_info.status != QpStatus::kSolved) return fallback(step_time_s_, info, SolveStatus::kQpFailed);
      double step;
      applyStep(plan_.x.data(), plan_.u.data(), qp_solution_.dx.data(), qp_solution_.du.data(), N, step);
      info.step_norm = step;
      if (!std::isfinite(step)) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
      converged = step < c.sqp_tolerance;
    }
    if (solver_ == SolverKind::kSqp && !converged) info.status = SolveStatus::kMaxIterations;
  }
  clipInputs(plan_.u.data(), N, c.lowerBound(), c.upperBound());  // the QP keeps inputs within bounds; clip its round-off
  info.cost = ocp_.cost(plan_, references);
  if (!std::isfinite(info.cost) || !plan_.u[0].allFinite()) return fallback(step_time_s_, info, SolveStatus::kNonFinite);
  copyPlan(plan_, good_plan_);
  good_time_s_ = step_time_s_;
  have_good_ = true;
  return finish(plan_.u[0]);
}

Command Controller::step(double t_s, const RelativeState& estimate, const FrameMotion& imu,
                         const std::vector<StageReference>& references, SolveInfo& info,
                         const Eigen::Vector3d& world_fixed_N_mps2) noexcept {
  const auto started = std::chrono::steady_clock::now();
  auto prepared = started;
  info = SolveInfo{};
  Command command;
  try {
    const bool valid = finite(estimate) && finite(imu) && std::isfinite(t_s) && world_fixed_N_mps2.allFinite() &&
                       static_cast<int>(references.size()) == ocp_.horizon() + 1 && finite(references);
    if (!valid) {
      command = fallback(t_s, info, SolveStatus::kInvalidInput);
    } else {
      prepare(t_s, imu, references, world_fixed_N_mps2);
      prepared = std::chrono::steady_clock::now();
      command = feedback(estimate, info);
    }
  } catch (...) {
    command = finish(Command{}.toVector());
    info.status = SolveStatus::kSolverFailed;
    info.fallback = true;
    have_plan_ = false;
  }
  const auto finished = std::chrono::steady_clock::now();
  using Microseconds = std::chrono::duration<double, std::micro>;
  info.preparation_time_us = Microseconds(prepared - started).count();
  info.feedback_time_us = Microseconds(finished - prepared).count();
  info.time_us = Microseconds(finished - started).count();
  return command;
}

}  // namespace coni::mpc
