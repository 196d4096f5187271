// The author pipeline end to end: shipped specs, the reference file format, the check, and
// the errors a user meets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>

#include "coni/common/error.hpp"
#include "coni/common/reference.hpp"
#include "coni/common/rotation.hpp"
#include "coni/trajectories/check.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni::trajectories {
namespace {

const std::string kSpecs = std::string(CONI_SOURCE_DIR) + "/trajectories/";

AuthorResult authorShipped(const std::string& name, const std::vector<ConfigOverride>& overrides = {}) {
  return author(loadSpec(kSpecs + name + ".yaml", overrides), name);
}

std::string errorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

class ShippedSpec : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedSpec, AuthorsAFeasibleReferenceThatReadsBackBitForBit) {
  const AuthorResult result = authorShipped(GetParam());
  const Reference& reference = result.reference;
  EXPECT_TRUE(checkReference(reference, CheckLimits{reference.max_speed_mps, reference.max_accel_mps2}).feasible());
  const Reference read = parseReference(formatReference(reference), "memory");
  ASSERT_EQ(read.samples.size(), reference.samples.size());
  for (std::size_t k = 0; k < read.samples.size(); ++k) {
    EXPECT_EQ(read.samples[k].t_s, reference.samples[k].t_s);
    EXPECT_EQ(read.samples[k].p_N_m, reference.samples[k].p_N_m);
    EXPECT_EQ(read.samples[k].q_NB.coeffs(), reference.samples[k].q_NB.coeffs());
    EXPECT_EQ(read.samples[k].rate_B_radps, reference.samples[k].rate_B_radps);
  }
  EXPECT_EQ(read.periodic, reference.periodic);
  EXPECT_EQ(read.duration_s, reference.duration_s);
  // Samples every 0.01 s, and the quaternion never flips sign between rows.
  for (std::size_t k = 1; k < reference.samples.size(); ++k) {
    EXPECT_LE(reference.samples[k].t_s - reference.samples[k - 1].t_s, 0.01 + 1e-9);
    EXPECT_GT(reference.samples[k].q_NB.coeffs().dot(reference.samples[k - 1].q_NB.coeffs()), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Specs, ShippedSpec, ::testing::Values("landing", "orbit", "figure8"));

TEST(Landing, StartsAtItsStartAndTouchesDownLevelAndAtRest) {
  const Reference reference = authorShipped("landing", {{"start.position", "[-3.3, 0, 2]"}}).reference;
  const ReferenceSample &first = reference.samples.front(), &last = reference.samples.back();
  EXPECT_LT((first.p_N_m - Eigen::Vector3d(-3.3, 0.0, 2.0)).norm(), 1e-12);
  EXPECT_LT(last.p_N_m.norm(), 1e-9);
  EXPECT_LT(last.v_N_mps.norm(), 1e-9);
  EXPECT_LT(rotationAngleBetween(last.q_NB, Eigen::Quaterniond::Identity()), 1e-9);  // level, yaw 0
  EXPECT_NEAR(last.thrust_mps2, 9.81, 1e-9);
  EXPECT_NE(reference.spec.find("landing"), std::string::npos);
}

TEST(Orbit, ClosesOnItselfAndFacesTheTarget) {
  const Reference reference = authorShipped("orbit").reference;
  EXPECT_TRUE(reference.periodic);
  for (const ReferenceSample& s : reference.samples) {
    EXPECT_NEAR(s.p_N_m.head<2>().norm(), 1.5, 0.05);  // a circle of radius 1.5 m, to 5 cm
    const Eigen::Vector3d forward = s.q_NB * Eigen::Vector3d::UnitX();
    EXPECT_GT(forward.head<2>().normalized().dot(-s.p_N_m.head<2>().normalized()), 1.0 - 1e-9);
  }
}

TEST(Figure8, CrossesEachRingCentreAlongItsNormal) {
  const AuthorResult result = authorShipped("figure8");
  const minco::Trajectory& trajectory = result.plan.trajectory;
  const struct {
    Eigen::Vector3d centre, normal;
  } rings[] = {{{1.3, 0.0, 1.0}, {1, 0, 0}}, {{-1.3, 0.0, 1.0}, {1, 0, 0}}, {{0.0, 1.0, 1.0}, {0, 1, 0}}, {{0.0, -1.0, 1.0}, {0, 1, 0}}};
  for (const auto& ring : rings) {
    double closest = 1e9, alignment = 0.0;
    for (double t = 0.0; t < trajectory.duration(); t += 1e-3) {
      const double distance = (trajectory.evaluate(t, 0) - ring.centre).norm();
      if (distance < closest) {
        closest = distance;
        alignment = std::abs(trajectory.evaluate(t, 1).normalized().dot(ring.normal));
      }
    }
    EXPECT_LT(closest, 1e-3) << ring.centre.transpose();   // a waypoint: passed exactly, sampled to 1 ms
    EXPECT_GT(alignment, 0.99) << ring.centre.transpose();  // within 8 degrees of the normal
  }
}

TEST(Spec, OverridesReplaceFieldsAndUnknownKeysAreErrors) {
  const TrajectorySpec spec = loadSpec(kSpecs + "landing.yaml", {{"limits.max_speed_mps", "0.8"}});
  EXPECT_EQ(spec.limits.max_speed_mps, 0.8);
  EXPECT_NE(errorOf([] { loadSpec(kSpecs + "landing.yaml", {{"limits.max_sped_mps", "1"}}); }).find("unknown key 'limits.max_sped_mps'"),
            std::string::npos);
}

TEST(Spec, MalformedSpecsNameTheFieldAndValue) {
  auto load = [](const std::vector<ConfigOverride>& overrides) { return errorOf([&] { author(loadSpec(kSpecs + "landing.yaml", overrides), "t"); }); };
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[3.0]"}}).find("time.durations_s: 1 durations for 1 waypoints: expected 2"), std::string::npos);
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[3.0, -1]"}}).find("time.durations_s[1]: must be > 0, got -1"), std::string::npos);
  EXPECT_NE(load({{"waypoints", "[]"}, {"goal.position", "[-4, 0, 2]"}}).find("goal.position: equals start.position"), std::string::npos);
  EXPECT_NE(load({{"start.velocity", "[2, 0, 0]"}}).find("limits.max_speed_mps: 1.2 is below the start's 2"), std::string::npos);
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[1, 1]"}}).find("with the fixed durations"), std::string::npos);
  EXPECT_NE(load({{"yaw.mode", "spin"}}).find("yaw.mode: unknown mode 'spin'"), std::string::npos);
  EXPECT_NE(load({{"limits.max_accel_mps2", "-1"}}).find("limits.max_accel_mps2: must be >= 0"), std::string::npos);
}

TEST(ReferenceFile, ReaderNamesTheLineOfTheFirstFault) {
  const std::string good = formatReference(authorShipped("landing").reference);
  auto fault = [&](const std::string& text) { return errorOf([&] { parseReference(text, "ref.csv"); }); };
  // Cut off mid-row: the last line has no end.
  EXPECT_NE(fault(good.substr(0, good.size() - 7)).find("cut off mid-row"), std::string::npos);
  // A row with a field missing (line 11 is the first sample: 9 header lines and the columns).
  std::string text = good;
  const std::size_t row = text.find('\n', text.find("\n", text.find(kReferenceColumns)) + 1);
  const std::size_t comma = text.rfind(',', row);
  text.erase(comma, row - comma);
  EXPECT_NE(fault(text).find("ref.csv:11: expected 18 values, got 17"), std::string::npos) << fault(text);
  EXPECT_NE(fault("t,px\n").find("format"), std::string::npos);
  std::string columns = good;
  columns.replace(columns.find(kReferenceColumns), 4, "t,pX");
  EXPECT_NE(fault(columns).find("columns: expected"), std::string::npos);
  std::string not_finite = good;
  not_finite.replace(not_finite.find('\n', not_finite.find(kReferenceColumns)) + 1, 1, "nan");
  EXPECT_NE(fault(not_finite).find("ref.csv:11: column 1"), std::string::npos) << fault(not_finite);
  std::string bad_quaternion = good;
  const std::size_t line11 = bad_quaternion.find('\n', bad_quaternion.find(kReferenceColumns)) + 1;
  std::size_t field = line11;
  for (int i = 0; i < 7; ++i) field = bad_quaternion.find(',', field) + 1;
  const std::size_t field_end = bad_quaternion.find(',', field);
  bad_quaternion = bad_quaternion.substr(0, field) + "2" + bad_quaternion.substr(field_end);  // qw = 2
  EXPECT_NE(fault(bad_quaternion).find("ref.csv:11: quaternion"), std::string::npos) << fault(bad_quaternion);
}

TEST(Check, ReportsEachBrokenLimitWithItsTimeAndValue) {
  const Reference reference = authorShipped("orbit").reference;
  CheckLimits limits;
  limits.max_rate_z_radps = 0.1;
  limits.thrust_max_mps2 = 9.82;
  limits.max_speed_mps = 0.5;
  const CheckReport report = checkReference(reference, limits);
  EXPECT_FALSE(report.feasible());
  ASSERT_EQ(report.violations.size(), 3u);
  for (const Violation& v : report.violations) {
    EXPECT_GT(v.value, v.bound);
    bool found = false;  // the reported value stands in the file at the reported time
    for (const ReferenceSample& s : reference.samples) found = found || s.t_s == v.time_s;
    EXPECT_TRUE(found) << v.limit;
  }
  // The samples miss the true maximum (1.0, the authored limit) by O(dt^2): 1e-5 at 0.01 s.
  EXPECT_LE(report.max_speed_mps.value, 1.0);
  EXPECT_NEAR(report.max_speed_mps.value, 1.0, 1e-5);
}

TEST(ReferenceFile, WritingIsAtomicAndReadingAMissingFileNamesIt) {
  const std::string path = ::testing::TempDir() + "coni_ref.csv";
  writeReference(path, authorShipped("orbit").reference);
  EXPECT_EQ(readReference(path).name, "orbit");
  std::remove(path.c_str());
  EXPECT_EQ(errorOf([&] { readReference(path); }), path + ": cannot open file");
}

}  // namespace
}  // namespace coni::trajectories
