#pragma once
// A matrix of uniform draws in [-1, 1] from a test's own seeded engine. Eigen's Random draws
// from std::rand's global state, so a test's numbers would depend on the tests that ran before
// it in the same process.
#include <random>

#include <Eigen/Core>

namespace coni::test {

template <class Matrix>
Matrix uniformMatrix(std::mt19937_64& engine, Eigen::Index rows, Eigen::Index cols) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = unit(engine);
  return m;
}

inline Eigen::Vector3d uniformVector3(std::mt19937_64& engine) { return uniformMatrix<Eigen::Vector3d>(engine, 3, 1); }

}  // namespace coni::test
