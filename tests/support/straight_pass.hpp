#pragma once
// A level pass along x at 2 m height, 0.5 m/s for 6 s: a fixed plan without authoring.
#include "coni/common/reference.hpp"

namespace coni::test {

inline Reference straightPass() {
  Reference reference;
  reference.name = "pass";
  reference.sample_step_s = 0.1;
  reference.duration_s = 6.0;
  for (int k = 0; k <= 60; ++k) {
    ReferenceSample s;
    s.t_s = 0.1 * k;
    s.p_N_m = {-1.5 + 0.05 * k, 0.0, 2.0};
    s.v_N_mps = {0.5, 0.0, 0.0};
    s.thrust_mps2 = 9.81;
    reference.samples.push_back(s);
  }
  return reference;
}

}  // namespace coni::test
