#pragma once
// A square banded matrix with an in-place LU factorisation (no pivoting) and solves with it
// and with its transpose. O(n p q) to factor, O(n (p + q)) per right-hand side. MINCO's
// system has non-zero pivots by construction, as in GCOPTER.
#include <Eigen/Core>

namespace coni::minco {

class BandedMatrix {
 public:
  BandedMatrix() = default;
  BandedMatrix(int size, int lower_bandwidth, int upper_bandwidth) { resize(size, lower_bandwidth, upper_bandwidth); }
  void resize(int size, int lower_bandwidth, int upper_bandwidth);  // and zero; no allocation when unchanged
  void setZero() { band_.setZero(); }
  int size() const { return size_; }
  // Element (row, column); must lie within the band.
  double& operator()(int row, int column) { return band_(upper_ + row - column, column); }
  double operator()(int row, int column) const { return band_(upper_ + row - column, column); }
  bool inBand(int row, int column) const { return row - column <= lower_ && column - row <= upper_; }

  void factorizeLU();
  // After factorizeLU(): b <- A^-1 b, and b <- A^-T b, column by column.
  void solve(Eigen::Ref<Eigen::MatrixXd> b) const;
  void solveTransposed(Eigen::Ref<Eigen::MatrixXd> b) const;
  Eigen::MatrixXd toDense() const;  // before factorising: for tests

 private:
  int size_ = 0, lower_ = 0, upper_ = 0;
  Eigen::MatrixXd band_;  // (lower + upper + 1) x size
};

}  // namespace coni::minco
