#include "coni/minco/banded.hpp"

#include <algorithm>

namespace coni::minco {

void BandedMatrix::resize(int size, int lower_bandwidth, int upper_bandwidth) {
  size_ = size;
  lower_ = lower_bandwidth;
  upper_ = upper_bandwidth;
  band_.setZero(lower_ + upper_ + 1, size_);
}

void BandedMatrix::factorizeLU() {
  BandedMatrix& a = *this;
  for (int k = 0; k < size_; ++k) {
    const int row_end = std::min(k + lower_, size_ - 1), column_end = std::min(k + upper_, size_ - 1);
    const double pivot = a(k, k);
    for (int i = k + 1; i <= row_end; ++i) {
      const double factor = a(i, k) / pivot;
      a(i, k) = factor;
      if (factor == 0.0) continue;
      for (int j = k + 1; j <= column_end; ++j) a(i, j) -= factor * a(k, j);
    }
  }
}

void BandedMatrix::solve(Eigen::Ref<Eigen::MatrixXd> b) const {
  const BandedMatrix& a = *this;
  for (int j = 0; j < size_; ++j) {  // L y = b, L unit lower
    const int end = std::min(j + lower_, size_ - 1);
    for (int i = j + 1; i <= end; ++i) b.row(i) -= a(i, j) * b.row(j);
  }
  for (int j = size_ - 1; j >= 0; --j) {  // U x = y
    b.row(j) /= a(j, j);
    const int begin = std::max(0, j - upper_);
    for (int i = begin; i < j; ++i) b.row(i) -= a(i, j) * b.row(j);
  }
}

void BandedMatrix::solveTransposed(Eigen::Ref<Eigen::MatrixXd> b) const {
  const BandedMatrix& a = *this;
  for (int j = 0; j < size_; ++j) {  // U^T z = b, forward
    b.row(j) /= a(j, j);
    const int end = std::min(j + upper_, size_ - 1);
    for (int i = j + 1; i <= end; ++i) b.row(i) -= a(j, i) * b.row(j);
  }
  for (int j = size_ - 1; j >= 0; --j) {  // L^T x = z, backward, unit diagonal
    const int begin = std::max(0, j - lower_);
    for (int i = begin; i < j; ++i) b.row(i) -= a(j, i) * b.row(j);
  }
}

Eigen::MatrixXd BandedMatrix::toDense() const {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(size_, size_);
  for (int i = 0; i < size_; ++i)
    for (int j = std::max(0, i - lower_); j <= std::min(size_ - 1, i + upper_); ++j) dense(i, j) = (*this)(i, j);
  return dense;
}

}  // namespace coni::minco
