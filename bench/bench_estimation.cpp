// Speed of the relative-state estimator, one control period as the closed loop drives it.
#include <benchmark/benchmark.h>

#include "coni/estimation/relative_state_estimator.hpp"

namespace {

// 10 ms at 100 Hz: two IMU samples (200 Hz), every other period a measurement 50 ms late
// (50 Hz: a roll-back and re-propagation over 10 samples), the command sent, and the output
// predicted 20 ms ahead. A target spinning at 0.4 rad/s, the quadrotor on its axis.
// Arg 0: the filtered frame source; 1: raw; 2: raw with the W-fixed bias (15 error states, as
// the default controller flies it).
void BM_EstimatorControlPeriod(benchmark::State& state) {
  coni::estimation::EstimatorConfig config;
  config.frame_source = state.range(0) == 0 ? "filtered" : "raw";
  config.estimate_world_bias = state.range(0) == 2;
  coni::estimation::RelativeStateEstimator estimator(config, 0.02);
  coni::mpc::FrameMotion imu;
  imu.rate_N_radps = {0.0, 0.0, 0.4};
  coni::mpc::RelativeState measured;
  measured.p_N_m = {0.0, 0.0, 2.0};
  coni::mpc::Command command;
  command.rate_B_radps = {0.0, 0.0, 0.4};
  long k = 0;
  for (auto _ : state) {
    const double t = 0.01 * k;
    estimator.addImu(t - 0.005, imu);
    estimator.addImu(t, imu);
    if (k % 2 == 0) estimator.addMeasurement(t - 0.05, measured, true);
    estimator.addCommand(t + 0.02, command);
    benchmark::DoNotOptimize(estimator.estimate(t));
    ++k;
  }
}
BENCHMARK(BM_EstimatorControlPeriod)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
