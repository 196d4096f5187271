// geometry::ringClearance before its refinement was made fast (plain_ring_clearance.hpp),
// verbatim but for the helpers it used from clearance.cpp's anonymous namespace.
#include "plain_ring_clearance.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace coni::geometry::plain {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double pointBoxDistance(const Eigen::Vector3d& local, const Eigen::Vector3d& half) {
  return (local.cwiseAbs() - half).cwiseMax(0.0).norm();
}

void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d& u, Eigen::Vector3d& w) {
  u = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  w = n.cross(u);
}

}  // namespace

double ringClearance(const BodyConfig& body, const Pose& pose, const RingConfig& ring) {
  // The rim's centre line, a circle, in the body's frame; the least distance from the body
  // box to it, over the circle's angle: a coarse scan, then golden-section refinement of the
  // best brackets to round-off.
  Eigen::Vector3d u, w;
  planeBasis(ring.normal_N, u, w);
  const Eigen::Quaterniond to_body = pose.q_NB.conjugate();
  const Eigen::Vector3d centre = to_body * (ring.centre_N_m - pose.p_N_m);
  const double radius = 0.5 * ring.inner_diameter_m + 0.5 * ring.tube_thickness_m;
  const Eigen::Vector3d a = radius * (to_body * u), b = radius * (to_body * w), half = 0.5 * body.size_m;
  constexpr int kScan = 256;
  constexpr double kStep = 2.0 * M_PI / kScan;
  // The scan's angles are fixed: their cosines and sines once, for every call.
  static const std::array<Eigen::Vector2d, kScan> kCircle = [] {
    std::array<Eigen::Vector2d, kScan> circle;
    for (int i = 0; i < kScan; ++i) circle[i] = {std::cos(i * kStep), std::sin(i * kStep)};
    return circle;
  }();
  // The scan, coarse to fine: every eighth angle first; the distance is `radius`-Lipschitz in
  // the angle, so between two coarse samples it stays above (f_a + f_b - radius * 8 kStep) / 2,
  // and only spans where that bound is below the least coarse sample get their fine samples
  // (the others stay at infinity: they cannot hold the minimum).
  constexpr int kCoarse = 8;
  std::array<double, kScan> scan;
  scan.fill(kInfinity);
  auto sample = [&](int i) { scan[i] = pointBoxDistance(centre + kCircle[i].x() * a + kCircle[i].y() * b, half); };
  double least_coarse = kInfinity;
  for (int i = 0; i < kScan; i += kCoarse) {
    sample(i);
    least_coarse = std::min(least_coarse, scan[i]);
  }
  for (int i = 0; i < kScan; i += kCoarse) {
    const double next = scan[(i + kCoarse) % kScan];
    if (0.5 * (scan[i] + next - radius * kCoarse * kStep) >= least_coarse) continue;
    for (int k = 1; k < kCoarse; ++k) sample(i + k);
  }
  // Golden section to an angle bracket of 1e-10 rad per metre of radius: at a kink of the
  // distance (where the nearest box feature changes) its error is at most that bracket
  // times the radius, 1e-10 m; at a smooth minimum it is second order. The scan's local
  // minima are refined lowest first; the distance is `radius`-Lipschitz in the angle, so a
  // bracket whose samples lie above the best by more than radius * kStep / 2 cannot hold a
  // lower point and is skipped.
  const double bracket = 1e-10 / std::max(1.0, radius);
  std::array<int, kScan> minima;
  int count = 0;
  for (int i = 0; i < kScan; ++i) {
    const double here = scan[i], before = scan[(i + kScan - 1) % kScan], after = scan[(i + 1) % kScan];
    // A local minimum of the scan; the unrefined spans (infinite) cannot hold the minimum.
    if (here < kInfinity && here <= before && here <= after) minima[count++] = i;
  }
  std::sort(minima.begin(), minima.begin() + count, [&](int x, int y) { return scan[x] < scan[y]; });
  const double slack = radius * kStep / 2.0;
  double best = kInfinity;
  for (int m = 0; m < count; ++m) {
    const int i = minima[m];
    if (scan[i] - slack >= best) break;
    // Angles i kStep + delta, |delta| <= kStep: cos and sin of delta from their Taylor series
    // (the terms left out are below 1e-19), turned by the table's cos and sin of i kStep.
    const double ci = kCircle[i].x(), si = kCircle[i].y();
    auto distance = [&](double delta) {
      const double d2 = delta * delta;
      const double cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0))));
      const double sd = delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0 * (1.0 - d2 / 110.0)))));
      return pointBoxDistance(centre + (ci * cd - si * sd) * a + (si * cd + ci * sd) * b, half);
    };
    double lo = -kStep, hi = kStep;
    const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo), f1 = distance(x1), f2 = distance(x2);
    for (int k = 0; k < 80 && hi - lo > bracket; ++k) {
      if (f1 < f2) {
        hi = x2, x2 = x1, f2 = f1, x1 = hi - golden * (hi - lo), f1 = distance(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2, x2 = lo + golden * (hi - lo), f2 = distance(x2);
      }
    }
    best = std::min({best, scan[i], f1, f2});
  }
  return best - 0.5 * ring.tube_thickness_m;
}
}  // namespace coni::geometry::plain
