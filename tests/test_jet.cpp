#include <gtest/gtest.h>

#include <cmath>

#include "coni/sim/jet.hpp"

namespace coni::sim {
namespace {

// f(t) = sin(0.7 t^2 + 0.3) * (2 + cos(t)) * t: products and compositions together.
Jet f(const Jet& t) { return sin(0.7 * (t * t) + 0.3) * (cos(t) + 2.0) * t; }

TEST(Jet, DerivativesMatchCentralDifferencesOfTheValue) {
  // Central differences of the next-lower derivative: error O(h^2) * |f'''|, about 1e-8 here.
  const double h = 1e-5;
  for (double t0 : {-1.3, 0.0, 0.4, 2.2}) {
    const Jet at = f(Jet::time(t0)), plus = f(Jet::time(t0 + h)), minus = f(Jet::time(t0 - h));
    for (int k = 1; k <= 3; ++k) {
      const double difference = (plus.d[k - 1] - minus.d[k - 1]) / (2.0 * h);
      EXPECT_NEAR(at.d[k], difference, 1e-6 * std::max(1.0, std::abs(at.d[k]))) << "t " << t0 << " order " << k;
    }
  }
}

TEST(Jet, DerivativeShiftsAndMarksTheUnknownOrder) {
  const Jet t = Jet::time(0.5);
  const Jet s = sin(t);
  const Jet ds = s.derivative();
  EXPECT_DOUBLE_EQ(ds.d[0], std::cos(0.5));
  EXPECT_DOUBLE_EQ(ds.d[2], -std::cos(0.5));
  EXPECT_TRUE(std::isnan(ds.d[3]));
}

}  // namespace
}  // namespace coni::sim
