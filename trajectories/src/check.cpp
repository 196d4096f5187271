#include "coni/trajectories/check.hpp"

#include <algorithm>
#include <cmath>

#include "coni/common/error.hpp"
#include "coni/common/physics.hpp"
#include "coni/common/rotation.hpp"

namespace coni::trajectories {
void CheckLimits::visit(ConfigVisitor& v) {
  const Range rate = Range::openLow(0.0, 1000.0);
  v.field("max_speed_mps", max_speed_mps, "norm of the velocity in N (0: none)", rate.orZero());
  v.field("max_accel_mps2", max_accel_mps2, "norm of the acceleration in N (0: none)", rate.orZero());
  v.field("thrust_min_mps2", thrust_min_mps2, "lowest mass-normalised thrust", Range::openHigh(0.0, 1000.0));
  v.field("thrust_max_mps2", thrust_max_mps2, "highest mass-normalised thrust", Range::openLow(0.0, 1000.0));
  v.field("max_rate_xy_radps", max_rate_xy_radps, "|wx|, |wy|", rate);
  v.field("max_rate_z_radps", max_rate_z_radps, "|wz|", rate);
}

// The rule between the thrust bounds; each field's range is declared in visit().
void CheckLimits::validate() const {
  if (!(thrust_min_mps2 < thrust_max_mps2))
    throw InputError("thrust_min_mps2: " + formatNumber(thrust_min_mps2) + " is not below thrust_max_mps2 " +
                     formatNumber(thrust_max_mps2));
}

CheckReport checkReference(const Reference& reference, const CheckLimits& limits) {
  validateConfig(limits);
  CheckReport report;
  report.thrust_min_mps2.value = INFINITY;
  auto raise = [](ValueAt& worst, double value, double t) {
    if (value > worst.value) worst = {value, t};
  };
  const std::vector<ReferenceSample>& samples = reference.samples;
  for (const ReferenceSample& s : samples) {
    raise(report.max_speed_mps, s.v_N_mps.norm(), s.t_s);
    raise(report.max_accel_mps2, s.a_N_mps2.norm(), s.t_s);
    raise(report.thrust_max_mps2, s.thrust_mps2, s.t_s);
    if (s.thrust_mps2 < report.thrust_min_mps2.value) report.thrust_min_mps2 = {s.thrust_mps2, s.t_s};
    raise(report.max_rate_xy_radps, std::max(std::abs(s.rate_B_radps.x()), std::abs(s.rate_B_radps.y())), s.t_s);
    raise(report.max_rate_z_radps, std::abs(s.rate_B_radps.z()), s.t_s);
  }

  // Consecutive pairs, and the seam of a lap (the last sample to the first, a period on).
  auto inconsistent = [&](const char* what, int row, double t, double residual, double tolerance, bool seam) {
    if (!report.inconsistency && !(residual <= tolerance)) report.inconsistency = Inconsistency{what, row, t, residual, tolerance, seam};
  };
  const std::size_t n = samples.size();
  if (n == 0) return report;
  const std::size_t pairs = reference.periodic ? n : n - 1;
  for (std::size_t k = 0; k < n; ++k) {
    // Thrust along z_B reproduces the acceleration (the flatness identity).
    const ReferenceSample& s = samples[k];
    const Eigen::Vector3d thrust_vector = s.a_N_mps2 - gravity_W();
    const double residual = (s.q_NB * Eigen::Vector3d(0.0, 0.0, s.thrust_mps2) - thrust_vector).norm();
    inconsistent("thrust", static_cast<int>(k), s.t_s, residual, 0.01 + 0.01 * thrust_vector.norm(), false);
    if (k >= pairs) continue;
    const bool seam = k + 1 == n;
    const ReferenceSample& a = samples[k];
    const ReferenceSample& b = samples[seam ? 0 : k + 1];
    const double h = seam ? reference.duration_s - a.t_s : b.t_s - a.t_s;
    const int row = seam ? 0 : static_cast<int>(k + 1);
    const double t = seam ? reference.duration_s : b.t_s;
    const Eigen::Vector3d dp = b.p_N_m - a.p_N_m, dv = b.v_N_mps - a.v_N_mps;
    inconsistent("position", row, t, (dp - 0.5 * h * (a.v_N_mps + b.v_N_mps) - h * h / 12.0 * (a.a_N_mps2 - b.a_N_mps2)).norm(),
                 0.01 + 0.01 * dp.norm(), seam);
    inconsistent("velocity", row, t, (dv - 0.5 * h * (a.a_N_mps2 + b.a_N_mps2)).norm(),
                 0.01 + 0.25 * (dv.norm() + 0.5 * h * (a.a_N_mps2.norm() + b.a_N_mps2.norm())), seam);
    // The body rate that turns a's attitude into b's over h, in a's body frame.
    const Eigen::Vector3d w_q = rotationVectorFromQuaternion(a.q_NB.conjugate() * b.q_NB) / h;
    const Eigen::Vector3d w_mean = 0.5 * (a.rate_B_radps + b.rate_B_radps);
    inconsistent("attitude", row, t, (w_q - w_mean).norm(), 0.02 + 0.1 * std::max(w_q.norm(), w_mean.norm()), seam);
    raise(report.attitude_rate_xy_radps, std::max(std::abs(w_q.x()), std::abs(w_q.y())), a.t_s);
    raise(report.attitude_rate_z_radps, std::abs(w_q.z()), a.t_s);
  }

  // A relative slack of 1e-9 absorbs the round-off of limits met exactly.
  auto over = [&](const char* name, const ValueAt& worst, double bound, double slack = 1e-9, double absolute = 0.0) {
    if (bound > 0.0 && worst.value > bound * (1.0 + slack) + absolute)
      report.violations.push_back({name, worst.time_s, worst.value, bound});
  };
  over("max_speed_mps", report.max_speed_mps, limits.max_speed_mps);
  over("max_accel_mps2", report.max_accel_mps2, limits.max_accel_mps2);
  over("thrust_max_mps2", report.thrust_max_mps2, limits.thrust_max_mps2);
  if (report.thrust_min_mps2.value < limits.thrust_min_mps2 * (1.0 - 1e-9))
    report.violations.push_back({"thrust_min_mps2", report.thrust_min_mps2.time_s, report.thrust_min_mps2.value, limits.thrust_min_mps2});
  over("max_rate_xy_radps", report.max_rate_xy_radps, limits.max_rate_xy_radps);
  over("max_rate_z_radps", report.max_rate_z_radps, limits.max_rate_z_radps);
  over("attitude_rate_xy_radps", report.attitude_rate_xy_radps, limits.max_rate_xy_radps, kAttitudeRateSlack, 0.01);
  over("attitude_rate_z_radps", report.attitude_rate_z_radps, limits.max_rate_z_radps, kAttitudeRateSlack, 0.01);
  return report;
}

}  // namespace coni::trajectories
