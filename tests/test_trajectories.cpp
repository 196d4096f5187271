// The author pipeline end to end: shipped specs, the reference file format, the check (limits,
// the attitude's own rates, consistency between columns, the seam), every controller limit
// kept at authoring time, a continuous yaw, and the errors and budgets a user meets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>

#include "coni/onboard/onboard_config.hpp"
#include "coni/common/error.hpp"
#include "coni/common/reference.hpp"
#include "coni/common/rotation.hpp"
#include "coni/mpc/ocp.hpp"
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

TEST_P(ShippedSpec, PassesTheCheckWithTheControllersLimitsAndHasNoStepAtALapsSeam) {
  const AuthorResult result = authorShipped(GetParam());
  const Reference& reference = result.reference;
  EXPECT_EQ(result.plan.info.status, minco::PlanStatus::kConverged) << result.plan.info.solver_message;
  CheckLimits controller;  // the controller's thrust and rate bounds, the file's own speed and acceleration
  controller.max_speed_mps = reference.max_speed_mps;
  controller.max_accel_mps2 = reference.max_accel_mps2;
  const CheckReport report = checkReference(reference, controller);
  EXPECT_TRUE(report.feasible()) << (report.violations.empty() ? report.inconsistency->what : report.violations[0].limit);
  if (!reference.periodic) return;
  // Across the seam the thrust and rates change no more than between any two rows near it:
  // the wrap is as smooth as the inside (C4), not a step.
  const auto& s = reference.samples;
  const std::size_t n = s.size();
  auto change = [&](const ReferenceSample& a, const ReferenceSample& b) {
    return std::abs(b.thrust_mps2 - a.thrust_mps2) + (b.rate_B_radps - a.rate_B_radps).norm();
  };
  const double seam = change(s[n - 1], s[0]);
  const double inside = std::max({change(s[n - 3], s[n - 2]), change(s[n - 2], s[n - 1]), change(s[0], s[1]), change(s[1], s[2])});
  // The seam step is a little shorter than sample_step_s; compare per second, with 50 % room.
  const double seam_step = reference.duration_s - s[n - 1].t_s;
  EXPECT_LE(seam / seam_step, 1.5 * inside / reference.sample_step_s + 1e-9) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Specs, ShippedSpec, ::testing::Values("landing", "orbit", "figure8"));

TEST(Limits, TheSpecsThrustAndRateDefaultsAreThePaperVehiclesControllerBounds) {
  const LimitSpec spec;
  const mpc::ControllerConfig controller = onboard::mpcOnVehicle(onboard::OnboardConfig{}, vehicles::loadVehicle("paper"));
  const CheckLimits check;
  EXPECT_EQ(spec.thrust_min_mps2, controller.thrust_min_mps2);
  EXPECT_EQ(spec.thrust_max_mps2, controller.thrust_max_mps2);
  EXPECT_EQ(spec.max_rate_xy_radps, controller.rate_max_xy_radps);
  EXPECT_EQ(spec.max_rate_z_radps, controller.rate_max_z_radps);
  EXPECT_EQ(check.thrust_min_mps2, controller.thrust_min_mps2);
  EXPECT_EQ(check.thrust_max_mps2, controller.thrust_max_mps2);
  EXPECT_EQ(check.max_rate_xy_radps, controller.rate_max_xy_radps);
  EXPECT_EQ(check.max_rate_z_radps, controller.rate_max_z_radps);
}

TEST(Limits, RandomSpecsWithTightThrustAndRateLimitsAlwaysPassTheCheckWithThem) {
  // Random waypoints, every yaw mode, tight thrust and rate limits and a fast time weight:
  // whatever authoring returns passes `coni check` with those very limits (and is consistent).
  std::mt19937_64 engine(41);
  std::uniform_real_distribution<double> uniform(-2.5, 2.5);
  const char* modes[] = {"constant", "velocity", "face-point"};
  for (int trial = 0; trial < 9; ++trial) {
    TrajectorySpec spec;
    spec.name = "random";
    spec.start.position = {uniform(engine), uniform(engine), 1.5};
    spec.goal.position = {uniform(engine), uniform(engine), 1.0};
    for (int i = 0; i < 1 + trial % 4; ++i) spec.waypoints.push_back({uniform(engine), uniform(engine), 1.2 + 0.2 * uniform(engine)});
    spec.periodic = trial % 3 == 2;
    spec.time.rho = 300.0;
    spec.limits.thrust_min_mps2 = 8.8;
    spec.limits.thrust_max_mps2 = 10.8;
    spec.limits.max_rate_xy_radps = 0.5;
    spec.limits.max_rate_z_radps = 0.8;
    spec.yaw.mode = modes[trial % 3];
    spec.yaw.point_N_m = {0.0, 0.0, 0.0};
    const AuthorResult result = author(spec, "random");
    CheckLimits limits;
    limits.thrust_min_mps2 = 8.8;
    limits.thrust_max_mps2 = 10.8;
    limits.max_rate_xy_radps = 0.5;
    limits.max_rate_z_radps = 0.8;
    const CheckReport report = checkReference(result.reference, limits);
    EXPECT_TRUE(report.feasible()) << trial << " " << spec.yaw.mode << ": "
                                   << (report.violations.empty() ? "inconsistent" : report.violations[0].limit);
    EXPECT_LE(report.max_rate_xy_radps.value, 0.5 * (1 + 1e-9));
    EXPECT_LE(report.max_rate_z_radps.value, 0.8 * (1 + 1e-9));
  }
}

TEST(Yaw, FacingAPointThePathPassesOverTurnsSmoothlyWithinTheYawRateLimit) {
  // A straight pass right over the faced point: the heading to it flips by pi there. The
  // reference turns through it instead: no attitude change between rows beyond the yaw-rate
  // limit, the file's wz matches the attitude column, and the check passes.
  TrajectorySpec spec;
  spec.name = "pass";
  spec.start.position = {-2.0, 0.0, 1.0};
  spec.goal.position = {2.0, 0.0, 1.0};
  spec.limits.max_speed_mps = 1.0;
  spec.yaw.mode = "face-point";
  spec.yaw.point_N_m = {0.0, 0.0, 1.0};
  const AuthorResult result = author(spec, "pass");
  const Reference& r = result.reference;
  EXPECT_GE(result.yaw_blends, 1);
  double turned = 0.0;
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    const double h = r.samples[k].t_s - r.samples[k - 1].t_s;
    const double angle = rotationAngleBetween(r.samples[k - 1].q_NB, r.samples[k].q_NB);
    EXPECT_LE(angle / h, 3.14 * 1.001) << r.samples[k].t_s;
    turned += angle;
  }
  EXPECT_GT(turned, 3.0);  // it did turn round (pi), smoothly
  const CheckReport report = checkReference(r, CheckLimits{});
  EXPECT_TRUE(report.feasible());
  EXPECT_FALSE(report.inconsistency.has_value());
  EXPECT_GT(report.max_rate_z_radps.value, 0.5);  // the file says it turns, as its attitude does
}

TEST(Yaw, ALandingFacingThePadItReachesKeepsAContinuousYaw) {
  // Issue 9's case: face the pad's centre all the way down onto it. Near and over the pad the
  // heading swings round or is undefined; the yaw turns through it within the yaw-rate limit
  // (no flip between two rows), and the file passes the check, its rates matching its attitude.
  const AuthorResult result = authorShipped("landing", {{"yaw.mode", "face-point"}, {"yaw.point_N_m", "[0, 0, 0]"}});
  const Reference& r = result.reference;
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    const double h = r.samples[k].t_s - r.samples[k - 1].t_s;
    EXPECT_LE(rotationAngleBetween(r.samples[k - 1].q_NB, r.samples[k].q_NB) / h, 3.14) << r.samples[k].t_s;
  }
  const CheckReport report = checkReference(r, CheckLimits{r.max_speed_mps, r.max_accel_mps2});
  EXPECT_TRUE(report.feasible());
  EXPECT_FALSE(report.inconsistency.has_value());
}

TEST(Yaw, AlongTheVelocityFromRestTheYawIsTheDepartureHeading) {
  TrajectorySpec spec;
  spec.name = "line";
  spec.goal.position = {1.0, 2.0, 0.5};
  spec.yaw.mode = "velocity";
  const Reference r = author(spec, "line").reference;
  const Eigen::Vector3d forward = r.samples.front().q_NB * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(forward.y(), forward.x()), std::atan2(2.0, 1.0), 1e-9);  // a straight line's heading, from t = 0
  EXPECT_NEAR(r.samples.front().rate_B_radps.z(), 0.0, 1e-9);
}

TEST(Yaw, AFigure8AlongItsVelocityIsContinuousAcrossTheSeamAndEveryRow) {
  const Reference r = authorShipped("figure8").reference;
  const auto& s = r.samples;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const ReferenceSample& a = s[k];
    const ReferenceSample& b = s[(k + 1) % s.size()];
    const double h = k + 1 < s.size() ? b.t_s - a.t_s : r.duration_s - a.t_s;
    EXPECT_LE(rotationAngleBetween(a.q_NB, b.q_NB) / h, 1.0) << a.t_s;  // the lap turns at under 1 rad/s
  }
}

TEST(Authoring, TheFastFigure8ConvergesAndPassesTheCheck) {
  const AuthorResult result = authorShipped(
      "figure8", {{"limits.max_speed_mps", "3"}, {"limits.max_accel_mps2", "6"}, {"time.rho", "200"}});
  EXPECT_EQ(result.plan.info.status, minco::PlanStatus::kConverged) << result.plan.info.solver_message;
  CheckLimits limits;
  limits.max_speed_mps = 3.0;
  limits.max_accel_mps2 = 6.0;
  EXPECT_TRUE(checkReference(result.reference, limits).feasible());
  EXPECT_LT(result.plan.trajectory.duration(), 12.0);  // about 8.5 s: the limits, not a stall, set it
}

TEST(Authoring, AVerySlowTrajectoryWarns) {
  const AuthorResult result = authorShipped("landing", {{"limits.max_speed_mps", "0.01"}});
  ASSERT_FALSE(result.warnings.empty());
  EXPECT_NE(result.warnings[0].find("mean speed"), std::string::npos) << result.warnings[0];
  EXPECT_TRUE(authorShipped("landing").warnings.empty());
  // 60 s for a path the limits cover in about 4 s: far longer than needed, and the hint names
  // the field that made it so.
  const AuthorResult total = authorShipped("landing", {{"time.mode", "total"}, {"time.total_s", "60"}});
  ASSERT_FALSE(total.warnings.empty());
  EXPECT_NE(total.warnings[0].find("times the"), std::string::npos) << total.warnings[0];
  EXPECT_NE(total.warnings[0].find("time.total_s"), std::string::npos) << total.warnings[0];
  const AuthorResult lazy = authorShipped("landing", {{"time.rho", "0.001"}});
  ASSERT_FALSE(lazy.warnings.empty());
  EXPECT_NE(lazy.warnings[0].find("time.rho"), std::string::npos) << lazy.warnings[0];
}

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
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[3.0, -1]"}}).find("time.durations_s[1]: must be in [0.02, 3600], got -1"), std::string::npos);
  EXPECT_NE(load({{"waypoints", "[]"}, {"goal.position", "[-4, 0, 2]"}}).find("goal.position: equals start.position"), std::string::npos);
  EXPECT_NE(load({{"start.velocity", "[2, 0, 0]"}}).find("limits.max_speed_mps: 1.2 is below the start's 2"), std::string::npos);
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[1, 1]"}}).find("with the fixed durations"), std::string::npos);
  EXPECT_NE(load({{"yaw.mode", "spin"}}).find("yaw.mode: unknown mode 'spin'"), std::string::npos);
  EXPECT_NE(load({{"limits.max_accel_mps2", "-1"}}).find("limits.max_accel_mps2: must be 0 or in [0.01, 100], got -1"), std::string::npos);
  EXPECT_NE(load({{"name", "\"a\\nb\""}}).find("name: contains a control character"), std::string::npos);
  EXPECT_NE(load({{"time.mode", "total"}, {"time.total_s", "1"}}).find("the shortest feasible total time is about"), std::string::npos);
}

TEST(Spec, WorkOverABudgetOrOutOfRangeIsRefusedWithTheFieldNamed) {
  auto load = [](const std::vector<ConfigOverride>& overrides) { return errorOf([&] { author(loadSpec(kSpecs + "landing.yaml", overrides), "t"); }); };
  std::string many = "[";
  for (int i = 0; i < 1000; ++i) many += std::string(i ? "," : "") + "[" + std::to_string(i % 7) + ",0,1]";
  many += "]";
  EXPECT_NE(load({{"waypoints", many}}).find("waypoints: 1000 waypoints exceed the budget of 500"), std::string::npos);
  EXPECT_NE(load({{"sample_step_s", "1e-12"}}).find("sample_step_s: must be in [0.001, 1]"), std::string::npos);
  EXPECT_NE(load({{"start.position", "[1e150, 0, 2]"}}).find("start.position: must be within +-1000 on each axis, got 1e+150"),
            std::string::npos);
  EXPECT_NE(load({{"goal.position", "[1e6, 0, 0]"}}).find("goal.position: must be within +-1000 on each axis, got 1e+06"), std::string::npos);
  EXPECT_NE(load({{"limits.max_speed_mps", "1e-6"}}).find("limits.max_speed_mps: must be 0 or in [0.01, 100]"), std::string::npos);
  EXPECT_NE(load({{"time.mode", "fixed"}, {"time.durations_s", "[1e6, 1e6]"}}).find("time.durations_s[0]: must be in [0.02, 3600]"),
            std::string::npos);
  EXPECT_NE(load({{"goal.position", "[900, 0, 0]"}, {"limits.max_speed_mps", "0.2"}}).find("needs more than the budget of 3600 s"),
            std::string::npos);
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
  // The samples' yaw rate, thrust and speed, and the yaw rate the attitude column implies.
  ASSERT_EQ(report.violations.size(), 4u);
  EXPECT_EQ(report.violations.back().limit, "attitude_rate_z_radps");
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

// The orbit's file with one row changed by `edit`, read back.
Reference edited(const std::function<void(ReferenceSample&)>& edit, std::size_t row) {
  Reference reference = authorShipped("orbit").reference;
  edit(reference.samples[row]);
  return parseReference(formatReference(reference), "memory");
}

TEST(Check, ARowTeleportedAwayIsTheFirstInconsistency) {
  // One row's position moved by 1 m (its velocity says 1 cm per row): position disagrees with
  // the integrated velocity there, and that row is named.
  const Reference reference = edited([](ReferenceSample& s) { s.p_N_m.x() += 1.0; }, 300);
  const CheckReport report = checkReference(reference, CheckLimits{1.0, 1.5});
  ASSERT_TRUE(report.inconsistency.has_value());
  EXPECT_EQ(report.inconsistency->what, "position");
  EXPECT_EQ(report.inconsistency->row, 300);
  EXPECT_FALSE(report.feasible());
  // A magnitude no trajectory has is refused when read, naming the line and column.
  Reference far = authorShipped("orbit").reference;
  far.samples[300].p_N_m.x() = 1e308;
  const std::string error = errorOf([&] { parseReference(formatReference(far), "ref.csv"); });
  EXPECT_NE(error.find("ref.csv:311: px: 1e+308 is outside its range [-10000, 10000]"), std::string::npos) << error;
}

TEST(Check, AYawFlipBetweenRowsIsFlaggedWhateverTheRateColumnSays) {
  // Row 400's attitude turned by pi about z, its wz left as it was: the attitude column implies
  // about 314 rad/s there, which breaks the yaw-rate limit and disagrees with the rate column.
  const Reference reference = edited(
      [](ReferenceSample& s) { s.q_NB = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()) * s.q_NB; }, 400);
  const CheckReport report = checkReference(reference, CheckLimits{});
  ASSERT_TRUE(report.inconsistency.has_value());
  EXPECT_TRUE(report.inconsistency->what == "attitude" || report.inconsistency->what == "thrust") << report.inconsistency->what;
  EXPECT_GT(report.attitude_rate_z_radps.value, 100.0);
  bool flagged = false;
  for (const Violation& v : report.violations) flagged = flagged || v.limit == "attitude_rate_z_radps";
  EXPECT_TRUE(flagged);
}

TEST(Check, APeriodicSeamIsCheckedLikeAnyStep) {
  // A lap whose period is wrong by a tenth: its last row no longer leads to its first.
  Reference reference = authorShipped("orbit").reference;
  reference.duration_s *= 1.1;
  const CheckReport report = checkReference(reference, CheckLimits{});
  ASSERT_TRUE(report.inconsistency.has_value());
  EXPECT_TRUE(report.inconsistency->seam);
  EXPECT_EQ(report.inconsistency->row, 0);
  EXPECT_TRUE(checkReference(authorShipped("orbit").reference, CheckLimits{}).feasible());
}

TEST(Check, LimitsOutOfRangeAreBadInput) {
  CheckLimits limits;
  limits.thrust_min_mps2 = 30.0;
  limits.thrust_max_mps2 = 1.0;
  EXPECT_THROW(limits.validate(), InputError);
  limits = CheckLimits{};
  limits.max_speed_mps = -1.0;
  EXPECT_THROW(checkReference(authorShipped("orbit").reference, limits), InputError);
}

TEST(ReferenceFile, ANameWithALineBreakIsRefusedNotWrittenBroken) {
  Reference reference = authorShipped("orbit").reference;
  reference.name = "a\nb";
  EXPECT_NE(errorOf([&] { formatReference(reference); }).find("name: contains a control character"), std::string::npos);
  reference.name = "quotes \"and\", commas";  // these round-trip
  EXPECT_EQ(parseReference(formatReference(reference), "memory").name, reference.name);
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
