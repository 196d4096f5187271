// The estimator's biases in the flight log (docs/flight-log.md): the columns est_n_bias_* and
// est_n_world_bias_* hold the estimator's b + b_W and b_W of each step the MPC ran on it, NaN
// on the others (the baseline preset: every step), and its readers take them, and a log
// written before them.
#include <gtest/gtest.h>

#include <cmath>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/sim/profiles.hpp"

namespace coni::sim {
namespace {

// The realistic profile (rotor drag, wind) over a circling deck: a bias the estimator must find.
FlightResult realisticFlight(const onboard::OnboardConfig& controller) {
  SimulatorConfig c = loadSimulatorConfig("realistic", "", {{"seed", "2"}});
  c.motion.type = "circle";
  c.motion.yaw_rate_radps = 0.5;
  FlightOptions options;
  options.duration_s = 4.0;
  return fly(c, controller, mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
}

bool allNaN(const Eigen::Vector3d& v) { return v.array().isNaN().all(); }

// The log's text read back by the playback page's rules (every column, estimates finite): the
// bias columns, NaN and all, are taken; returns their values row by row.
std::vector<std::array<double, 6>> readBias(const std::string& text, FlightLogContent content) {
  InputLines lines{std::string_view(text)};
  FlightLogRules rules{true, {}, false, false};
  rules.truth_required = false;
  FlightLogReader reader(lines, "log", rules);
  EXPECT_EQ(reader.columns(), flightLogColumns(content));
  std::array<std::size_t, 6> at{};
  for (std::size_t k = 0; k < 6; ++k) at[k] = reader.column(flightLogBiasColumns()[k]);
  std::vector<std::array<double, 6>> out;
  std::vector<double> values;
  while (reader.next(values)) {
    std::array<double, 6> row{};
    for (std::size_t k = 0; k < 6; ++k) row[k] = values[at[k]];
    out.push_back(row);
  }
  return out;
}

TEST(FlightLogBias, TheColumnsAreTheEstimatorsBiasAtEachStepItFlewOn) {
  const FlightResult r = realisticFlight(onboard::controllerPreset("default"));
  ASSERT_TRUE(r.metrics.estimator.enabled);
  int finite_rows = 0;
  double largest_mps2 = 0.0;
  const FlightLogRow* last = nullptr;
  for (const FlightLogRow& row : r.log) {
    // Whole and world part are there together or not at all (the default preset has the world state).
    ASSERT_EQ(allNaN(row.bias_N_mps2), allNaN(row.world_bias_N_mps2)) << "t " << row.t_s;
    if (allNaN(row.bias_N_mps2)) continue;
    ASSERT_TRUE(row.bias_N_mps2.allFinite() && row.world_bias_N_mps2.allFinite()) << "t " << row.t_s;
    ++finite_rows;
    largest_mps2 = std::max(largest_mps2, row.bias_N_mps2.norm());
    last = &row;
  }
  // One finite row for each step whose x0 came from the estimator, and none other.
  EXPECT_EQ(finite_rows, r.metrics.estimator.estimator_steps);
  EXPECT_GT(finite_rows, static_cast<int>(r.log.size()) - 20);  // all but the steps before the first measurement
  // The last is the estimator's bias the run line reports at the end: the same double.
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->bias_N_mps2, r.metrics.estimator.specific_force_bias_N_mps2);
  // Drag and wind in the realistic profile: a bias well above the accelerometer's 0.025 m/s^2.
  EXPECT_GT(largest_mps2, 0.1);
  // Written and read back: the log's columns are these doubles exactly (shortest round trip).
  const auto read = readBias(formatFlightLog(r.log), FlightLogContent::kWithTruth);
  ASSERT_EQ(read.size(), r.log.size());
  for (std::size_t i = 0; i < read.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double whole = r.log[i].bias_N_mps2[k], world = r.log[i].world_bias_N_mps2[k];
      ASSERT_TRUE(std::isnan(whole) ? std::isnan(read[i][k]) : read[i][k] == whole) << "row " << i;
      ASSERT_TRUE(std::isnan(world) ? std::isnan(read[i][3 + k]) : read[i][3 + k] == world) << "row " << i;
    }
}

TEST(FlightLogBias, WithoutTheWorldStateItsColumnsAreNaNAndTheWholeBiasStays) {
  onboard::OnboardConfig config = onboard::controllerPreset("default");
  config.estimator.filter.estimate_world_bias = false;
  const FlightResult r = realisticFlight(config);
  int finite_rows = 0;
  for (const FlightLogRow& row : r.log) {
    EXPECT_TRUE(allNaN(row.world_bias_N_mps2)) << "t " << row.t_s;
    finite_rows += row.bias_N_mps2.allFinite();
  }
  EXPECT_EQ(finite_rows, r.metrics.estimator.estimator_steps);
}

TEST(FlightLogBias, TheBaselineHasNoEstimatorSoEveryBiasIsNaNAndTheLogReads) {
  const FlightResult r = realisticFlight(onboard::controllerPreset("baseline"));
  for (const FlightLogRow& row : r.log) {
    ASSERT_TRUE(allNaN(row.bias_N_mps2)) << "t " << row.t_s;
    ASSERT_TRUE(allNaN(row.world_bias_N_mps2)) << "t " << row.t_s;
  }
  // A real flight's log of it, read as the page reads one.
  const auto read = readBias(formatFlightLog(r.log, "", FlightLogContent::kOnboard), FlightLogContent::kOnboard);
  ASSERT_EQ(read.size(), r.log.size());
  for (const auto& row : read)
    for (double v : row) ASSERT_TRUE(std::isnan(v));
}

// The columns came within version 2: a log of an older coni (no bias columns) is read by every
// reader's rules; one with a part of them is refused naming the first missing.
TEST(FlightLogBias, ALogBeforeTheColumnsIsReadAndAPartOfThemIsRefused) {
  std::vector<FlightLogRow> log(2);
  log[1].t_s = 0.01;
  for (FlightLogRow& row : log) row.estimate.q_NB = row.reference.q_NB = row.truth.q_NB = Eigen::Quaterniond::Identity();
  const std::string text = formatFlightLog(log);
  const auto without = [&](std::size_t keep) {
    // The column row and each row cut after `keep` of the bias columns.
    std::string out;
    std::size_t start = 0;
    while (start < text.size()) {
      const std::size_t end = text.find('\n', start);
      std::string line = text.substr(start, end - start);
      if (line[0] != '#')
        for (std::size_t k = keep; k < 6; ++k) line.erase(line.rfind(','));
      out += line + "\n";
      start = end + 1;
    }
    return out;
  };
  for (const bool every_column : {true, false}) {
    FlightLogRules rules{every_column, every_column ? std::vector<std::string>{} : flightLogColumns(), false, false};
    const std::string old_text = without(0);  // lines are views: the text outlives the reader
    InputLines old_lines{std::string_view(old_text)};
    FlightLogReader old_reader(old_lines, "old.csv", rules);
    EXPECT_EQ(old_reader.column("est_n_bias_x_mps2"), old_reader.columns().size());
    std::vector<double> values;
    int rows = 0;
    while (old_reader.next(values)) ++rows;
    EXPECT_EQ(rows, 2);
    const std::string part = without(4);
    InputLines part_lines{std::string_view(part)};
    try {
      FlightLogReader reader(part_lines, "part.csv", rules);
      ADD_FAILURE() << "a part of the bias columns was read";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                "part.csv:2: column 'est_n_world_bias_y_mps2' is missing: a log has the estimator's bias columns "
                "(est_n_bias_x_mps2 ... est_n_world_bias_z_mps2) all or none");
    }
  }
}

}  // namespace
}  // namespace coni::sim
