// The one translation unit that includes CGAL.
#include "coni/geometry/clearance.hpp"

#include <algorithm>
#include <cmath>
#include <array>
#include <functional>
#include <limits>
#include <queue>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Gmpzf.h>
#include <CGAL/Polytope_distance_d.h>
#include <CGAL/Polytope_distance_d_traits_3.h>

#include "coni/common/config.hpp"
#include "coni/common/rotation.hpp"

namespace coni::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using DistanceTraits = CGAL::Polytope_distance_d_traits_3<Kernel, CGAL::Gmpzf, double>;
using PolytopeDistance = CGAL::Polytope_distance_d<DistanceTraits>;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Boxes proven apart by at least this (the separating-axis bound) get the double-precision
// distance; closer, touching or overlapping ones CGAL's exact one (docs/scene.md).
constexpr double kExactBelow_m = 1e-6;
// Poses farther from the target than this are refused (docs/scene.md).
constexpr double kMaxPose_m = 1e5;
// No coordinate beyond this reaches CGAL (scenes and poses are refused far below it).
constexpr double kMaxCoordinate_m = 1e6;


// Distance from a point given in a box's own frame to the box (zero inside).
double pointBoxDistance(const Eigen::Vector3d& local, const Eigen::Vector3d& half) {
  return (local.cwiseAbs() - half).cwiseMax(0.0).norm();
}

double halfDiagonal(const Eigen::Vector3d& size) { return 0.5 * size.norm(); }

// An orthonormal pair spanning the plane perpendicular to n.
void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d& u, Eigen::Vector3d& w) {
  u = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  w = n.cross(u);
}

// Distance from a point to a ring's tube surface (negative inside the tube).
double pointRingClearance(const Eigen::Vector3d& point, const RingConfig& ring) {
  const Eigen::Vector3d d = point - ring.centre_N_m;
  const double z = d.dot(ring.normal_N);
  const double rho = (d - z * ring.normal_N).norm();
  const double radius = 0.5 * ring.inner_diameter_m + 0.5 * ring.tube_thickness_m;  // of the tube's centre line
  return std::hypot(rho - radius, z) - 0.5 * ring.tube_thickness_m;
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  return {a.t_s + s * (b.t_s - a.t_s), a.p_N_m + s * (b.p_N_m - a.p_N_m), a.q_NB.slerp(s, b.q_NB)};
}

// The clearance to one object along the path, with a cheap lower bound that spares the
// exact computation wherever the bound already shows a pose cannot be the closest.
struct ObjectTrack {
  std::function<double(const Pose&)> exact;
  std::function<double(const Pose&)> lower_bound;  // <= exact, cheap
  double body_radius;
  std::function<double(const Pose&)> coarse_bound = nullptr;  // <= lower_bound, cheaper still (optional)
};

struct Minimum {
  double clearance = kInfinity;
  double time_s = 0.0;
};

// The least clearance over the continuous motion on [first, last] of the poses, to within
// `tolerance`: an interval's clearance cannot fall below its ends' by more than half the
// largest displacement of any body point across it, so intervals whose bound cannot beat the
// best found are skipped and the others halved, best first.
Minimum continuousMinimum(const ObjectTrack& track, const std::vector<Pose>& poses, std::size_t first, std::size_t last,
                          double tolerance, std::vector<double>& values) {
  Minimum best;
  auto threshold = [&] { return best.clearance - tolerance; };
  auto coarse = [&](const Pose& pose) { return track.coarse_bound ? track.coarse_bound(pose) : track.lower_bound(pose); };
  // The clearance at a pose, or a bound on it where the bound already shows it cannot beat
  // the best: the coarse bound, then the bound, then the exact value.
  auto value_at = [&](const Pose& pose, double coarse_value) {
    if (coarse_value >= threshold()) return coarse_value;
    if (track.coarse_bound) {
      const double bound = track.lower_bound(pose);
      if (bound >= threshold()) return bound;
    }
    const double exact = track.exact(pose);
    if (exact < best.clearance) best = {exact, pose.t_s};
    return exact;
  };
  // Exact values in the order of the coarse bounds (a heap: only the first few are taken),
  // until no bound can beat the best: the others keep their bounds, which are all the
  // interval bounds below need.
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(last - first + 1);
  for (std::size_t i = first; i <= last; ++i) {
    values[i] = coarse(poses[i]);
    order.emplace_back(values[i], i);
  }
  auto later = [](const auto& x, const auto& y) { return x.first > y.first; };
  std::make_heap(order.begin(), order.end(), later);
  while (!order.empty() && order.front().first < threshold()) {
    const std::size_t i = order.front().second;
    std::pop_heap(order.begin(), order.end(), later);
    order.pop_back();
    values[i] = value_at(poses[i], values[i]);
  }
  struct Interval {
    Pose a, b;
    double ca, cb, bound;
    bool operator<(const Interval& other) const { return bound > other.bound; }  // a min-heap on the bound
  };
  // Best first: the interval that could hold the lowest clearance is split next, so the
  // minimum is found early and most intervals are never split. An interval whose bound
  // cannot beat the best now never will (the best only falls): it is not queued at all.
  std::priority_queue<Interval> queue;
  auto push = [&](const Pose& a, const Pose& b, double ca, double cb) {
    const double travel = (b.p_N_m - a.p_N_m).norm();
    if (std::min(ca, cb) - 0.5 * (travel + M_PI * track.body_radius) >= threshold()) return;  // any rotation
    const double displacement = travel + rotationAngleBetween(a.q_NB, b.q_NB) * track.body_radius;
    if (displacement < tolerance) return;
    const double bound = std::min(ca, cb) - 0.5 * displacement;
    if (bound < threshold()) queue.push(Interval{a, b, ca, cb, bound});
  };
  for (std::size_t i = first; i < last; ++i) push(poses[i], poses[i + 1], values[i], values[i + 1]);
  while (!queue.empty() && queue.top().bound < threshold()) {
    const Interval iv = queue.top();
    queue.pop();
    const Pose mid = interpolate(iv.a, iv.b, 0.5);
    const double cm = value_at(mid, coarse(mid));
    push(iv.a, mid, iv.ca, cm);
    push(mid, iv.b, cm, iv.cb);
  }
  return best;
}

// A lower bound on the distance of two oriented boxes: the largest gap between their
// projections on the 15 separating axes (a projection never lengthens a distance), with B
// expressed in A's frame (Gottschalk's OBB test; each cross axis a_i x b_j normalised by its
// length, computed from the rotation's entries, and skipped when the edges are parallel).
double separatingAxisBound(const Eigen::Vector3d& centre_a, const Eigen::Matrix3d& axes_a, const Eigen::Vector3d& half_a,
                           const Eigen::Vector3d& centre_b, const Eigen::Matrix3d& axes_b, const Eigen::Vector3d& half_b) {
  const Eigen::Matrix3d R = axes_a.transpose() * axes_b, absR = R.cwiseAbs();
  const Eigen::Vector3d t = axes_a.transpose() * (centre_b - centre_a);
  double gap = 0.0;
  for (int i = 0; i < 3; ++i) gap = std::max(gap, std::abs(t(i)) - half_a(i) - absR.row(i).dot(half_b));
  for (int j = 0; j < 3; ++j) gap = std::max(gap, std::abs(t.dot(R.col(j))) - absR.col(j).dot(half_a) - half_b(j));
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double length = std::sqrt(R(i1, j) * R(i1, j) + R(i2, j) * R(i2, j));  // |a_i x b_j|
      if (length < 1e-9) continue;
      const double reach = half_a(i1) * absR(i2, j) + half_a(i2) * absR(i1, j) + half_b(j1) * absR(i, j2) + half_b(j2) * absR(i, j1);
      gap = std::max(gap, (std::abs(t(i2) * R(i1, j) - t(i1) * R(i2, j)) - reach) / length);
    }
  }
  return gap;
}

// An oriented box: centre, axes (columns), half edge lengths.
struct Obb {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;
  Eigen::Vector3d half;
};

Eigen::Vector3d corner(const Obb& box, int i) {
  const Eigen::Vector3d local((i & 1) ? box.half.x() : -box.half.x(), (i & 2) ? box.half.y() : -box.half.y(),
                              (i & 4) ? box.half.z() : -box.half.z());
  return box.centre + box.axes * local;
}

std::vector<Point> corners(const Obb& box) {
  std::vector<Point> points;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c = corner(box, i);
    points.emplace_back(c.x(), c.y(), c.z());
  }
  return points;
}

double pointObbDistance(const Eigen::Vector3d& point, const Obb& box) {
  return pointBoxDistance(box.axes.transpose() * (point - box.centre), box.half);
}

// Squared distance of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection
// 5.1.9): the closest parameters, clamped to the segments.
double segmentSquaredDistance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                              const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r), c = d1.dot(r), b = d1.dot(d2);
  const double denominator = a * e - b * b;  // >= 0, zero for parallel segments
  double s = denominator > 0.0 ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return (p1 + s * d1 - p2 - t * d2).squaredNorm();
}

// The distance of two disjoint boxes: the closest pair of points of two convex polytopes
// can always be taken with one of them a vertex, or both on edges. 16 vertex-box and 144
// edge-edge distances; an edge pair is skipped when its bounding spheres are already farther
// apart than the best so far.
double featureDistance(const Obb& a, const Obb& b) {
  std::array<Eigen::Vector3d, 8> ca, cb;
  for (int i = 0; i < 8; ++i) ca[i] = corner(a, i), cb[i] = corner(b, i);
  double best = kInfinity;
  for (int i = 0; i < 8; ++i) best = std::min({best, pointObbDistance(ca[i], b), pointObbDistance(cb[i], a)});
  struct Edge {
    Eigen::Vector3d from, to, middle;
    double radius;
  };
  auto edges = [](const std::array<Eigen::Vector3d, 8>& c) {
    std::array<Edge, 12> out;
    int n = 0;
    for (int i = 0; i < 8; ++i)
      for (int k = 0; k < 3; ++k)
        if (!(i & (1 << k))) {
          const Eigen::Vector3d& from = c[i];
          const Eigen::Vector3d& to = c[i | (1 << k)];
          out[n++] = {from, to, 0.5 * (from + to), 0.5 * (to - from).norm()};
        }
    return out;
  };
  const std::array<Edge, 12> ea = edges(ca), eb = edges(cb);
  double best_squared = best * best;
  for (const Edge& x : ea)
    for (const Edge& y : eb) {
      const double apart = (x.middle - y.middle).norm() - x.radius - y.radius;
      if (apart > 0.0 && apart * apart >= best_squared) continue;
      best_squared = std::min(best_squared, segmentSquaredDistance(x.from, x.to, y.from, y.to));
    }
  return std::sqrt(best_squared);
}

double exactBoxDistance(const Obb& a, const Obb& b);
double boxDistance(const Obb& a, const Obb& b);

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

double boxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box) {
  const Obb a{pose.p_N_m, pose.q_NB.normalized().toRotationMatrix(), 0.5 * body.size_m};
  const Obb b{box.centre_N_m, quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix(), 0.5 * box.size_m};
  return boxDistance(a, b);
}

namespace {

double exactBoxDistance(const Obb& a, const Obb& b) {
  // CGAL's exact arithmetic (Gmpzf) converts every coordinate exactly: a non-finite or
  // absurd one (1e155 and more) ends in a floating-point trap, so none gets there.
  for (const Obb* box : {&a, &b}) {
    const double reach = box->centre.cwiseAbs().maxCoeff() + box->half.norm();
    if (!(reach <= kMaxCoordinate_m) || !box->axes.allFinite())
      throw InputError("clearance: a box reaches " + std::to_string(reach) + " m from N's origin (at most " +
                       std::to_string(kMaxCoordinate_m) + " m)");
  }
  const std::vector<Point> p = corners(a), q = corners(b);
  // Exact: the distance of two convex hulls as a quotient of exact numbers (Gmpzf).
  const PolytopeDistance distance(p.begin(), p.end(), q.begin(), q.end());
  const double squared = CGAL::to_double(distance.squared_distance_numerator()) /
                         CGAL::to_double(distance.squared_distance_denominator());
  return std::sqrt(std::max(0.0, squared));
}

double boxDistance(const Obb& a, const Obb& b) {
  // The separating-axis bound proves the boxes apart by at least `gap`; from kExactBelow_m
  // apart on, the distance is the least over vertex-box and edge-edge pairs, in doubles.
  const double gap = separatingAxisBound(a.centre, a.axes, a.half, b.centre, b.axes, b.half);
  if (gap >= kExactBelow_m && a.centre.allFinite() && b.centre.allFinite()) return featureDistance(a, b);
  return exactBoxDistance(a, b);
}

}  // namespace

double exactBoxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box) {
  const Obb a{pose.p_N_m, pose.q_NB.normalized().toRotationMatrix(), 0.5 * body.size_m};
  const Obb b{box.centre_N_m, quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix(), 0.5 * box.size_m};
  return exactBoxDistance(a, b);
}

ClearanceReport checkClearance(const Scene& scene, const std::vector<Pose>& poses, const ClearanceOptions& options) {
  ClearanceReport report;
  report.min_clearance_m = kInfinity;
  // The poses' range: nothing a quadrotor flies relative to its target, and far inside what
  // the interval search and CGAL handle.
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose& pose = poses[i];
    const bool fine = std::isfinite(pose.t_s) && (pose.p_N_m.cwiseAbs().array() <= kMaxPose_m).all() &&
                      pose.q_NB.coeffs().allFinite() && std::abs(pose.q_NB.norm() - 1.0) < 1e-3;
    if (fine) continue;  // the message (two number formats) only for a pose that is refused
    const std::string at = "pose " + std::to_string(i) + " (t_s " + std::to_string(pose.t_s) + ")";
    requireField(std::isfinite(pose.t_s), at + ": t_s", "finite", pose.t_s);
    for (int k = 0; k < 3; ++k)
      requireField(std::abs(pose.p_N_m(k)) <= kMaxPose_m, at + ": p_N_m", "within 1e5 m of the target", pose.p_N_m(k));
    requireField(pose.q_NB.coeffs().allFinite() && std::abs(pose.q_NB.norm() - 1.0) < 1e-3, at + ": q_NB", "a unit quaternion (norm within 1e-3 of 1)",
                 pose.q_NB.norm());
  }
  if (poses.empty()) return report;
  const double body_radius = halfDiagonal(scene.body.size_m);
  std::vector<double> values(poses.size());
  auto note = [&](const std::string& name, const Minimum& m) {
    if (m.clearance < report.min_clearance_m) {
      report.min_clearance_m = m.clearance;
      report.closest_object = name;
      report.closest_time_s = m.time_s;
    }
    if (m.clearance <= 0.0) report.contacts.push_back({name, m.time_s, m.clearance});
  };

  for (const RingConfig& ring : scene.rings) {
    ObjectTrack track{[&](const Pose& pose) { return ringClearance(scene.body, pose, ring); },
                      [&](const Pose& pose) { return pointRingClearance(pose.p_N_m, ring) - body_radius; }, body_radius};
    const Minimum overall = continuousMinimum(track, poses, 0, poses.size() - 1, options.tolerance_m, values);
    RingReport r{ring.name, ring.required, {}, overall.clearance, overall.time_s};
    note(ring.name, overall);

    // Passes: the centre crosses the ring's plane (an exact orientation test) inside the opening.
    const Kernel::Plane_3 plane(Point(ring.centre_N_m.x(), ring.centre_N_m.y(), ring.centre_N_m.z()),
                                Kernel::Vector_3(ring.normal_N.x(), ring.normal_N.y(), ring.normal_N.z()));
    auto side = [&](const Pose& pose) { return plane.oriented_side(Point(pose.p_N_m.x(), pose.p_N_m.y(), pose.p_N_m.z())); };
    const double slab = body_radius + 0.5 * ring.tube_thickness_m;
    for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
      const CGAL::Oriented_side s0 = side(poses[i]), s1 = side(poses[i + 1]);
      if (s0 == s1 || s1 == CGAL::ON_ORIENTED_BOUNDARY) continue;  // a touch at a pose counts once, from the next interval
      const double d0 = (poses[i].p_N_m - ring.centre_N_m).dot(ring.normal_N);
      const double d1 = (poses[i + 1].p_N_m - ring.centre_N_m).dot(ring.normal_N);
      const double fraction = d0 == d1 ? 0.0 : d0 / (d0 - d1);
      const Pose crossing = interpolate(poses[i], poses[i + 1], fraction);
      const Eigen::Vector3d offset = crossing.p_N_m - ring.centre_N_m;
      const double radial = (offset - offset.dot(ring.normal_N) * ring.normal_N).norm();
      if (radial >= 0.5 * ring.inner_diameter_m) continue;  // crossed the plane outside the ring
      // The poses around the crossing while the body reaches into the ring's slab.
      std::size_t first = i, last = i + 1;
      auto in_slab = [&](std::size_t k) { return std::abs((poses[k].p_N_m - ring.centre_N_m).dot(ring.normal_N)) < slab; };
      while (first > 0 && in_slab(first)) --first;
      while (last + 1 < poses.size() && in_slab(last)) ++last;
      const Minimum pass = continuousMinimum(track, poses, first, last, options.tolerance_m, values);
      r.passes.push_back({crossing.t_s, std::min(pass.clearance, ringClearance(scene.body, crossing, ring)), radial});
    }
    report.rings.push_back(r);
  }

  for (const BoxConfig& box : scene.boxes) {
    const Obb object{box.centre_N_m, quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix(), 0.5 * box.size_m};
    const Eigen::Vector3d body_half = 0.5 * scene.body.size_m;
    const double object_radius = object.half.norm();
    ObjectTrack track{[&](const Pose& pose) { return boxDistance({pose.p_N_m, pose.q_NB.toRotationMatrix(), body_half}, object); },
                      [&](const Pose& pose) {
                        return separatingAxisBound(pose.p_N_m, pose.q_NB.toRotationMatrix(), body_half, object.centre,
                                                   object.axes, object.half);
                      },
                      body_radius,
                      // The bounding spheres' gap.
                      [&](const Pose& pose) { return (pose.p_N_m - object.centre).norm() - body_radius - object_radius; }};
    const Minimum m = continuousMinimum(track, poses, 0, poses.size() - 1, options.tolerance_m, values);
    report.boxes.push_back({box.name, m.clearance, m.time_s});
    note(box.name, m);
  }
  return report;
}

}  // namespace coni::geometry
