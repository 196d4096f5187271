#include "coni/minco/extrema.hpp"

#include <cmath>

#include <unsupported/Eigen/Polynomials>

namespace coni::minco {
namespace {

double evaluate(const Eigen::VectorXd& c, double t) {
  double value = 0.0;
  for (Eigen::Index k = c.size() - 1; k >= 0; --k) value = value * t + c(k);
  return value;
}

Eigen::VectorXd multiply(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd product = Eigen::VectorXd::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i)
    for (Eigen::Index j = 0; j < b.size(); ++j) product(i + j) += a(i) * b(j);
  return product;
}

}  // namespace

Extremum polynomialMaximum(const Eigen::VectorXd& c, double duration) {
  Extremum best{evaluate(c, 0.0), 0.0};
  auto consider = [&](double t) {
    if (!(t >= 0.0 && t <= duration)) return;
    const double value = evaluate(c, t);
    if (value > best.value) best = {value, t};
  };
  consider(duration);
  // The derivative, with negligible leading coefficients dropped so the solver sees its true degree.
  Eigen::VectorXd derivative(std::max<Eigen::Index>(1, c.size() - 1));
  derivative.setZero();
  for (Eigen::Index k = 1; k < c.size(); ++k) derivative(k - 1) = k * c(k);
  const double scale = derivative.cwiseAbs().maxCoeff();
  if (scale == 0.0) return best;
  Eigen::Index degree = derivative.size() - 1;
  while (degree > 0 && std::abs(derivative(degree)) <= 1e-14 * scale) --degree;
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
    Eigen::VectorXd squared = Eigen::VectorXd::Zero(2 * (6 - order) - 1);
    for (int axis = 0; axis < 3; ++axis) {
      if (!(axes & (1 << axis))) continue;
      Eigen::VectorXd derivative(6 - order);  // ascending coefficients of the order-th derivative
      for (int j = order; j < 6; ++j) {
        double falling = 1.0;
        for (int k = 0; k < order; ++k) falling *= j - k;
        derivative(j - order) = falling * c(j, axis);
      }
      squared += multiply(derivative, derivative);
    }
    const Extremum piece_max = polynomialMaximum(squared, trajectory.durations()[piece]);
    if (piece == 0 || piece_max.value > best.value)
      best = {piece_max.value, trajectory.pieceStart(piece) + piece_max.time_s};
  }
  best.value = std::sqrt(std::max(0.0, best.value));
  return best;
}

TrajectoryExtrema trajectoryExtrema(const Trajectory& trajectory) {
  TrajectoryExtrema extrema;
  extrema.speed_mps = maximumNorm(trajectory, 1, 7);
  extrema.accel_mps2 = maximumNorm(trajectory, 2, 7);
  extrema.horizontal_speed_mps = maximumNorm(trajectory, 1, 3);
  extrema.vertical_speed_mps = maximumNorm(trajectory, 1, 4);
  extrema.horizontal_accel_mps2 = maximumNorm(trajectory, 2, 3);
  extrema.vertical_accel_mps2 = maximumNorm(trajectory, 2, 4);
  return extrema;
}

}  // namespace coni::minco
