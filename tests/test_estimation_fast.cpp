// The estimator's structured covariance products against the dense ones they replaced
// (tests/reference/plain_estimator.cpp): the same inputs, the same estimates to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "coni/common/rotation.hpp"
#include "coni/estimation/error_state.hpp"
#include "coni/estimation/relative_state_estimator.hpp"
#include "coni/mpc/kernel_isa.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "reference/plain_estimator.hpp"

namespace coni::estimation {
namespace {

// Relative to the value's scale (at least 1): the products sum in another order, so each
// entry may differ by a few units in the last place, amplified by the filter's recursion over
// a few hundred steps; 1e-12 leaves three orders of magnitude above what was seen.
constexpr double kTolerance = 1e-12;

double scaledDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return ((a - b).array().abs() / a.array().abs().max(1.0)).maxCoeff();
}

FilterState someState(std::mt19937& random) {
  std::normal_distribution<double> normal;
  FilterState s;
  for (int i = 0; i < 6; ++i) s.x(i) = normal(random);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(normal(random), normal(random), 1.0).normalized()));
  s.x.segment<4>(6) = toWxyz(q);
  s.bias_N_mps2 = 0.3 * Eigen::Vector3d(normal(random), normal(random), normal(random));
  s.world_bias_N_mps2 = 0.5 * Eigen::Vector3d(normal(random), normal(random), normal(random));
  return s;
}

TEST(EstimatorFast, PredictStepEqualsTheDenseTransition) {
  // The transition Phi formed from A's blocks is the dense out * A * in to round-off, and the
  // state is the same computation.
  std::mt19937 random(7);
  for (int trial = 0; trial < 20; ++trial) {
    const FilterState s = someState(random);
    mpc::FrameMotion frame;
    frame.specific_force_N_mps2 = {0.3, -0.2, 9.9};
    frame.rate_N_radps = {0.05 * trial, -0.1, 0.7};
    frame.angular_accel_N_radps2 = {0.0, 0.2, -0.1};
    const mpc::InputVector u(9.5 + 0.1 * trial, 0.3, -0.2, 0.1);
    ErrorMatrix fast, plain;
    const FilterState a = predictStep(s, u, frame, 0.005, &fast);
    const FilterState b = plain::predictStep(s, u, frame, 0.005, &plain);
    EXPECT_EQ(a.x, b.x);
    EXPECT_LE(scaledDifference(fast, plain), 1e-14) << trial;
  }
}

TEST(EstimatorFast, PropagateCovarianceEqualsTheDenseProduct) {
  // P = Phi P Phi' by blocks against the dense triple product, on a random covariance, in
  // both kernel variants; the result exactly symmetric.
  const mpc::KernelIsa chosen = mpc::kernelIsa();
  for (const mpc::KernelIsa isa : {mpc::KernelIsa::kBaseline, mpc::KernelIsa::kAvx2Fma}) {
  if (!mpc::setKernelIsa(isa)) continue;
  std::mt19937 random(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const FilterState s = someState(random);
    mpc::FrameMotion frame;
    frame.rate_N_radps = {0.1, 0.2, 0.7};
    ErrorMatrix Phi;
    predictStep(s, mpc::InputVector(9.81, 0.1, 0.2, 0.3), frame, 0.005, &Phi);
    ErrorMatrix L;
    for (int i = 0; i < kErrorSize * kErrorSize; ++i) L(i) = normal(random);
    ErrorMatrix P = L * L.transpose();
    const ErrorMatrix dense = Phi * P * Phi.transpose();
    propagateCovariance(Phi, P);
    EXPECT_LE(scaledDifference(P, dense), 1e-14) << mpc::kernelIsaName(isa) << " " << trial;
    EXPECT_EQ(P, P.transpose());
  }
  }
  mpc::setKernelIsa(chosen);
}

// A random covariance of the filter's scales (position and velocity variances about 1e-2,
// attitude 1e-3, biases 1, correlated), exactly symmetric as the filter keeps it.
ErrorMatrix someCovariance(std::mt19937& random) {
  std::normal_distribution<double> normal;
  ErrorMatrix L;
  for (int i = 0; i < kErrorSize * kErrorSize; ++i) L(i) = normal(random);
  ErrorVector scale;
  scale << Eigen::VectorXd::Constant(6, 0.1), Eigen::VectorXd::Constant(3, 0.03), Eigen::VectorXd::Constant(6, 1.0);
  const ErrorMatrix A = scale.asDiagonal() * L;
  const ErrorMatrix P = A * A.transpose() / kErrorSize;
  return 0.5 * (P + P.transpose());
}

TEST(EstimatorFast, KalmanUpdateEqualsTheDenseJosephForm) {
  // The update on the arrays (Cholesky, substitutions, the Joseph form by its lower triangle,
  // the attitude's re-expression by blocks) against H formed and the dense products, with and
  // without velocity, in both kernel variants: the same state and covariance to round-off,
  // the covariance exactly symmetric; a gate below the innovation's length refuses it and
  // changes nothing.
  const mpc::KernelIsa chosen = mpc::kernelIsa();
  for (const mpc::KernelIsa isa : {mpc::KernelIsa::kBaseline, mpc::KernelIsa::kAvx2Fma}) {
    if (!mpc::setKernelIsa(isa)) continue;
    std::mt19937 random(5);
    std::normal_distribution<double> normal;
    for (int trial = 0; trial < 40; ++trial) {
      const bool with_velocity = trial % 2 == 0;
      const FilterState s = someState(random);
      const ErrorMatrix P = someCovariance(random);
      Eigen::Matrix<double, 9, 1> y, r2;
      for (int i = 0; i < 9; ++i) y(i) = 0.05 * normal(random);
      r2 << Eigen::Vector3d::Constant(6.25e-4), Eigen::Vector3d::Constant(6.25e-4), Eigen::Vector3d::Constant(1.9e-3);
      if (!with_velocity) r2.segment<3>(3) = r2.segment<3>(6);  // p, then the attitude
      FilterState fast_s = s, plain_s = s;
      ErrorMatrix fast_P = P, plain_P = P;
      ASSERT_TRUE(kalmanUpdate(fast_s, fast_P, with_velocity, y, r2, 1e300));
      ASSERT_TRUE(plain::kalmanUpdate(plain_s, plain_P, with_velocity, y, r2, 1e300));
      // Entries of order 1 after a subtraction of terms of order 1: a few units of 1e-16.
      EXPECT_LE(scaledDifference(fast_P, plain_P), 1e-13) << mpc::kernelIsaName(isa) << " " << trial;
      EXPECT_LE(scaledDifference(fast_s.x, plain_s.x), 1e-14) << trial;
      EXPECT_LE(scaledDifference(fast_s.bias_N_mps2, plain_s.bias_N_mps2), 1e-14) << trial;
      EXPECT_LE(scaledDifference(fast_s.world_bias_N_mps2, plain_s.world_bias_N_mps2), 1e-14) << trial;
      EXPECT_EQ(fast_P, fast_P.transpose()) << trial;
      FilterState gated_s = s;
      ErrorMatrix gated_P = P;
      EXPECT_FALSE(kalmanUpdate(gated_s, gated_P, with_velocity, 100.0 * y, r2, 10.0)) << trial;
      EXPECT_EQ(gated_P, P);
      EXPECT_EQ(gated_s.x, s.x);
    }
  }
  mpc::setKernelIsa(chosen);
}

TEST(EstimatorFast, FollowRateJumpEqualsTheDenseProduct) {
  // J P J' by the (v, p) block's rows and their mirror against J formed: the same to
  // round-off, exactly symmetric; v moved by -jump x p exactly as before.
  std::mt19937 random(9);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const FilterState s = someState(random);
    const ErrorMatrix P = someCovariance(random);
    const Eigen::Vector3d jump = 0.02 * Eigen::Vector3d(normal(random), normal(random), normal(random));
    FilterState fast_s = s, plain_s = s;
    ErrorMatrix fast_P = P, plain_P = P;
    followRateJump(fast_s, fast_P, jump);
    plain::followRateJump(plain_s, plain_P, jump);
    EXPECT_EQ(fast_s.x, plain_s.x);
    EXPECT_LE(scaledDifference(fast_P, plain_P), 1e-14) << trial;
    EXPECT_EQ(fast_P, fast_P.transpose());
  }
}

TEST(EstimatorFast, FiniteFilterFindsEveryNonFiniteValue) {
  // One NaN or infinity anywhere in the covariance, the state or either bias makes the filter
  // non-finite; finite values of any size do not.
  std::mt19937 random(13);
  const FilterState s = someState(random);
  ErrorMatrix P = someCovariance(random);
  P(3, 4) = 1e300;
  EXPECT_TRUE(finiteFilter(s, P));
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    for (int i = 0; i < kErrorSize * kErrorSize; ++i) {
      ErrorMatrix Q = P;
      Q(i) = bad;
      EXPECT_FALSE(finiteFilter(s, Q)) << i;
    }
    for (int i = 0; i < mpc::kStateSize + 6; ++i) {
      FilterState t = s;
      if (i < mpc::kStateSize) t.x(i) = bad;
      else if (i < mpc::kStateSize + 3) t.bias_N_mps2(i - mpc::kStateSize) = bad;
      else t.world_bias_N_mps2(i - mpc::kStateSize - 3) = bad;
      EXPECT_FALSE(finiteFilter(t, P)) << i;
    }
  }
}

// A flight's inputs, made up and seeded: IMU at 200 Hz with a turning, accelerating frame,
// measurements at 100 Hz `latency_s` late with noise, some outliers (the gate's rejections),
// a rejection streak (a re-anchor), an IMU gap (a reset), commands at 100 Hz.
struct Scenario {
  EstimatorConfig config;
  double forward_delay_s = 0.02;
  Eigen::Vector3d drag_B_per_s = Eigen::Vector3d::Zero();
  double latency_s = 0.02;
  bool has_velocity = true;
  // IMU and measurement stamps from one clock, as the simulator's: a measurement's stamp is
  // bit for bit an IMU sample's, and its roll-back restarts from that node's prior.
  bool one_clock = false;
};

template <class Estimator>
std::vector<EstimatorOutput> fly(const Scenario& scenario) {
  Estimator estimator(scenario.config, scenario.forward_delay_s, scenario.drag_B_per_s);
  std::mt19937 random(3);
  std::normal_distribution<double> normal;
  std::vector<EstimatorOutput> outputs;
  for (int k = 0; k < 400; ++k) {  // 4 s of 10 ms periods
    const double t = 0.01 * k;
    for (int i = 1; i >= 0; --i) {
      const double ts = scenario.one_clock ? 0.005 * (2 * k - i) : t - 0.005 * i;
      if (ts > 2.0 && ts < 2.15) continue;  // an IMU gap longer than max_imu_gap_s: a reset
      mpc::FrameMotion imu;
      imu.specific_force_N_mps2 = {0.4 * std::sin(ts), 0.7 * std::cos(0.7 * ts), 9.81 + 0.2 * std::sin(3 * ts)};
      imu.rate_N_radps = {0.05 * std::sin(2 * ts), 0.03, 0.71 + 0.2 * std::sin(ts)};
      estimator.addImu(ts, imu);
    }
    const double stamp =
        scenario.one_clock ? 0.005 * (2 * k - std::lround(scenario.latency_s / 0.005)) : t - scenario.latency_s;
    mpc::RelativeState measured;
    measured.p_N_m = Eigen::Vector3d(-1.0 + 0.3 * std::sin(stamp), 0.2 * std::cos(stamp), 2.0) +
                     0.02 * Eigen::Vector3d(normal(random), normal(random), normal(random));
    measured.v_N_mps = Eigen::Vector3d(0.3 * std::cos(stamp), -0.2 * std::sin(stamp), 0.0) +
                       0.02 * Eigen::Vector3d(normal(random), normal(random), normal(random));
    measured.q_NB = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * std::sin(stamp), Eigen::Vector3d::UnitX()));
    if (k % 37 == 0) measured.p_N_m.x() += 3.0;              // an outlier
    if (k >= 300 && k < 320) measured.p_N_m.y() += 4.0;      // a streak: rejected until re-anchored
    estimator.addMeasurement(stamp, measured, scenario.has_velocity);
    mpc::Command command;
    command.thrust_mps2 = 9.81 + 0.5 * std::sin(t);
    command.rate_B_radps = {0.1 * std::sin(2 * t), -0.1 * std::cos(t), 0.4};
    outputs.push_back(estimator.estimate(t));
    estimator.addCommand(t + scenario.forward_delay_s, command);
  }
  return outputs;
}

void expectSameFlight(const Scenario& scenario, const std::string& name) {
  const std::vector<EstimatorOutput> fast = fly<RelativeStateEstimator>(scenario);
  const std::vector<EstimatorOutput> plain = fly<plain::RelativeStateEstimator>(scenario);
  ASSERT_EQ(fast.size(), plain.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < fast.size(); ++k) {
    const EstimatorOutput& a = fast[k];
    const EstimatorOutput& b = plain[k];
    ASSERT_EQ(a.status, b.status) << name << " period " << k;
    ASSERT_EQ(a.counts.measurements_accepted, b.counts.measurements_accepted) << name << " period " << k;
    ASSERT_EQ(a.counts.measurements_rejected, b.counts.measurements_rejected) << name << " period " << k;
    ASSERT_EQ(a.counts.resets, b.counts.resets) << name << " period " << k;
    ASSERT_EQ(a.t_s, b.t_s);
    worst = std::max(worst, scaledDifference(a.state.toVector(), b.state.toVector()));
    worst = std::max(worst, scaledDifference(a.specific_force_bias_N_mps2, b.specific_force_bias_N_mps2));
    worst = std::max(worst, scaledDifference(a.world_bias_N_mps2, b.world_bias_N_mps2));
    worst = std::max(worst, scaledDifference(a.covariance_diagonal, b.covariance_diagonal));
    worst = std::max(worst, scaledDifference(a.frame.specific_force_N_mps2, b.frame.specific_force_N_mps2));
  }
  EXPECT_LE(worst, kTolerance) << name;
  char worst_text[32];
  std::snprintf(worst_text, sizeof worst_text, "%.3g", worst);
  ::testing::Test::RecordProperty(name + " " + mpc::kernelIsaName(mpc::kernelIsa()), worst_text);
  // The scenario reaches every path it is meant to: accepted, rejected, re-anchored, reset.
  EXPECT_GT(fast.back().counts.measurements_rejected, 10) << name;
  EXPECT_GE(fast.back().counts.resets, 2) << name;
}

TEST(EstimatorFast, EstimatesEqualThePlainEstimatorsOverAFlight) {
  // The default preset's filter (filtered frame, the W-fixed bias, rotor drag), and the
  // library's variants: raw frame, no biases, measurements without velocity, 50 ms late; on
  // each kernel variant this CPU has (the covariance propagation is built for both).
  const mpc::KernelIsa chosen = mpc::kernelIsa();
  for (const mpc::KernelIsa isa : {mpc::KernelIsa::kBaseline, mpc::KernelIsa::kAvx2Fma}) {
    if (!mpc::setKernelIsa(isa)) continue;
    SCOPED_TRACE(mpc::kernelIsaName(isa));
  Scenario preset;
  preset.config = onboard::controllerPreset("default").estimator.filter;
  preset.drag_B_per_s = {0.3, 0.3, 0.1};
  expectSameFlight(preset, "default preset");
  Scenario raw = preset;
  raw.config.frame_source = "raw";
  raw.latency_s = 0.05;
  expectSameFlight(raw, "raw frame, 50 ms late");
  Scenario one_clock = preset;
  one_clock.one_clock = true;
  expectSameFlight(one_clock, "default preset, one clock");
  one_clock.config.frame_source = "raw";
  one_clock.latency_s = 0.05;
  expectSameFlight(one_clock, "raw frame, 50 ms late, one clock");
  Scenario plain_filter;  // the library's first tuning, written out: narrow rate noise, no W-fixed bias
  plain_filter.config.rate_noise_radps_rthz = 0.03;
  plain_filter.config.estimate_world_bias = false;
  plain_filter.config.estimate_bias = false;
  plain_filter.has_velocity = false;
  expectSameFlight(plain_filter, "no bias, no velocity");
  }
  mpc::setKernelIsa(chosen);
}

}  // namespace
}  // namespace coni::estimation
