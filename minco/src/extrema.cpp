#include "coni/minco/extrema.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <unsupported/Eigen/Polynomials>

#include "coni/common/physics.hpp"

namespace coni::minco {
namespace {

double evaluate(const Eigen::VectorXd& c, double t) {
  double value = 0.0;
  for (Eigen::Index k = c.size() - 1; k >= 0; --k) value = value * t + c(k);
  return value;
}

// Ascending polynomials in the normalised time s = tau / T of one piece, up to degree 12.
struct Poly {
  std::array<double, 13> c{};
  int size = 1;
};

Poly multiply(const Poly& a, const Poly& b) {
  Poly out;
  out.size = a.size + b.size - 1;
  for (int i = 0; i < a.size; ++i)
    for (int j = 0; j < b.size; ++j) out.c[i + j] += a.c[i] * b.c[j];
  return out;
}

Poly add(const Poly& a, const Poly& b, double scale_b = 1.0) {
  Poly out;
  out.size = std::max(a.size, b.size);
  for (int i = 0; i < out.size; ++i) out.c[i] = (i < a.size ? a.c[i] : 0.0) + scale_b * (i < b.size ? b.c[i] : 0.0);
  return out;
}

// The `order`-th time derivative of one axis of a piece, as a polynomial in s.
Poly derivative(const Eigen::Matrix<double, 6, 3>& c, double T, int order, int axis) {
  Poly out;
  out.size = 6 - order;
  double scale = 1.0;
  for (int j = order; j < 6; ++j) {
    double falling = 1.0;
    for (int k = 0; k < order; ++k) falling *= j - k;
    out.c[j - order] = falling * c(j, axis) * scale;
    scale *= T;
  }
  return out;
}

Eigen::VectorXd toVector(const Poly& p) { return Eigen::Map<const Eigen::VectorXd>(p.c.data(), p.size); }

double value(const Poly& p, double s) {
  double v = 0.0;
  for (int k = p.size - 1; k >= 0; --k) v = v * s + p.c[k];
  return v;
}

// Thrust vector a - g, per axis, and the polynomials of one piece the tilt needs.
struct PiecePolys {
  Poly f[3], j[3];
};

PiecePolys piecePolys(const Trajectory& trajectory, int piece) {
  const Eigen::Matrix<double, 6, 3> c = trajectory.pieceCoefficients(piece);
  const double T = trajectory.durations()[piece];
  PiecePolys out;
  for (int axis = 0; axis < 3; ++axis) {
    out.f[axis] = derivative(c, T, 2, axis);
    out.j[axis] = derivative(c, T, 3, axis);
  }
  out.f[2].c[0] += kGravity_mps2;
  return out;
}

Poly squaredNorm(const Poly v[3]) { return add(add(multiply(v[0], v[0]), multiply(v[1], v[1])), multiply(v[2], v[2])); }

// N = |j x f|^2 and D = |f|^4 of one piece.
void tiltPolys(const PiecePolys& p, Poly& N, Poly& D) {
  Poly cross[3];
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    cross[axis] = add(multiply(p.j[u], p.f[w]), multiply(p.j[w], p.f[u]), -1.0);
  }
  N = squaredNorm(cross);
  const Poly f2 = squaredNorm(p.f);
  D = multiply(f2, f2);
}

}  // namespace

Extremum polynomialMaximum(const Eigen::VectorXd& c_t, double duration) {
  // In s = t / duration, so that the root finder sees coefficients of one scale.
  Eigen::VectorXd c = c_t;
  double scale = 1.0;
  for (Eigen::Index k = 0; k < c.size(); ++k, scale *= duration) c(k) *= scale;
  Extremum best{evaluate(c, 0.0), 0.0};
  auto consider = [&](double s) {
    if (!(s >= 0.0 && s <= 1.0)) return;
    const double value = evaluate(c, s);
    if (value > best.value) best = {value, s * duration};
  };
  consider(1.0);
  // The derivative, with negligible leading coefficients dropped so the solver sees its true degree.
  Eigen::VectorXd derivative(std::max<Eigen::Index>(1, c.size() - 1));
  derivative.setZero();
  for (Eigen::Index k = 1; k < c.size(); ++k) derivative(k - 1) = k * c(k);
  const double magnitude = derivative.cwiseAbs().maxCoeff();
  if (magnitude == 0.0) return best;
  Eigen::Index degree = derivative.size() - 1;
  while (degree > 0 && std::abs(derivative(degree)) <= 1e-14 * magnitude) --degree;
  if (degree == 0) return best;
  if (degree == 1) {
    consider(-derivative(0) / derivative(1));
    return best;
  }
  Eigen::PolynomialSolver<double, Eigen::Dynamic> solver;
  solver.compute(derivative.head(degree + 1));
  // Every root's real part is a candidate: a spurious one only costs an evaluation, and a
  // double root that round-off made complex is not lost.
  for (const auto& root : solver.roots()) consider(root.real());
  return best;
}

Extremum maximumNorm(const Trajectory& trajectory, int order, int axes) {
  Extremum best;
  for (int piece = 0; piece < trajectory.pieces(); ++piece) {
    const Eigen::Matrix<double, 6, 3> c = trajectory.pieceCoefficients(piece);
    const double T = trajectory.durations()[piece];
    Poly squared;
    for (int axis = 0; axis < 3; ++axis) {
      if (!(axes & (1 << axis))) continue;
      const Poly d = derivative(c, T, order, axis);
      squared = add(squared, multiply(d, d));
    }
    const Extremum piece_max = polynomialMaximum(toVector(squared), 1.0);
    if (piece == 0 || piece_max.value > best.value) best = {piece_max.value, trajectory.pieceStart(piece) + piece_max.time_s * T};
  }
  best.value = std::sqrt(std::max(0.0, best.value));
  return best;
}

Extremum thrustExtremum(const Trajectory& trajectory, bool maximum) {
  Extremum best;
  for (int piece = 0; piece < trajectory.pieces(); ++piece) {
    Poly squared = squaredNorm(piecePolys(trajectory, piece).f);
    if (!maximum)
      for (int k = 0; k < squared.size; ++k) squared.c[k] = -squared.c[k];
    const Extremum piece_max = polynomialMaximum(toVector(squared), 1.0);
    if (piece == 0 || piece_max.value > best.value)
      best = {piece_max.value, trajectory.pieceStart(piece) + piece_max.time_s * trajectory.durations()[piece]};
  }
  best.value = std::sqrt(std::max(0.0, maximum ? best.value : -best.value));
  return best;
}

TiltExcess tiltRateExcess(const Trajectory& trajectory, double rate_radps) {
  TiltExcess best;
  best.excess = -INFINITY;
  for (int piece = 0; piece < trajectory.pieces(); ++piece) {
    Poly N, D;
    tiltPolys(piecePolys(trajectory, piece), N, D);
    const Poly P = add(N, D, -rate_radps * rate_radps);
    const Extremum piece_max = polynomialMaximum(toVector(P), 1.0);
    if (piece_max.value > best.excess) {
      const double s = piece_max.time_s;
      best.excess = piece_max.value;
      best.time_s = trajectory.pieceStart(piece) + s * trajectory.durations()[piece];
      const double d = value(D, s);
      best.tilt_rate_radps = d > 0.0 ? std::sqrt(std::max(0.0, value(N, s)) / d) : INFINITY;
    }
  }
  return best;
}

Extremum maximumTiltRate(const Trajectory& trajectory) {
  // Dinkelbach: with r below the maximum, the point where N - r^2 D is largest has a larger
  // ratio; at the maximum, max (N - r^2 D) = 0. Start from the pieces' ends.
  double r = 0.0, time = 0.0;
  for (int piece = 0; piece < trajectory.pieces(); ++piece) {
    Poly N, D;
    tiltPolys(piecePolys(trajectory, piece), N, D);
    for (double s : {0.0, 0.5, 1.0}) {
      const double ratio = std::sqrt(std::max(0.0, value(N, s)) / value(D, s));
      if (ratio > r) r = ratio, time = trajectory.pieceStart(piece) + s * trajectory.durations()[piece];
    }
  }
  for (int iteration = 0; iteration < 30; ++iteration) {
    const TiltExcess excess = tiltRateExcess(trajectory, r);
    if (!(excess.tilt_rate_radps > r * (1.0 + 1e-13))) break;
    r = excess.tilt_rate_radps;
    time = excess.time_s;
  }
  return {r, time};
}

TrajectoryExtrema trajectoryExtrema(const Trajectory& trajectory) {
  TrajectoryExtrema extrema;
  extrema.speed_mps = maximumNorm(trajectory, 1, 7);
  extrema.accel_mps2 = maximumNorm(trajectory, 2, 7);
  extrema.horizontal_speed_mps = maximumNorm(trajectory, 1, 3);
  extrema.vertical_speed_mps = maximumNorm(trajectory, 1, 4);
  extrema.horizontal_accel_mps2 = maximumNorm(trajectory, 2, 3);
  extrema.vertical_accel_mps2 = maximumNorm(trajectory, 2, 4);
  extrema.thrust_min_mps2 = thrustExtremum(trajectory, false);
  extrema.thrust_max_mps2 = thrustExtremum(trajectory, true);
  extrema.tilt_rate_radps = maximumTiltRate(trajectory);
  return extrema;
}

}  // namespace coni::minco
