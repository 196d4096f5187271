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
#include "coni/common/text.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/run_report.hpp"
#include "coni/study/paper_table.hpp"
#include "coni/study/report.hpp"
#include "coni/study/report_layout.hpp"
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
  for (std::size_t at = html.find("<rect class=\"cell"); at != std::string::npos; at = html.find("<rect class=\"cell", at + 1)) ++cells;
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

// The paper's fixed-point grid has e from 0.041 to 0.074 m: on a scale from the data those are
// its two ends, where the fixed 0 to 0.30 m scale put both in its darkest quarter.
TEST(ReportLayout, TheColourScaleSpansTheSucceededCellsAndMarksTheFailureLevelOnlyWhenNear) {
  const ColourScale point = colourScaleFor({0.041, 0.055, std::nan(""), 0.074}, 0.30);
  EXPECT_TRUE(point.from_data);
  EXPECT_DOUBLE_EQ(point.min_m, 0.041);
  EXPECT_DOUBLE_EQ(point.max_m, 0.074);
  EXPECT_FALSE(point.threshold_marked);  // 0.30 is far beyond 0.074: extending would squash the data
  EXPECT_EQ(viridisHex(scaleFraction(point, 0.041)), "#440154");
  EXPECT_EQ(viridisHex(scaleFraction(point, 0.074)), "#fde725");
  EXPECT_NEAR(scaleFraction(point, 0.0575), 0.5, 1e-12);
  // Just beyond (0.30 is within a quarter of the span 0.21 above 0.25): the scale runs up to it.
  const ColourScale near = colourScaleFor({0.04, 0.25}, 0.30);
  EXPECT_TRUE(near.threshold_marked);
  EXPECT_DOUBLE_EQ(near.max_m, 0.30);
  EXPECT_DOUBLE_EQ(near.min_m, 0.04);
  // Further (0.30 > 0.20 + 0.25 * 0.16): not on the scale.
  EXPECT_FALSE(colourScaleFor({0.04, 0.20}, 0.30).threshold_marked);
  // No cell succeeded: 0 to the failure level.
  const ColourScale none = colourScaleFor({std::nan("")}, 0.30);
  EXPECT_FALSE(none.from_data);
  EXPECT_DOUBLE_EQ(none.min_m, 0.0);
  EXPECT_DOUBLE_EQ(none.max_m, 0.30);
  // A single value gets a range of 1 mm around it, so that it still has colours; a range of
  // 0.2 mm is the data's own (the structure the scale is there to show).
  const ColourScale flat = colourScaleFor({0.05, 0.05}, 0.30);
  EXPECT_NEAR(flat.min_m, 0.0495, 1e-12);
  EXPECT_NEAR(flat.max_m, 0.0505, 1e-12);
  EXPECT_DOUBLE_EQ(colourScaleFor({0.0451, 0.0453}, 0.30).max_m, 0.0453);
}

std::vector<double> steps(double from, double step, int n) {
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(from + step * i);
  return out;
}

TEST(ReportLayout, ThePapersGridGetsThePapersSixPanelsAndLetters) {
  const std::array<std::vector<double>, 3> axes = {steps(0.0, 0.1, 21), steps(0.0, 0.1, 21), steps(0.01, 0.1, 21)};
  const std::vector<PanelPlan> plans = planPanels(axes, paperExampleValues("fixed-point"));
  ASSERT_EQ(plans.size(), 6u);
  // (a-b) r-v at omega 0.31, 0.71; (c-d) omega-r at v 0.3, 0.7; (e-f) omega-v at r 0.3, 0.7.
  const int expected[6][4] = {{0, 1, 2, 3}, {0, 1, 2, 7}, {2, 0, 1, 3}, {2, 0, 1, 7}, {2, 1, 0, 3}, {2, 1, 0, 7}};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(plans[k].letter, "abcdef"[k]);
    EXPECT_EQ(plans[k].x_axis, expected[k][0]) << k;
    EXPECT_EQ(plans[k].y_axis, expected[k][1]) << k;
    EXPECT_EQ(plans[k].fixed_axis, expected[k][2]) << k;
    EXPECT_EQ(plans[k].fixed_index, expected[k][3]) << k;
    EXPECT_EQ(plans[k].note, "") << k;
  }
  EXPECT_EQ(planPanels({steps(3.0, 0.1, 21), axes[1], axes[2]}, paperExampleValues("fixed-plan"))[4].fixed_index, 3);  // r 3.3
}

TEST(ReportLayout, OffGridValuesTakeDistinctGridValuesAndAMissingPanelKeepsItsLetter) {
  // The custom grid of the report: v 0.5 and 1.0, where 0.3 and 0.7 both used to snap to 0.5.
  const std::array<std::vector<double>, 3> custom = {{{0.3, 0.5, 1.0}, {0.5, 1.0}, {0.11, 0.31, 0.71, 1.21}}};
  const std::vector<PanelPlan> plans = planPanels(custom, paperExampleValues("fixed-point"));
  ASSERT_EQ(plans.size(), 6u);
  EXPECT_EQ(plans[2].fixed_index, 0);  // v 0.3 -> 0.5
  EXPECT_EQ(plans[3].fixed_index, 1);  // v 0.7 -> 1.0, not 0.5 again
  EXPECT_NE(plans[2].note.find("not on this grid"), std::string::npos) << plans[2].note;
  EXPECT_EQ(plans[5].fixed_index, 1);  // r 0.7 -> 0.5, the nearest (0.3 is r 0.3's own)
  // A value on the grid keeps its place, whatever comes first: v 0.7 is on {0.7, 1.0}.
  const std::vector<PanelPlan> exact = planPanels({custom[0], {0.7, 1.0}, custom[2]}, paperExampleValues("fixed-point"));
  EXPECT_EQ(exact[3].fixed_index, 0);
  EXPECT_EQ(exact[3].note, "");
  EXPECT_EQ(exact[2].fixed_index, 1);
  // One omega: (b) is left out, with its letter and a note; the letters after it do not shift.
  const std::vector<PanelPlan> one = planPanels({custom[0], custom[1], {0.31}}, paperExampleValues("fixed-point"));
  ASSERT_EQ(one.size(), 6u);
  EXPECT_EQ(one[0].fixed_index, 0);
  EXPECT_EQ(one[1].letter, 'b');
  EXPECT_EQ(one[1].fixed_index, -1);
  EXPECT_NE(one[1].note.find("left out: omega_radps has 1 value on this grid, shown in (a)"), std::string::npos) << one[1].note;
  EXPECT_EQ(one[2].letter, 'c');
  EXPECT_EQ(one[5].letter, 'f');
}

TEST(ReportLayout, TickLabelsAreThinnedSoThatNeighboursNeverOverlap) {
  std::vector<std::string> labels;
  for (const double x : steps(0.01, 0.1, 21)) labels.push_back(formatFixed(x, 2));
  const double cell = 320.0 / 21, char_px = 7.0, gap = 6.0;
  const std::vector<int> ticks = tickIndices(labels, cell, char_px, gap);
  ASSERT_GE(ticks.size(), 2u);
  EXPECT_EQ(ticks.front(), 0);
  for (std::size_t i = 1; i < ticks.size(); ++i) {
    // Centres apart by at least the widest label (4 characters) and the gap.
    const double apart = (ticks[i] - ticks[i - 1]) * cell;
    EXPECT_GE(apart, 4 * char_px + gap) << i;
  }
  EXPECT_EQ(ticks.size(), 7u);  // every third of 21: as many as fit, not fewer
  EXPECT_EQ(tickIndices({"0.11", "0.31", "0.71", "1.21"}, 80.0, char_px, gap).size(), 4u);  // room for all
}

TEST(ReportLayout, TheScattersPanelBShowsIsoErrorLevelsNeverACopyOfPanelA) {
  // The fixed point: the paper's 0.10 and 0.01 m lie outside the data, so three levels spread
  // inside it, each a band a quarter of their spacing wide.
  const ScatterPlan point = scatterPlanFor({0.040, 0.052, 0.080}, paperScatterLevels("fixed-point"));
  ASSERT_EQ(point.levels_m.size(), 3u);
  EXPECT_NEAR(point.levels_m[0], 0.070, 1e-12);
  EXPECT_NEAR(point.levels_m[1], 0.060, 1e-12);
  EXPECT_NEAR(point.levels_m[2], 0.050, 1e-12);
  EXPECT_NEAR(point.band_m, 0.0025, 1e-12);
  EXPECT_NE(point.note.find("not all inside"), std::string::npos) << point.note;
  // The landing's 0.25 and 0.20 m lie inside its data: the paper's levels, no note.
  const ScatterPlan plan = scatterPlanFor({0.042, 0.12, 0.29}, paperScatterLevels("fixed-plan"));
  EXPECT_EQ(plan.levels_m, (std::vector<double>{0.25, 0.20}));
  EXPECT_NEAR(plan.band_m, 0.0125, 1e-12);
  EXPECT_EQ(plan.note, "");
  // No run succeeded: no levels, the panel is left out with its note.
  const ScatterPlan none = scatterPlanFor({}, paperScatterLevels("fixed-point"));
  EXPECT_TRUE(none.levels_m.empty());
  EXPECT_FALSE(none.note.empty());
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The small custom grid of the users' report, with a failure level inside its data.
TEST(Report, ACustomGridGetsSixLetteredPanelsItsValuesItsOwnScaleAndReplaysWithPlayback) {
  TempDir dir;
  const std::string spec = dir.file("custom.yaml");
  writeAll(spec,
           "name: custom\nscheme: fixed-point\nr_m: {values: [0.3, 0.5, 1.0]}\nv_mps: {values: [0.5, 1.0]}\n"
           "omega_radps: {values: [0.11, 0.31, 0.71, 1.21]}\nduration_s: 0.5\n");
  SweepOptions options;
  options.results_path = dir.file("custom.csv");
  runSweep(SweepPlan(loadSweepSpec(spec, {})), options);
  // The failure level between the cells' smallest and largest e, so that some cells fail.
  const ResultsFile results = readResults(options.results_path);
  std::vector<double> e;
  for (const ResultRow& row : results.rows) e.push_back(std::stod(row.fields[results.column("mean_error_m")]));
  std::sort(e.begin(), e.end());
  ASSERT_LT(e.front(), e.back());
  const double threshold = e[e.size() / 2];
  const std::size_t failing = static_cast<std::size_t>(std::count_if(e.begin(), e.end(), [&](double x) { return x > threshold; }));
  ASSERT_GT(failing, 0u);
  writeAll(spec, readAll(spec) + "fail_above_m: " + formatNumber(threshold) + "\n");
  TempDir dir2;
  SweepOptions again = options;
  again.results_path = dir2.file("custom.csv");
  runSweep(SweepPlan(loadSweepSpec(spec, {})), again);

  ReportOptions report;
  report.results = {again.results_path};
  report.out_dir = dir2.file("report");
  const std::vector<SchemeSummary> summaries = writeReport(report);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_DOUBLE_EQ(summaries[0].scale_min_m, e.front());  // the best cell's e, as read from the results
  EXPECT_DOUBLE_EQ(summaries[0].scale_max_m, threshold);  // the worst that succeeded sits at the failure level
  EXPECT_TRUE(summaries[0].failure_level_on_scale);
  const std::string html = readAll(dir2.file("report/index.html"));
  for (const char* caption : {"(a) r_m", "(b) r_m", "(c) omega_radps &ndash; r_m at v_mps = 0.5", "(d) omega_radps &ndash; r_m at v_mps = 1 ",
                              "(e) omega_radps", "(f) omega_radps"})
    EXPECT_EQ(count(html, std::string("<figcaption>") + caption), 1u) << caption;
  // Every cell of every panel: (a-b) 3 x 2, (c-d) 4 x 3, (e-f) 4 x 2 = 52, each with its value printed.
  EXPECT_EQ(count(html, "<rect class=\"cell"), 52u);
  EXPECT_EQ(count(html, "<text class=\"value\""), 52u);
  // Failed cells: dark red and crossed, off the scale, which spans the cells that succeeded.
  EXPECT_GT(count(html, "class=\"cell failed\""), 0u);
  EXPECT_EQ(count(html, "class=\"cell failed\"") + 1, count(html, "class=\"failed-mark\""));  // and the key's
  EXPECT_NE(html.find("to " + formatFixed(threshold, 4) + " m, with the failure level"), std::string::npos);
  EXPECT_NE(html.find("The colours span the cells that succeeded, " + formatFixed(e.front(), 4)), std::string::npos);
  EXPECT_NE(html.find("fill=\"#440154\""), std::string::npos);  // the best cell: the scale's dark end
  EXPECT_NE(html.find(" --playback " + dir2.file("report/custom-run{run}.html")), std::string::npos);
}

// The figures follow the same plan as the page: on a grid with one omega, panel (b) is left
// out with its note, the letters after it stay, each cell prints its e, the colour bar says
// where the failure level is, and scatter (b) shows iso-error levels.
TEST(Report, TheFiguresKeepThePapersLettersLeaveOutWhatTheGridCannotShowAndPrintTheValues) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) GTEST_SKIP() << "no python3-matplotlib";
  TempDir dir;
  const std::string spec = dir.file("one.yaml");
  writeAll(spec,
           "name: one\nscheme: fixed-point\nr_m: {values: [0.5, 1.0]}\nv_mps: {values: [0.5, 1.0]}\n"
           "omega_radps: {values: [0.31]}\nduration_s: 0.5\n");
  SweepOptions options;
  options.results_path = dir.file("one.csv");
  runSweep(SweepPlan(loadSweepSpec(spec, {})), options);
  ReportOptions report;
  report.results = {options.results_path};
  report.out_dir = dir.file("report");
  report.figure_script = std::string(CONI_SOURCE_DIR) + "/scripts/sweep-figures";
  writeReport(report);
  const std::string heatmaps = readAll(dir.file("report/one-heatmaps.svg"));
  for (const char* title : {"(a) omega = 0.31", "(b) r-v at omega: left out", "left out: omega_radps has 1 value on this grid, shown in (a)",
                            "(c) v = 0.5", "(d) v = 1", "(e) r = 0.5", "(f) r = 1", "failure level 0.3 m off the scale"})
    EXPECT_NE(heatmaps.find(title), std::string::npos) << title;
  const ResultsFile results = readResults(options.results_path);
  for (const ResultRow& row : results.rows) {
    const std::string value = formatFixed(std::stod(row.fields[results.column("mean_error_m")]), 4);
    EXPECT_NE(heatmaps.find(">" + value + "<"), std::string::npos) << "run " << row.run << ": " << value;
  }
  const std::string scatter = readAll(dir.file("report/one-scatter.svg"));
  EXPECT_NE(scatter.find("(a) runs with e &lt;= 0.3 m"), std::string::npos);
  EXPECT_NE(scatter.find("(b) runs with e within"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.file("report/.one-layout.json")));  // the plan handed over is cleaned up
}

}  // namespace
}  // namespace coni::study
