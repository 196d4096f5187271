#pragma once
// A smooth scalar function of time at one instant: its value and first three derivatives.
// Target motions are written as compositions of jets, so that velocity, acceleration,
// body rate and angular acceleration come out exact instead of by differencing.
#include <array>
#include <cmath>

namespace coni::sim {

struct Jet {
  std::array<double, 4> d{};  // d[k] = k-th time derivative

  static Jet constant(double value) { return {{value, 0.0, 0.0, 0.0}}; }
  static Jet time(double t_s) { return {{t_s, 1.0, 0.0, 0.0}}; }
  double value() const { return d[0]; }
  // The derivative as a jet; its third derivative is unknown (NaN, so misuse shows).
  Jet derivative() const { return {{d[1], d[2], d[3], std::nan("")}}; }
};

inline Jet operator+(const Jet& a, const Jet& b) { return {{a.d[0] + b.d[0], a.d[1] + b.d[1], a.d[2] + b.d[2], a.d[3] + b.d[3]}}; }
inline Jet operator-(const Jet& a, const Jet& b) { return {{a.d[0] - b.d[0], a.d[1] - b.d[1], a.d[2] - b.d[2], a.d[3] - b.d[3]}}; }
inline Jet operator-(const Jet& a) { return {{-a.d[0], -a.d[1], -a.d[2], -a.d[3]}}; }
inline Jet operator*(double s, const Jet& a) { return {{s * a.d[0], s * a.d[1], s * a.d[2], s * a.d[3]}}; }
inline Jet operator+(const Jet& a, double s) { return {{a.d[0] + s, a.d[1], a.d[2], a.d[3]}}; }
// Leibniz: (ab)^(n) = sum_k C(n,k) a^(k) b^(n-k).
inline Jet operator*(const Jet& a, const Jet& b) {
  return {{a.d[0] * b.d[0],
           a.d[1] * b.d[0] + a.d[0] * b.d[1],
           a.d[2] * b.d[0] + 2.0 * a.d[1] * b.d[1] + a.d[0] * b.d[2],
           a.d[3] * b.d[0] + 3.0 * a.d[2] * b.d[1] + 3.0 * a.d[1] * b.d[2] + a.d[0] * b.d[3]}};
}

// g(f) from g's value and derivatives at f's value (Faa di Bruno to third order).
inline Jet compose(double g0, double g1, double g2, double g3, const Jet& f) {
  const double f1 = f.d[1], f2 = f.d[2], f3 = f.d[3];
  return {{g0, g1 * f1, g2 * f1 * f1 + g1 * f2, g3 * f1 * f1 * f1 + 3.0 * g2 * f1 * f2 + g1 * f3}};
}
inline Jet sin(const Jet& f) {
  const double s = std::sin(f.d[0]), c = std::cos(f.d[0]);
  return compose(s, c, -s, -c, f);
}
inline Jet cos(const Jet& f) {
  const double s = std::sin(f.d[0]), c = std::cos(f.d[0]);
  return compose(c, -s, -c, s, f);
}

}  // namespace coni::sim
