#include "coni/minco/extrema.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <stdexcept>

#include "coni/common/physics.hpp"

namespace coni::minco {
namespace {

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

namespace {

double horner(const double* c, int n, double s) {
  double v = c[n];
  for (int k = n - 1; k >= 0; --k) v = v * s + c[k];
  return v;
}

// The real roots in (0, 1) of the ascending polynomial c[0..n] (n <= 12), each to round-off.
// Between consecutive roots of the derivative (found the same way, recursively) the
// polynomial is monotone, so each sign change there brackets exactly one root: none is missed,
// and the bracket keeps a safeguarded Newton iteration inside. Negligible leading coefficients
// are dropped so that the degree is the true one.
int rootsInUnit(const double* c, int n, double* roots) {
  double scale = 0.0;
  for (int k = 0; k <= n; ++k) scale = std::max(scale, std::abs(c[k]));
  if (scale == 0.0) return 0;
  while (n > 0 && std::abs(c[n]) <= 1e-14 * scale) --n;
  if (n <= 0) return 0;
  if (n == 1) {
    const double r = -c[0] / c[1];
    if (r > 0.0 && r < 1.0) return roots[0] = r, 1;
    return 0;
  }
  double d[12], critical[12];
  for (int k = 1; k <= n; ++k) d[k - 1] = k * c[k];
  const int m = rootsInUnit(d, n - 1, critical);
  double points[14];
  points[0] = 0.0;
  for (int i = 0; i < m; ++i) points[i + 1] = critical[i];
  points[m + 1] = 1.0;
  int count = 0;
  double f_low = horner(c, n, 0.0);
  for (int i = 0; i <= m; ++i) {
    const double a = points[i], b = points[i + 1];
    const double f_high = horner(c, n, b);
    if (f_low == 0.0 && a > 0.0) {
      roots[count++] = a;  // a root at a critical point (a multiple root)
    } else if ((f_low < 0.0) != (f_high < 0.0) && f_high != 0.0) {
      double lo = a, hi = b, x = 0.5 * (a + b);
      const bool rising = f_low < 0.0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        const double f = horner(c, n, x);
        if (f == 0.0) break;
        ((f < 0.0) == rising ? lo : hi) = x;
        const double slope = horner(d, n - 1, x);
        double next = slope != 0.0 ? x - f / slope : 0.5 * (lo + hi);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (std::abs(next - x) <= 1e-16 * std::max(1.0, std::abs(x)) || hi - lo <= 1e-16) {
          x = next;
          break;
        }
        x = next;
      }
      roots[count++] = x;
    }
    f_low = f_high;
  }
  return count;
}

}  // namespace

Extremum polynomialMaximum(const Eigen::VectorXd& c_t, double duration) {
  // In s = t / duration, so that the coefficients have one scale.
  const int n = static_cast<int>(c_t.size()) - 1;
  if (n < 0 || n > 12) throw std::invalid_argument("polynomialMaximum: degree not in [0, 12]");  // c[n] is read
  double c[13];
  double scale = 1.0;
  for (int k = 0; k <= n; ++k, scale *= duration) c[k] = c_t(k) * scale;
  Extremum best{horner(c, n, 0.0), 0.0};
  auto consider = [&](double s) {
    const double value = horner(c, n, s);
    if (value > best.value) best = {value, s * duration};
  };
  consider(1.0);
  if (n < 1) return best;
  double d[12], critical[12];
  for (int k = 1; k <= n; ++k) d[k - 1] = k * c[k];
  const int m = rootsInUnit(d, n - 1, critical);
  for (int i = 0; i < m; ++i) consider(critical[i]);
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
