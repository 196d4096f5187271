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

#include "coni/common/rotation.hpp"

namespace coni::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using DistanceTraits = CGAL::Polytope_distance_d_traits_3<Kernel, CGAL::Gmpzf, double>;
using PolytopeDistance = CGAL::Polytope_distance_d<DistanceTraits>;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::vector<Point> corners(const Eigen::Vector3d& centre, const Eigen::Quaterniond& rotation, const Eigen::Vector3d& size) {
  std::vector<Point> points;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local(((i & 1) ? 0.5 : -0.5) * size.x(), ((i & 2) ? 0.5 : -0.5) * size.y(),
                                ((i & 4) ? 0.5 : -0.5) * size.z());
    const Eigen::Vector3d world = centre + rotation * local;
    points.emplace_back(world.x(), world.y(), world.z());
  }
  return points;
}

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
  std::vector<std::size_t> order;
  for (std::size_t i = first; i <= last; ++i) {
    values[i] = track.lower_bound(poses[i]);
    order.push_back(i);
  }
  // Exact values in the order of the bounds, until no bound can beat the best: the others
  // keep their bounds, which are all the interval bounds below need.
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return values[x] < values[y]; });
  for (std::size_t i : order) {
    if (values[i] >= best.clearance - tolerance) break;
    values[i] = track.exact(poses[i]);
    if (values[i] < best.clearance) best = {values[i], poses[i].t_s};
  }
  auto value_at = [&](const Pose& pose) {
    const double bound = track.lower_bound(pose);
    if (bound >= best.clearance - tolerance) return bound;
    const double exact = track.exact(pose);
    if (exact < best.clearance) best = {exact, pose.t_s};
    return exact;
  };
  struct Interval {
    Pose a, b;
    double ca, cb, bound;
    bool operator<(const Interval& other) const { return bound > other.bound; }  // a min-heap on the bound
  };
  auto make = [&](const Pose& a, const Pose& b, double ca, double cb) {
    const double displacement =
        (b.p_N_m - a.p_N_m).norm() + rotationAngleBetween(a.q_NB, b.q_NB) * track.body_radius;
    return Interval{a, b, ca, cb, displacement < tolerance ? kInfinity : std::min(ca, cb) - 0.5 * displacement};
  };
  // Best first: the interval that could hold the lowest clearance is split next, so the
  // minimum is found early and most intervals are never split.
  std::priority_queue<Interval> queue;
  for (std::size_t i = first; i < last; ++i) queue.push(make(poses[i], poses[i + 1], values[i], values[i + 1]));
  while (!queue.empty() && queue.top().bound < best.clearance - tolerance) {
    const Interval iv = queue.top();
    queue.pop();
    const Pose mid = interpolate(iv.a, iv.b, 0.5);
    const double cm = value_at(mid);
    queue.push(make(iv.a, mid, iv.ca, cm));
    queue.push(make(mid, iv.b, cm, iv.cb));
  }
  return best;
}

// A lower bound on the distance of two oriented boxes: the largest gap between their
// projections on the 15 separating axes (a projection never lengthens a distance).
double separatingAxisBound(const Eigen::Vector3d& centre_a, const Eigen::Matrix3d& axes_a, const Eigen::Vector3d& half_a,
                           const Eigen::Vector3d& centre_b, const Eigen::Matrix3d& axes_b, const Eigen::Vector3d& half_b) {
  const Eigen::Vector3d d = centre_b - centre_a;
  double gap = 0.0;
  auto test = [&](const Eigen::Vector3d& axis) {
    const double length = axis.norm();
    if (length < 1e-9) return;
    const Eigen::Vector3d L = axis / length;
    const double reach = half_a.dot((axes_a.transpose() * L).cwiseAbs()) + half_b.dot((axes_b.transpose() * L).cwiseAbs());
    gap = std::max(gap, std::abs(d.dot(L)) - reach);
  };
  for (int i = 0; i < 3; ++i) {
    test(axes_a.col(i));
    test(axes_b.col(i));
    for (int j = 0; j < 3; ++j) test(axes_a.col(i).cross(axes_b.col(j)));
  }
  return gap;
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
  auto distance = [&](double theta) { return pointBoxDistance(centre + std::cos(theta) * a + std::sin(theta) * b, half); };
  constexpr int kScan = 256;
  constexpr double kStep = 2.0 * M_PI / kScan;
  std::array<double, kScan> scan;
  for (int i = 0; i < kScan; ++i) scan[i] = distance(i * kStep);
  double best = kInfinity;
  for (int i = 0; i < kScan; ++i) {
    const double here = scan[i], before = scan[(i + kScan - 1) % kScan], after = scan[(i + 1) % kScan];
    if (here > before || here > after) continue;  // not a local minimum of the scan
    double lo = (i - 1) * kStep, hi = (i + 1) * kStep;
    const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo), f1 = distance(x1), f2 = distance(x2);
    for (int k = 0; k < 80 && hi - lo > 1e-13; ++k) {
      if (f1 < f2) {
        hi = x2, x2 = x1, f2 = f1, x1 = hi - golden * (hi - lo), f1 = distance(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2, x2 = lo + golden * (hi - lo), f2 = distance(x2);
      }
    }
    best = std::min({best, here, f1, f2});
  }
  return best - 0.5 * ring.tube_thickness_m;
}

double boxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box) {
  const std::vector<Point> p = corners(pose.p_N_m, pose.q_NB, body.size_m);
  const std::vector<Point> q = corners(box.centre_N_m, quaternionFromRotationVector(box.rotation_N_rad), box.size_m);
  // Exact: the distance of two convex hulls as a quotient of exact numbers (Gmpzf).
  const PolytopeDistance distance(p.begin(), p.end(), q.begin(), q.end());
  const double squared = CGAL::to_double(distance.squared_distance_numerator()) /
                         CGAL::to_double(distance.squared_distance_denominator());
  return std::sqrt(std::max(0.0, squared));
}

ClearanceReport checkClearance(const Scene& scene, const std::vector<Pose>& poses, const ClearanceOptions& options) {
  ClearanceReport report;
  report.min_clearance_m = kInfinity;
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
    const Eigen::Matrix3d box_axes = quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix();
    const Eigen::Vector3d body_half = 0.5 * scene.body.size_m, box_half = 0.5 * box.size_m;
    ObjectTrack track{[&](const Pose& pose) { return boxClearance(scene.body, pose, box); },
                      [&](const Pose& pose) {
                        return separatingAxisBound(pose.p_N_m, pose.q_NB.toRotationMatrix(), body_half, box.centre_N_m,
                                                   box_axes, box_half);
                      },
                      body_radius};
    const Minimum m = continuousMinimum(track, poses, 0, poses.size() - 1, options.tolerance_m, values);
    report.boxes.push_back({box.name, m.clearance, m.time_s});
    note(box.name, m);
  }
  return report;
}

}  // namespace coni::geometry
