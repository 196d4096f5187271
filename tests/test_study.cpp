// The sweep library: the grid, sharding, the results file (torn rows, corrupt rows, changed
// specs), merge, determinism over jobs, and the report.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "coni/common/error.hpp"
#include "coni/common/json.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/run_report.hpp"
#include "coni/study/paper_table.hpp"
#include "coni/study/report.hpp"
#include "coni/study/sweep.hpp"

namespace coni::study {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    char pattern[] = "/tmp/coni-study-XXXXXX";
    path_ = mkdtemp(pattern);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (fs::path(path_) / name).string(); }

 private:
  std::string path_;
};

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeAll(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// A small sweep: 2 r x 2 v x 2 omega x 1 seed, 1 s flights.
std::string smallSpec(const TempDir& dir, const std::string& extra = "") {
  const std::string path = dir.file("small.yaml");
  writeAll(path,
           "name: small\nscheme: fixed-point\nr_m: {from: 0.5, to: 1.0, step: 0.5}\nv_mps: {values: [0.5, 1.5]}\n"
           "omega_radps: {from: 0.31, to: 1.31, step: 1.0}\nduration_s: 1\n" + extra);
  return path;
}

SweepSpec paperSpec(const std::string& name) {
  return loadSweepSpec(std::string(CONI_SOURCE_DIR) + "/trajectories/" + name, {});
}

TEST(SweepGrid, PaperFixedPointGridHas9261RunsWithExactValues) {
  const SweepPlan plan(paperSpec("sweep-fixed-point.yaml"));
  ASSERT_EQ(plan.runCount(), 21 * 21 * 21);
  EXPECT_EQ(plan.rValues().front(), 0.0);
  EXPECT_EQ(plan.rValues()[3], 0.3);          // rounded: not 0.30000000000000004
  EXPECT_EQ(plan.omegaValues().back(), 2.01);
  EXPECT_EQ(plan.omegaValues()[3], 0.31);
  // Every run index maps to a distinct (r, v, omega, seed) and the held point is (-r, 0, 2).
  std::set<std::tuple<int, int, int>> seen;
  for (std::int64_t run = 0; run < plan.runCount(); ++run) {
    const RunPoint p = plan.point(run);
    ASSERT_TRUE(seen.insert({p.r_index, p.v_index, p.omega_index}).second) << run;
  }
  EXPECT_EQ(plan.flownPoint(3), Eigen::Vector3d(-0.3, 0.0, 2.0));
  EXPECT_EQ(plan.flightDuration(0), 20.0);
}

TEST(SweepGrid, ThePapersGridsFlyExactlyTheBaselinePreset) {
  // The shipped grids are the paper's study: their controller keys must give the baseline
  // preset's whole config, so that a feature added to the default later cannot slip into them.
  const std::string baseline = configAsYaml(onboard::controllerPreset("baseline"));
  for (const char* name : {"sweep-fixed-point.yaml", "sweep-fixed-plan.yaml"})
    EXPECT_EQ(configAsYaml(paperSpec(name).controller), baseline) << name;
}

TEST(SweepGrid, ShardsPartitionTheGrid) {
  for (const std::int64_t n : {1, 2, 3, 7, 64}) {
    std::vector<int> hits(100, 0);
    for (std::int64_t k = 1; k <= n; ++k) {
      const Shard shard{k, n};
      for (std::int64_t run = 0; run < 100; ++run) hits[static_cast<std::size_t>(run)] += shard.contains(run);
    }
    for (int h : hits) EXPECT_EQ(h, 1) << "N = " << n;
  }
  EXPECT_THROW(parseShard("0/4"), InputError);
  EXPECT_THROW(parseShard("5/4"), InputError);
  EXPECT_THROW(parseShard("2"), InputError);
  EXPECT_EQ(parseShard("3/4").index, 3);
}

TEST(SweepGrid, StepThatDoesNotDivideAndOwnedKeysAreRefused) {
  TempDir dir;
  const std::string path = smallSpec(dir);
  try {
    loadSweepSpec(path, {{"r_m.step", "0.3"}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r_m.step"), std::string::npos) << e.what();
  }
  try {
    loadSweepSpec(path, {{"motion.speed_mps", "2"}});  // a simulator key the grid sets: v_mps
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v_mps"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadSweepSpec(path, {{"seeds", "0"}}), InputError);
  EXPECT_THROW(loadSweepSpec(path, {{"profile", "lunar"}}), InputError);
  // A simulator key without a prefix reaches the simulator, as on coni fly.
  EXPECT_EQ(loadSweepSpec(path, {{"imu.filter_window", "3"}}).simulator.imu.filter_window, 3);
}

// As coni fly (without --force): a controller that models a vehicle with more thrust than the
// flown one gives is refused before the first run, by the sweep and by the paper table; the
// flown weak vehicle modelled by itself flies.
TEST(SweepGrid, AControllerAskingMoreThrustThanTheVehicleGivesIsRefused) {
  TempDir dir;
  const std::string weak = dir.file("weak.yaml");
  writeAll(weak, "name: weak\nthrust_to_weight: 1.2\nlimits: {thrust_max_mps2: 11.7}\n");
  const std::string path = smallSpec(dir);
  EXPECT_NO_THROW(SweepPlan(loadSweepSpec(path, {{"vehicle", weak}})));
  try {
    SweepPlan(loadSweepSpec(path, {{"vehicle", weak}, {"controller.model.vehicle", "paper"}}));
    ADD_FAILURE() << "a controller modelling the paper vehicle on the weak one was planned";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "controller.model.vehicle: 'paper' bounds the thrust at 19.9 m/s^2, more than the flown vehicle 'weak' gives "
              "(thrust_to_weight x g = 11.772 m/s^2)");
  }
  PaperTableOptions table;
  table.simulator = loadSweepSpec(path, {{"vehicle", weak}}).simulator;
  table.controller = onboard::controllerPreset("default");
  table.baseline = onboard::controllerPreset("baseline");
  EXPECT_NO_THROW(validateConfig(table));
  table.controller.model.vehicle = "paper";
  EXPECT_THROW(validateConfig(table), InputError);
}

// A sweep flies circles or decks over (v, omega): another motion is refused, and so is a
// motion key the swept one does not read (a deck's roll under a circle), named with its place.
TEST(SweepGrid, MotionKeysTheSweptMotionDoesNotReadAreRefused) {
  TempDir dir;
  const std::string path = smallSpec(dir);
  auto message = [&](const std::vector<ConfigOverride>& overrides) -> std::string {
    try {
      loadSweepSpec(path, overrides);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({{"motion_type", "s-curve"}}).find("motion_type: 's-curve' is not swept by v and omega"), std::string::npos);
  EXPECT_NE(message({{"motion.deck.roll_amplitude_rad", "0.1"}})
                .find("simulator.motion.deck.roll_amplitude_rad: not used by motion_type 'circle' (it reads "),
            std::string::npos)
      << message({{"motion.deck.roll_amplitude_rad", "0.1"}});
  EXPECT_NE(message({{"simulator.motion.s_curve.period_s", "5"}}).find("not used by motion_type 'circle'"), std::string::npos);
  EXPECT_EQ(message({{"motion_type", "deck"}, {"motion.deck.roll_amplitude_rad", "0.1"}}), "");
  EXPECT_EQ(message({{"motion.ramp_s", "1"}}), "");
  const std::string in_file = smallSpec(dir, "simulator: {motion: {random: {components: 3}}}\n");
  try {
    loadSweepSpec(in_file, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(in_file + ":"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("simulator.motion.random.components: not used by motion_type 'circle'"), std::string::npos) << e.what();
  }
}

TEST(SweepGrid, AnEmptyListAListBesideARangeAndSeedsThatWrapAreRefused) {
  TempDir dir;
  const std::string path = smallSpec(dir);
  auto errorOf = [&](const std::vector<ConfigOverride>& overrides) {
    try {
      loadSweepSpec(path, overrides);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // values: [] would fly r = 0 (the range's default); a list beside a range would win silently.
  EXPECT_NE(errorOf({{"v_mps", "{values: []}"}}).find("v_mps.values: empty: give at least one value, got []"), std::string::npos);
  EXPECT_NE(errorOf({{"r_m.values", "[1]"}}).find("r_m: values and from/to/step given together"), std::string::npos);
  EXPECT_NE(errorOf({{"v_mps.step", "0.5"}}).find("v_mps: values and from/to/step given together"), std::string::npos);
  EXPECT_EQ(loadSweepSpec(path, {{"v_mps", "{values: [2]}"}}).v_mps.expand("v_mps"), std::vector<double>{2.0});
  // Seeds first_seed .. first_seed + seeds - 1 must fit in 64 bits.
  EXPECT_NE(errorOf({{"first_seed", "18446744073709551615"}, {"seeds", "2"}})
                .find("first_seed: with seeds 2 the last seed first_seed + 1 is beyond 2^64 - 1, got 18446744073709551615"),
            std::string::npos);
  EXPECT_NO_THROW(loadSweepSpec(path, {{"first_seed", "18446744073709551614"}, {"seeds", "2"}}));
}

TEST(SweepGrid, FixedPlanStartsEachLandingAtMinusR) {
  TempDir dir;
  writeAll(dir.file("plan.yaml"), "name: plan\nscheme: fixed-plan\nreference_spec: " + std::string(CONI_SOURCE_DIR) +
                                      "/trajectories/landing.yaml\nr_m: {values: [3.3, 4.0]}\nv_mps: {values: [1]}\n"
                                      "omega_radps: {values: [0.31]}\n");
  const SweepPlan plan(loadSweepSpec(dir.file("plan.yaml"), {}));
  for (int i = 0; i < 2; ++i) {
    const Reference& ref = plan.reference(i);
    EXPECT_NEAR(ref.samples.front().p_N_m.x(), -plan.rValues()[static_cast<std::size_t>(i)], 1e-12);
    EXPECT_NEAR(ref.samples.front().p_N_m.z(), 2.0, 1e-12);
    EXPECT_LT(ref.samples.back().p_N_m.norm(), 1e-6);  // still lands on the pad
    EXPECT_TRUE(plan.endsOnPad(i));
    EXPECT_NEAR(plan.flightDuration(i), ref.duration_s + 5.0, 1e-12);
  }
  EXPECT_GT(plan.reference(1).duration_s, plan.reference(0).duration_s);  // farther: longer
  // The same sweep read through another path is the same spec: a resume from another folder works.
  writeAll(dir.file("plan2.yaml"), "name: plan\nscheme: fixed-plan\nreference_spec: " + std::string(CONI_SOURCE_DIR) +
                                       "/trajectories/../trajectories/landing.yaml\nr_m: {values: [3.3, 4.0]}\n"
                                       "v_mps: {values: [1]}\nomega_radps: {values: [0.31]}\n");
  EXPECT_EQ(SweepPlan(loadSweepSpec(dir.file("plan2.yaml"), {})).specHash(), plan.specHash());
}

TEST(Results, EveryFlyMetricHasAColumnAndNullsAreEmpty) {
  // The columns come from the same JSON as coni fly --json: each of its metric keys is one.
  sim::FlightMetrics m;
  m.ends_on_pad = true;
  JsonWriter json;
  json.beginObject();
  sim::writeFlightMetricsJson(json, m);
  json.endObject();
  const std::vector<std::string>& columns = resultColumns();
  for (const char* key : {"mean_error_m", "max_error_m", "mean_true_error_m", "solver_time_us_median", "solver_time_us_p99",
                          "solver_time_us_feedback_median",
                          "status_counts_solved", "fallbacks", "touchdown_reached", "touchdown_position_error_m", "failed"})
    EXPECT_NE(std::find(columns.begin(), columns.end(), key), columns.end()) << key;
  TempDir dir;
  const SweepPlan plan(loadSweepSpec(smallSpec(dir), {}));
  sim::FlightMetrics point;  // a fixed point: no touchdown
  point.mean_error_m = 0.1;
  const std::string row = formatRow(plan, plan.point(0), point, false, 0.5);
  std::vector<std::string> fields;
  std::stringstream s(row);
  for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
  ASSERT_EQ(fields.size(), columns.size());
  const auto at = [&](const std::string& c) {
    return fields[static_cast<std::size_t>(std::find(columns.begin(), columns.end(), c) - columns.begin())];
  };
  EXPECT_EQ(at("touchdown_reached"), "");
  EXPECT_EQ(at("mean_error_m"), "0.1");
  EXPECT_EQ(at("r_m"), "0.5");
  EXPECT_EQ(at("point_x_m"), "-0.5");
}

TEST(Sweep, TornLastRowIsDroppedAndResumedWhileACorruptMiddleRowIsRefused) {
  TempDir dir;
  const SweepPlan plan(loadSweepSpec(smallSpec(dir), {}));
  SweepOptions options;
  options.results_path = dir.file("a.csv");
  options.jobs = 1;
  options.max_runs = 3;
  EXPECT_EQ(runSweep(plan, options).flown, 3);
  const std::string whole = readAll(options.results_path);
  // Cut the last row in half, as a kill inside its write() would.
  const std::size_t last = whole.rfind('\n', whole.size() - 2);
  writeAll(options.results_path, whole.substr(0, last + 1 + (whole.size() - last) / 2));
  ResultsFile torn = readResults(options.results_path);
  EXPECT_TRUE(torn.dropped_torn_row);
  EXPECT_EQ(torn.rows.size(), 2u);
  options.max_runs = -1;
  const SweepSummary resumed = runSweep(plan, options);
  EXPECT_TRUE(resumed.dropped_torn_row);
  EXPECT_EQ(resumed.skipped, 2);
  EXPECT_EQ(resumed.flown, 6);
  EXPECT_EQ(readResults(options.results_path).rows.size(), 8u);

  // A changed digit in a middle row fails its check: corrupt, not torn.
  std::string text = readAll(options.results_path);
  const std::size_t row3 = text.find("\n3,");
  ASSERT_NE(row3, std::string::npos);
  text[row3 + 1] = '4';
  writeAll(dir.file("corrupt.csv"), text);
  EXPECT_THROW(readResults(dir.file("corrupt.csv")), InputError);
}

// A device is no results file (/dev/full would be read as results, without end), and a spec
// that a flight refuses leaves no header-only file that would block the corrected spec.
TEST(Sweep, ADeviceIsRefusedAndARefusedFlightLeavesNoResultsFile) {
  TempDir dir;
  SweepOptions options;
  options.results_path = "/dev/full";
  const SweepPlan plan(loadSweepSpec(smallSpec(dir), {}));
  try {
    runSweep(plan, options);
    FAIL() << "/dev/full was taken as a results file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full: is not a regular file"), std::string::npos) << e.what();
  }
  options.results_path = dir.file("r.csv");
  EXPECT_THROW(runSweep(SweepPlan(loadSweepSpec(smallSpec(dir), {{"point_N_m", "[0, 0, -1]"}})), options), InputError);  // below the deck
  EXPECT_FALSE(fs::exists(options.results_path));
  options.max_runs = 0;  // nothing flown: the file is still made (the spec checked, for a resume)
  runSweep(plan, options);
  EXPECT_TRUE(fs::exists(options.results_path));
  EXPECT_EQ(readResults(options.results_path).rows.size(), 0u);
}

TEST(Sweep, ChangedSpecIsRefusedNamingTheField) {
  TempDir dir;
  const std::string path = smallSpec(dir);
  SweepOptions options;
  options.results_path = dir.file("a.csv");
  options.max_runs = 1;
  runSweep(SweepPlan(loadSweepSpec(path, {})), options);
  try {
    runSweep(SweepPlan(loadSweepSpec(path, {{"controller.horizon_s", "1.5"}})), options);
    FAIL() << "a changed spec was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.horizon_s"), std::string::npos) << e.what();
  }
  try {
    runSweep(SweepPlan(loadSweepSpec(path, {{"v_mps.values", "[0.5, 1.0]"}})), options);
    FAIL() << "a changed grid was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v_mps[1]: 1.5 there, 1 here"), std::string::npos) << e.what();
  }
  options.shard = {1, 2};
  EXPECT_THROW(runSweep(SweepPlan(loadSweepSpec(path, {})), options), InputError);  // another shard
}

TEST(Sweep, OneAndTwoJobsGiveIdenticalRowsAndShardsMergeToTheSame) {
  TempDir dir;
  const SweepPlan plan(loadSweepSpec(smallSpec(dir), {}));
  SweepOptions one;
  one.results_path = dir.file("one.csv");
  one.jobs = 1;
  SweepOptions two = one;
  two.results_path = dir.file("two.csv");
  two.jobs = 2;
  EXPECT_EQ(runSweep(plan, one).flown, 8);
  EXPECT_EQ(runSweep(plan, two).flown, 8);
  EXPECT_EQ(compareResults(one.results_path, two.results_path), "");
  // The rows are real flights: the mean error is that of flying the run directly.
  const ResultsFile file = readResults(one.results_path);
  const ResultRow& row = file.rows.front();
  const RunResult direct = flyRun(plan, plan.point(row.run));
  EXPECT_EQ(file.field(row, "mean_error_m"), formatNumber(direct.metrics.mean_error_m));
  EXPECT_GT(direct.metrics.steps, 0);

  std::vector<std::string> shards;
  for (std::int64_t k = 1; k <= 3; ++k) {
    SweepOptions s = one;
    s.results_path = dir.file("shard" + std::to_string(k) + ".csv");
    s.shard = {k, 3};
    runSweep(plan, s);
    shards.push_back(s.results_path);
  }
  EXPECT_EQ(mergeResults(shards, dir.file("all.csv")).runs, 8);
  EXPECT_EQ(compareResults(one.results_path, dir.file("all.csv")), "");
  // A missing shard and a doubled one are refused, naming the run.
  try {
    mergeResults({shards[0], shards[1]}, dir.file("bad.csv"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing, the first run 2 (shard 3/3)"), std::string::npos) << e.what();
  }
  try {
    mergeResults({shards[0], shards[1], shards[2], shards[0]}, dir.file("bad.csv"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run 0 is in both"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.file("bad.csv")));
  // A file of another spec is refused too.
  TempDir other;
  SweepOptions o = one;
  o.results_path = other.file("other.csv");
  o.max_runs = 1;
  runSweep(SweepPlan(loadSweepSpec(smallSpec(other, "fail_above_m: 0.2\n"), {})), o);
  EXPECT_THROW(mergeResults({dir.file("all.csv"), o.results_path}, dir.file("bad.csv")), InputError);
}

TEST(Report, WritesTheHtmlWithEveryCellAndTheSummary) {
  TempDir dir;
  const SweepPlan plan(loadSweepSpec(smallSpec(dir), {}));
  SweepOptions options;
  options.results_path = dir.file("r.csv");
  options.max_runs = 7;  // one cell not run: shown grey, still a cell
  runSweep(plan, options);
  ReportOptions report;
  report.results = {options.results_path};
  report.out_dir = dir.file("report");
  // Two example values of each fixed parameter, each on this 2 x 2 x 2 grid.
  report.at = {{"r_m", {0.5, 1.0}}, {"v_mps", {0.5, 1.5}}, {"omega_radps", {0.31, 1.31}}};
  const std::string script = std::string(CONI_SOURCE_DIR) + "/scripts/sweep-figures";
  const bool have_matplotlib = std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0;
  if (have_matplotlib) report.figure_script = script;
  const std::vector<SchemeSummary> summaries = writeReport(report);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_EQ(summaries[0].runs, 7);
  const std::string html = readAll(dir.file("report/index.html"));
  // Six panels (two example values for each fixed parameter), each of 2 x 2 cells.
  std::size_t cells = 0;
  for (std::size_t at = html.find("class=\"cell\""); at != std::string::npos; at = html.find("class=\"cell\"", at + 1)) ++cells;
  EXPECT_EQ(cells, 6u * 4u);
  EXPECT_NE(html.find("#dddddd"), std::string::npos);  // the cell not run
  EXPECT_NE(html.find("coni fly --point {point_x_m},{point_y_m},{point_z_m}"), std::string::npos);
  for (const char* fetch : {"http", "src=", "href=", "<link"})  // self-contained: nothing to fetch
    EXPECT_EQ(html.find(fetch), std::string::npos) << fetch;
  const std::string summary = readAll(dir.file("report/summary.csv"));
  EXPECT_EQ(summary.rfind("name,scheme,omega_radps,runs,failed,success_fraction\n", 0), 0u);
  if (!have_matplotlib) GTEST_SKIP() << "no python3-matplotlib: PNG and SVG not checked";
  for (const char* f : {"small-heatmaps.png", "small-heatmaps.svg", "small-scatter.png", "small-scatter.svg"})
    EXPECT_GT(fs::file_size(dir.file(std::string("report/") + f)), 1000u) << f;
  // Deterministic figures: the same results give the same bytes.
  const std::string png = readAll(dir.file("report/small-heatmaps.png")), svg = readAll(dir.file("report/small-heatmaps.svg"));
  writeReport(report);
  EXPECT_EQ(readAll(dir.file("report/small-heatmaps.png")), png);
  EXPECT_EQ(readAll(dir.file("report/small-heatmaps.svg")), svg);
}

}  // namespace
}  // namespace coni::study
