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

// The rim's centre line in the body's frame, p(theta) = centre + cos(theta) a + sin(theta) b,
// and the body box's half sizes; the distance f(theta) from the box to the rim point.
struct Rim {
  Eigen::Vector3d centre, a, b, half;
};

// f and its derivative in the angle at the rim point of angle theta (c, s its cosine and
// sine), with F = f^2's first and second derivatives. F is continuously differentiable: each
// axis' excess e_k = max(|p_k| - h_k, 0) enters squared; F' = 2 e.p', F'' = 2 sum over the
// axes in excess of p'_k^2 + e_k p''_k, with p'' = centre - p.
struct RimSample {
  double f, slope;  // f and f' (0 where the rim point is inside the box)
  double dF, ddF;   // F' and F''
};
RimSample rimSample(const Rim& rim, double c, double s) {
  const Eigen::Vector3d p = rim.centre + c * rim.a + s * rim.b, dp = c * rim.b - s * rim.a;
  double squared = 0.0, dF = 0.0, ddF = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double excess = std::abs(p(k)) - rim.half(k);
    if (excess <= 0.0) continue;
    const double e = std::copysign(excess, p(k));
    squared += e * e;
    dF += e * dp(k);
    ddF += dp(k) * dp(k) + e * (rim.centre(k) - p(k));
  }
  const double f = std::sqrt(squared);
  return {f, f > 0.0 ? dF / f : 0.0, 2.0 * dF, 2.0 * ddF};
}

// The rim point at theta_i + delta, |delta| <= 0.2 rad, from theta_i's cosine and sine
// (ci, si): delta's from their Taylor series (the terms left out are below 1e-17), turned by
// theta_i.
RimSample rimSample(const Rim& rim, double ci, double si, double delta) {
  const double d2 = delta * delta;
  constexpr double k2 = 1.0 / 2, k12 = 1.0 / 12, k30 = 1.0 / 30, k56 = 1.0 / 56, k90 = 1.0 / 90;
  constexpr double k6 = 1.0 / 6, k20 = 1.0 / 20, k42 = 1.0 / 42, k72 = 1.0 / 72, k110 = 1.0 / 110;
  const double cd = 1.0 - d2 * k2 * (1.0 - d2 * k12 * (1.0 - d2 * k30 * (1.0 - d2 * k56 * (1.0 - d2 * k90))));
  const double sd = delta * (1.0 - d2 * k6 * (1.0 - d2 * k20 * (1.0 - d2 * k42 * (1.0 - d2 * k72 * (1.0 - d2 * k110)))));
  return rimSample(rim, ci * cd - si * sd, si * cd + ci * sd);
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
  std::function<double(const Pose&)> coarse_bound = nullptr;  // <= exact too, cheaper still (optional)
};

struct Minimum {
  double clearance = kInfinity;
  double time_s = 0.0;
};

// The least clearance over the continuous motion on [first, last] of the poses, to within
// `tolerance`: an interval's clearance cannot fall below its ends' by more than half the
// largest displacement of any body point across it, so intervals whose bound cannot beat the
// best found are skipped and the others halved, best first.
// `travel_m[i]`, `turn_rad[i]`: the distance and the rotation angle from pose i to pose i + 1
// (the angle NaN until first needed), shared by the searches of every object; a half of an
// interval (linear in position, slerp in attitude) travels and turns by half.
// `exact_at[i]`: the exact clearance at pose i (NaN until computed), kept between the
// searches of one object (a ring's whole path, then its passes).
Minimum continuousMinimum(const ObjectTrack& track, const std::vector<Pose>& poses, std::size_t first, std::size_t last,
                          double tolerance, std::vector<double>& values, const std::vector<double>& travel_m,
                          std::vector<double>& turn_rad, std::vector<double>& exact_at) {
  Minimum best;
  auto threshold = [&] { return best.clearance - tolerance; };
  auto coarse = [&](const Pose& pose) { return track.coarse_bound ? track.coarse_bound(pose) : track.lower_bound(pose); };
  // The clearance at a pose, or a bound on it where the bound already shows it cannot beat
  // the best: the coarse bound, then the bound, then the exact value.
  auto value_at = [&](const Pose& pose, double coarse_value, double* known = nullptr) {
    if (coarse_value >= threshold()) return coarse_value;
    if (track.coarse_bound) {
      const double bound = track.lower_bound(pose);
      if (bound >= threshold()) return bound;
    }
    const double exact = known && !std::isnan(*known) ? *known : track.exact(pose);
    if (known) *known = exact;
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
    values[i] = value_at(poses[i], values[i], &exact_at[i]);
  }
  struct Interval {
    Pose a, b;
    double ca, cb, bound, travel_m, turn_rad;
    bool operator<(const Interval& other) const { return bound > other.bound; }  // a min-heap on the bound
  };
  // Best first: the interval that could hold the lowest clearance is split next, so the
  // minimum is found early and most intervals are never split. An interval whose bound
  // cannot beat the best now never will (the best only falls): it is not queued at all.
  std::priority_queue<Interval> queue;
  // `turn` gives the interval's rotation angle (computed only past the first test).
  auto push = [&](const Pose& a, const Pose& b, double ca, double cb, double travel, auto turn) {
    if (std::min(ca, cb) - 0.5 * (travel + M_PI * track.body_radius) >= threshold()) return;  // any rotation
    const double turn_rad = turn();
    const double displacement = travel + turn_rad * track.body_radius;
    if (displacement < tolerance) return;
    const double bound = std::min(ca, cb) - 0.5 * displacement;
    if (bound < threshold()) queue.push(Interval{a, b, ca, cb, bound, travel, turn_rad});
  };
  for (std::size_t i = first; i < last; ++i)
    push(poses[i], poses[i + 1], values[i], values[i + 1], travel_m[i], [&] {
      if (std::isnan(turn_rad[i])) turn_rad[i] = rotationAngleBetween(poses[i].q_NB, poses[i + 1].q_NB);
      return turn_rad[i];
    });
  while (!queue.empty() && queue.top().bound < threshold()) {
    const Interval iv = queue.top();
    queue.pop();
    const Pose mid = interpolate(iv.a, iv.b, 0.5);
    const double cm = value_at(mid, coarse(mid));
    auto half_turn = [&] { return 0.5 * iv.turn_rad; };
    push(iv.a, mid, iv.ca, cm, 0.5 * iv.travel_m, half_turn);
    push(mid, iv.b, cm, iv.cb, 0.5 * iv.travel_m, half_turn);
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
  // box to it over the circle's angle, by branch and bound on spans of angle, then Newton in
  // each one-step span where the distance turns from falling to rising.
  Eigen::Vector3d u, w;
  planeBasis(ring.normal_N, u, w);
  const Eigen::Quaterniond to_body = pose.q_NB.conjugate();
  const double radius = 0.5 * ring.inner_diameter_m + 0.5 * ring.tube_thickness_m;
  const Rim rim{to_body * (ring.centre_N_m - pose.p_N_m), radius * (to_body * u), radius * (to_body * w), 0.5 * body.size_m};
  constexpr int kCoarse = 32;  // spans of the first pass
  constexpr double kCoarseStep = 2.0 * M_PI / kCoarse;
  constexpr double kStep = kCoarseStep / 8;  // the finest span: 2 pi / 256
  static const std::array<Eigen::Vector2d, kCoarse> kCircle = [] {
    std::array<Eigen::Vector2d, kCoarse> circle;
    for (int i = 0; i < kCoarse; ++i) circle[i] = {std::cos(i * kCoarseStep), std::sin(i * kCoarseStep)};
    return circle;
  }();
  // The bound: f = d(p(theta)) with d the distance to the box, convex and 1-Lipschitz, and
  // |p''| = radius, so f(theta + t) >= f(theta) + t f'(theta) - radius t^2 / 2 from each
  // sample. Over a span [0, L] the least of the larger of the two ends' parabolas is at an end
  // (not below the least sample) or where they cross, and their difference is linear in t.
  struct Span {
    double bound;
    int first, last;  // the samples at its ends (in `samples`)
  };
  // The samples that end spans (the coarse ones, then one per halving: at most one per step).
  struct Sample {
    RimSample value;
    double delta;  // the offset from its coarse angle, `base`
    int base;
  };
  std::array<Sample, kCoarse * 8> samples;
  int sampled = 0;
  double least = kInfinity;
  auto evaluate = [&](int base, double delta) {
    const RimSample s = rimSample(rim, kCircle[base].x(), kCircle[base].y(), delta);
    least = std::min(least, s.f);
    return s;
  };
  auto lower = [&](const RimSample& s0, const RimSample& s1, double L) {
    const double slope = s0.slope - s1.slope - radius * L;  // d/dt of q0 - q1 (< 0)
    const double t = -(s0.f - s1.f + s1.slope * L + 0.5 * radius * L * L) / slope;
    if (!(t > 0.0 && t < L)) return std::min(s0.f, s1.f);
    return s0.f + t * (s0.slope - 0.5 * radius * t);
  };
  std::array<Span, kCoarse * 8> spans;  // a min-heap on the bound
  int count = 0;
  auto later = [](const Span& x, const Span& y) { return x.bound > y.bound; };
  // A span's far end is its first sample's base's next coarse angle when it is a coarse one.
  auto width = [&](const Span& span) {
    const double end = samples[span.last].base == samples[span.first].base ? samples[span.last].delta : kCoarseStep;
    return end - samples[span.first].delta;
  };
  auto push = [&](int first, int last) {
    Span span{0.0, first, last};
    span.bound = lower(samples[first].value, samples[last].value, width(span));
    if (span.bound >= least) return;
    spans[count++] = span;
    std::push_heap(spans.begin(), spans.begin() + count, later);
  };
  for (int i = 0; i < kCoarse; ++i) {
    samples[sampled] = {rimSample(rim, kCircle[i].x(), kCircle[i].y()), 0.0, i};
    least = std::min(least, samples[sampled++].value.f);
  }
  for (int i = 0; i < kCoarse; ++i) push(i, (i + 1) % kCoarse);
  // Newton's refinement stops at an angle step of 1e-10 rad per metre of radius (the golden
  // section it replaced stopped at that bracket); the value's error there is second order.
  const double tolerance = 1e-10 / std::max(1.0, radius);
  while (count > 0 && spans[0].bound < least && least > 0.0) {
    const Span span = spans[0];
    std::pop_heap(spans.begin(), spans.begin() + count--, later);
    const int base = samples[span.first].base;
    const double d0 = samples[span.first].delta, L = width(span), d1 = d0 + L;
    const RimSample& s0 = samples[span.first].value;
    const RimSample& s1 = samples[span.last].value;
    if (L > 1.5 * kStep) {  // halve
      const double middle = d0 + 0.5 * L;
      samples[sampled] = {evaluate(base, middle), middle, base};
      const int m = sampled++;
      push(span.first, m);
      push(m, span.last);
      continue;
    }
    // One step: a minimum inside only where f turns from falling to rising (one turning point
    // in a step, as the scan this replaced assumed); Newton on F' kept inside the sign bracket,
    // halving it where a step would leave it or not shrink it fast enough (rtsafe).
    if (!(s0.dF < 0.0 && s1.dF > 0.0)) continue;
    double fall = d0, rise = d1;
    const bool from_start = s0.f <= s1.f;
    double x = from_start ? fall : rise, g = from_start ? s0.dF : s1.dF;
    double curvature = from_start ? s0.ddF : s1.ddF, dx_old = L, dx = L;
    for (int k = 0; k < 100; ++k) {
      const double newton = curvature > 0.0 ? x - g / curvature : kInfinity;
      dx_old = dx;
      if (!((newton - fall) * (newton - rise) < 0.0) || std::abs(2.0 * g) > std::abs(dx_old * curvature)) {
        dx = 0.5 * (rise - fall);
        x = fall + dx;
      } else {
        dx = x - newton;
        x = newton;
      }
      const RimSample s = evaluate(base, x);
      g = s.dF, curvature = s.ddF;
      if (std::abs(dx) < tolerance || g == 0.0) break;
      (g < 0.0 ? fall : rise) = x;
    }
  }
  return least - 0.5 * ring.tube_thickness_m;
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
  // A landing is judged up to its touchdown, the first pose of the contact with the landing
  // target that ends the path: beyond it the quadrotor sits on the pad (coni fly stops there;
  // a reference's last samples sink into it). Its final approach, the poses before it within
  // the margin of the target, must come that close to whatever the pad stands on.
  const BoxConfig* target = nullptr;
  for (const BoxConfig& box : scene.boxes)
    if (box.landing_target) target = &box;
  TouchdownReport& touchdown = report.touchdown;
  touchdown.allowed = options.landing && target;
  std::size_t end = poses.size() - 1, approach = end + 1;  // judged: [0, end]; the margin: [0, approach)
  if (touchdown.allowed && boxClearance(scene.body, poses[end], *target) <= 0.0) {
    while (end > 0 && boxClearance(scene.body, poses[end - 1], *target) <= 0.0) --end;
    approach = end;
    while (approach > 0 && boxClearance(scene.body, poses[approach - 1], *target) < scene.margin_m) --approach;
    touchdown.reached = true;
    touchdown.object = target->name;
    touchdown.time_s = poses[end].t_s;
    touchdown.approach_time_s = poses[approach].t_s;
  }
  const double unknown = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> values(poses.size()), travel_m(poses.size(), 0.0), turn_rad(poses.size(), unknown), exact_at(poses.size());
  for (std::size_t i = 0; i + 1 < poses.size(); ++i) travel_m[i] = (poses[i + 1].p_N_m - poses[i].p_N_m).norm();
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
    std::fill(exact_at.begin(), exact_at.end(), unknown);
    const Minimum overall = continuousMinimum(track, poses, 0, end, options.tolerance_m, values, travel_m, turn_rad, exact_at);
    RingReport r{ring.name, ring.required, {}, overall.clearance, overall.time_s};
    note(ring.name, overall);

    // Passes: the centre crosses the ring's plane (an exact orientation test) inside the opening.
    const Kernel::Plane_3 plane(Point(ring.centre_N_m.x(), ring.centre_N_m.y(), ring.centre_N_m.z()),
                                Kernel::Vector_3(ring.normal_N.x(), ring.normal_N.y(), ring.normal_N.z()));
    auto side = [&](const Pose& pose) { return plane.oriented_side(Point(pose.p_N_m.x(), pose.p_N_m.y(), pose.p_N_m.z())); };
    const double slab = body_radius + 0.5 * ring.tube_thickness_m;
    CGAL::Oriented_side next = side(poses[0]);  // each pose's side once
    for (std::size_t i = 0; i < end; ++i) {
      const CGAL::Oriented_side s0 = next, s1 = side(poses[i + 1]);
      next = s1;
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
      while (last < end && in_slab(last)) ++last;
      const Minimum pass = continuousMinimum(track, poses, first, last, options.tolerance_m, values, travel_m, turn_rad, exact_at);
      r.passes.push_back({crossing.t_s, std::min(pass.clearance, ringClearance(scene.body, crossing, ring)), radial});
    }
    report.rings.push_back(r);
  }

  for (const BoxConfig& box : scene.boxes) {
    const Obb object{box.centre_N_m, quaternionFromRotationVector(box.rotation_N_rad).toRotationMatrix(), 0.5 * box.size_m};
    const Eigen::Vector3d body_half = 0.5 * scene.body.size_m;
    ObjectTrack track{[&](const Pose& pose) { return boxDistance({pose.p_N_m, pose.q_NB.toRotationMatrix(), body_half}, object); },
                      [&](const Pose& pose) {
                        return separatingAxisBound(pose.p_N_m, pose.q_NB.toRotationMatrix(), body_half, object.centre,
                                                   object.axes, object.half);
                      },
                      body_radius,
                      // The gap between the box and the body's bounding sphere.
                      [&](const Pose& pose) { return pointObbDistance(pose.p_N_m, object) - body_radius; }};
    std::fill(exact_at.begin(), exact_at.end(), unknown);
    auto least = [&](std::size_t last) {  // over [0, last]; none for an empty range
      return last == std::size_t(-1) ? Minimum{}
                                     : continuousMinimum(track, poses, 0, last, options.tolerance_m, values, travel_m, turn_rad, exact_at);
    };
    // The target's contact at the touchdown is the landing, not a contact: up to the pose before it.
    const Minimum m = least(&box == target && touchdown.reached ? end - 1 : end);
    const Minimum margin = approach > end ? m : least(approach - 1);
    report.boxes.push_back({box.name, m.clearance, m.time_s, margin.clearance, margin.time_s});
    note(box.name, m);
  }
  return report;
}

}  // namespace coni::geometry
