// What a writer writes, its reader reads back: exactly (bit for bit for numbers, byte for
// byte for names), for every format coni writes: the reference file, the flight log, and the
// YAML of every config (simulator, controller, spec, scene), including names with quotes,
// commas, newlines and other characters that a naive writer would break on.
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdio>
#include <cstring>
#include <functional>
#include <cmath>
#include <limits>
#include <random>

#include "coni/common/config.hpp"
#include "coni/common/csv.hpp"
#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/common/json_read.hpp"
#include "coni/common/reference.hpp"
#include "coni/common/rotation.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/mpc/ocp.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/sim/simulator.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni {
namespace {

const std::vector<std::string> kAwkwardNames = {
    "plain",       "a\nb",           "quote\"d, with a comma", "'single'", " leading and trailing ", "tab\there",
    "\"quoted\"",  "back\\slash\\n", "",                       "#hash",    "key: value # comment",  "- dash",
    "[list]",      "{map}",          "null",                   "~",        "true",                  "1e5",
    "\r\n\x01\x7f", "ünïcödé ✓",     "&anchor *alias !tag",    "%percent", "@at `tick`",            "trailing\\",
};

// Assigns random values of every kind to every field a config visits: numbers across the whole
// range of a double (subnormal, huge, negative zero), whole numbers to their limits, awkward
// strings, lists of random length.
class Randomiser final : public ConfigVisitor {
 public:
  explicit Randomiser(std::uint64_t seed) : engine_(seed) {}
  void field(std::string_view, double& value, std::string_view) override { value = number(); }
  void field(std::string_view, int& value, std::string_view) override {
    value = std::uniform_int_distribution<int>(std::numeric_limits<int>::min(), std::numeric_limits<int>::max())(engine_);
  }
  void field(std::string_view, std::uint64_t& value, std::string_view) override { value = engine_(); }
  void field(std::string_view, bool& value, std::string_view) override { value = engine_() % 2 == 0; }
  void field(std::string_view name, std::string& value, std::string_view) override {
    // The simulator's `vehicle` names a description that reading it loads: a shipped one.
    if (name == "vehicle") value = engine_() % 2 == 0 ? "paper" : "realistic";
    else value = kAwkwardNames[engine_() % kAwkwardNames.size()];
  }
  void field(std::string_view, Eigen::Vector3d& value, std::string_view) override { value = {number(), number(), number()}; }
  void field(std::string_view, std::vector<double>& value, std::string_view) override {
    value.resize(engine_() % 4);
    for (double& v : value) v = number();
  }
  void field(std::string_view, std::vector<Eigen::Vector3d>& value, std::string_view) override {
    value.resize(engine_() % 4);
    for (auto& v : value) v = {number(), number(), number()};
  }

 protected:
  bool enterSection(std::string_view, std::string_view) override { return true; }
  void leaveSection() override {}
  int enterList(std::string_view, std::string_view, int) override { return static_cast<int>(engine_() % 3); }
  void enterItem(int) override {}
  void leaveItem() override {}
  void leaveList() override {}

 private:
  double number() {
    switch (engine_() % 6) {
      case 0: return std::uniform_real_distribution<double>(-10.0, 10.0)(engine_);
      case 1: return std::ldexp(std::uniform_real_distribution<double>(-1.0, 1.0)(engine_), static_cast<int>(engine_() % 2000) - 1000);
      case 2: return -0.0;
      case 3: return std::numeric_limits<double>::denorm_min() * static_cast<double>(engine_() % 1000 + 1);
      case 4: return (engine_() % 2 ? 1 : -1) * std::numeric_limits<double>::max();
      default: return static_cast<double>(static_cast<int>(engine_() % 2001) - 1000);
    }
  }
  std::mt19937_64 engine_;
};

// An exact record of every value visited: numbers as hex floats, strings with their length.
class Dump final : public ConfigVisitor {
 public:
  std::string text;
  void field(std::string_view name, double& value, std::string_view) override { put(name, hex(value)); }
  void field(std::string_view name, int& value, std::string_view) override { put(name, std::to_string(value)); }
  void field(std::string_view name, std::uint64_t& value, std::string_view) override { put(name, std::to_string(value)); }
  void field(std::string_view name, bool& value, std::string_view) override { put(name, value ? "true" : "false"); }
  void field(std::string_view name, std::string& value, std::string_view) override {
    put(name, std::to_string(value.size()) + ":" + value);
  }
  void field(std::string_view name, Eigen::Vector3d& value, std::string_view) override {
    put(name, hex(value.x()) + " " + hex(value.y()) + " " + hex(value.z()));
  }
  void field(std::string_view name, std::vector<double>& value, std::string_view) override {
    std::string all;
    for (double v : value) all += hex(v) + " ";
    put(name, all);
  }
  void field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view) override {
    std::string all;
    for (const auto& v : value) all += hex(v.x()) + " " + hex(v.y()) + " " + hex(v.z()) + "; ";
    put(name, all);
  }

 protected:
  bool enterSection(std::string_view name, std::string_view) override {
    put(name, "{");
    return true;
  }
  void leaveSection() override { text += "}\n"; }
  int enterList(std::string_view name, std::string_view, int size) override {
    put(name, "[" + std::to_string(size));
    return size;
  }
  void enterItem(int) override { text += "- "; }
  void leaveItem() override {}
  void leaveList() override { text += "]\n"; }

 private:
  static std::string hex(double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%a", value);
    return buffer;
  }
  void put(std::string_view name, const std::string& value) { text += std::string(name) + "=" + value + "\n"; }
};

template <class Config>
std::string dump(Config config) {
  Dump d;
  config.visit(d);
  return d.text;
}

// Written as YAML, read back (without validate(): random values need not be sane), equal.
template <class Config>
void expectYamlRoundTrip(const char* what) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Config config;
    Randomiser randomise(seed);
    config.visit(randomise);
    YamlConfigWriter writer;
    config.visit(writer);
    Config read;
    YamlConfigReader reader = YamlConfigReader::fromString(writer.text(), what);
    read.visit(reader);
    reader.finish();
    ASSERT_EQ(dump(read), dump(config)) << what << ", seed " << seed << ", written as:\n" << writer.text();
  }
}

TEST(RoundTrip, EveryConfigWrittenAsYamlReadsBackExactly) {
  expectYamlRoundTrip<sim::SimulatorConfig>("simulator config");
  expectYamlRoundTrip<mpc::ControllerConfig>("controller config");
  expectYamlRoundTrip<trajectories::TrajectorySpec>("trajectory spec");
  expectYamlRoundTrip<geometry::Scene>("scene");
}

// The defaults as `coni sim-config` / `coni controller-config` print them load as a file and
// validate: the printed config is one the reader accepts, not only one it parses.
TEST(RoundTrip, PrintedDefaultsLoadAndValidate) {
  sim::SimulatorConfig simulator;
  EXPECT_NO_THROW(loadConfigText(defaultsAsYaml<sim::SimulatorConfig>(), "sim-config", {}, simulator));
  const sim::SimulatorConfig simulator_defaults;  // named: GCC 12 warns falsely on a temporary here
  EXPECT_EQ(dump(simulator), dump(simulator_defaults));
  mpc::ControllerConfig controller;
  EXPECT_NO_THROW(loadConfigText(defaultsAsYaml<mpc::ControllerConfig>(), "controller-config", {}, controller));
  EXPECT_EQ(dump(controller), dump(mpc::ControllerConfig{}));
}

Reference randomReference(std::uint64_t seed, bool periodic) {
  std::mt19937_64 engine(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Reference r;
  r.name = kAwkwardNames[seed % kAwkwardNames.size()];
  r.spec = kAwkwardNames[(seed + 7) % kAwkwardNames.size()] + " --set name=\"x, y\"";
  r.sample_step_s = 0.01 + 0.001 * (seed % 7);
  r.periodic = periodic;
  r.max_speed_mps = 1.0 + u(engine) * 0.5;
  r.max_accel_mps2 = periodic ? 0.0 : 2.0 + u(engine);
  double t = 0.0;
  for (int k = 0; k < 50; ++k) {
    ReferenceSample s;
    s.t_s = t;
    s.p_N_m = Eigen::Vector3d(u(engine), u(engine), u(engine)) * 5.0;
    s.v_N_mps = Eigen::Vector3d(u(engine), u(engine), u(engine)) / 3.0;
    s.q_NB = quaternionFromRotationVector(Eigen::Vector3d(u(engine), u(engine), u(engine)));
    s.a_N_mps2 = Eigen::Vector3d(u(engine), u(engine), u(engine)) * 1e-7;
    s.thrust_mps2 = 9.81 + u(engine);
    s.rate_B_radps = Eigen::Vector3d(u(engine), u(engine), u(engine)) * 3.0;
    r.samples.push_back(s);
    t += r.sample_step_s * (1.0 + 0.1 * u(engine));
  }
  r.duration_s = periodic ? t : r.samples.back().t_s;
  return r;
}

TEST(RoundTrip, AReferenceFileReadsBackExactlyWithAwkwardNames) {
  const std::string path = ::testing::TempDir() + "coni_round_trip_ref.csv";
  for (std::uint64_t seed = 0; seed < 2 * kAwkwardNames.size(); ++seed) {
    const Reference written = randomReference(seed, seed % 2 == 1);
    // A header is one line: a name or spec with a control character (but a tab) is refused.
    const auto oneLine = [](const std::string& text) {
      return std::none_of(text.begin(), text.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 && c != '\t'; });
    };
    if (!oneLine(written.name) || !oneLine(written.spec)) {
      EXPECT_THROW(writeReference(path, written), InputError) << "seed " << seed;
      continue;
    }
    writeReference(path, written);
    const Reference read = readReference(path);
    EXPECT_EQ(read.name, written.name) << "seed " << seed;
    EXPECT_EQ(read.spec, written.spec) << "seed " << seed;
    EXPECT_EQ(read.sample_step_s, written.sample_step_s);
    EXPECT_EQ(read.periodic, written.periodic);
    EXPECT_EQ(read.duration_s, written.duration_s);
    EXPECT_EQ(read.max_speed_mps, written.max_speed_mps);
    EXPECT_EQ(read.max_accel_mps2, written.max_accel_mps2);
    ASSERT_EQ(read.samples.size(), written.samples.size());
    for (std::size_t k = 0; k < read.samples.size(); ++k) {
      const ReferenceSample &a = read.samples[k], &b = written.samples[k];
      EXPECT_EQ(a.t_s, b.t_s);
      EXPECT_EQ(a.p_N_m, b.p_N_m);
      EXPECT_EQ(a.v_N_mps, b.v_N_mps);
      EXPECT_EQ(a.q_NB.coeffs(), b.q_NB.coeffs());
      EXPECT_EQ(a.a_N_mps2, b.a_N_mps2);
      EXPECT_EQ(a.thrust_mps2, b.thrust_mps2);
      EXPECT_EQ(a.rate_B_radps, b.rate_B_radps);
    }
    // The name stays on its header line: one line per row, ten header lines.
    const std::string text = formatReference(written);
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 10 + static_cast<long>(written.samples.size()));
  }
  std::remove(path.c_str());
}

TEST(RoundTrip, AFlightLogReadsBackExactly) {
  std::mt19937_64 engine(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<sim::FlightLogRow> log;
  for (int k = 0; k < 40; ++k) {
    sim::FlightLogRow row{};
    row.t_s = 0.01 * k + 1e-17 * k;
    auto vec = [&] {
      const double scale = std::ldexp(1.0, static_cast<int>(engine() % 40) - 20);
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) v(i) = scale * u(engine);
      return v;
    };
    row.target.position_W_m = vec();
    row.target.q_WN = quaternionFromRotationVector(vec());
    row.target.velocity_W_mps = vec();
    row.quadrotor.position_W_m = vec();
    row.quadrotor.q_WB = quaternionFromRotationVector(vec());
    row.truth.p_N_m = vec();
    row.truth.v_N_mps = vec();
    row.truth.q_NB = quaternionFromRotationVector(vec());
    row.estimate.p_N_m = vec();
    row.estimate.q_NB = quaternionFromRotationVector(vec());
    row.reference.q_NB = Eigen::Quaterniond::Identity();
    row.info.status = static_cast<mpc::SolveStatus>(k % mpc::kSolveStatusCount);
    row.info.fallback = k % 3 == 0;
    row.info.time_us = std::abs(u(engine)) * 1e3;
    row.error_m = std::abs(u(engine));
    row.true_error_m = std::abs(u(engine));
    log.push_back(row);
  }
  const std::string path = ::testing::TempDir() + "coni_round_trip_log.csv";
  sim::writeFlightLog(path, log);
  ASSERT_TRUE(sim::looksLikeFlightLog(path));
  const std::vector<sim::LoggedPose> poses = sim::readFlightLogPoses(path);
  ASSERT_EQ(poses.size(), log.size());
  for (std::size_t k = 0; k < log.size(); ++k) {
    EXPECT_EQ(poses[k].t_s, log[k].t_s);
    EXPECT_EQ(poses[k].p_N_m, log[k].truth.p_N_m);
    EXPECT_EQ(poses[k].q_NB.coeffs(), log[k].truth.q_NB.coeffs());
  }
  std::remove(path.c_str());
}

// The flight-log reader (the clearance check's, the page's) streams and stops at the row
// limit: the row after the limit is refused by its line number, whatever follows (a pipe of
// ten million rows). A narrow log keeps the test quick: two columns of a real flight's log.
TEST(RoundTrip, TheLogReaderRefusesTheRowAfterTheLimit) {
  std::string text = std::string("# format: ") + sim::kFlightLogFormat + "\nt,e\n";
  for (std::size_t k = 0; k <= sim::kMaxFlightLogRows; ++k) text += std::to_string(k + 1) + ",0\n";
  sim::FlightLogRules rules{false, {"t", "rel_true_px"}, true, true};
  rules.truth_required = false;
  InputLines in{std::string_view(text)};
  try {
    sim::FlightLogReader reader(in, "big.csv", rules);
    std::vector<double> row;
    while (reader.next(row)) {
    }
    ADD_FAILURE() << "a log over the row limit was read";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), "big.csv:" + std::to_string(sim::kMaxFlightLogRows + 3) + ": more than " +
                                             std::to_string(sim::kMaxFlightLogRows) + " rows (an hour at 100 Hz), the limit of a flight log");
  }
}

// The one flight-log reader under its two callers' rules: the clearance check reads the
// truth of a log whose estimate went NaN under a fault, and of a version-1 log; the playback
// rules refuse both, naming the line and the column.
TEST(RoundTrip, TheFlightLogReaderKeepsEachCallersRules) {
  std::vector<sim::FlightLogRow> log(3);
  for (int k = 0; k < 3; ++k) {
    log[k].t_s = 0.01 * k;
    log[k].truth.p_N_m = {1.0 + k, 2.0, 3.0};
  }
  log[1].estimate.p_N_m.x() = std::numeric_limits<double>::quiet_NaN();
  log[1].estimate.q_NB.coeffs().setConstant(std::numeric_limits<double>::quiet_NaN());
  log[1].error_m = log[1].x0_error_m = std::numeric_limits<double>::quiet_NaN();
  const std::string text = sim::formatFlightLog(log);
  const sim::FlightLogRules check_rules{false, {"t", "rel_true_px"}, true, true}, page_rules{true, {}, false, false};
  InputLines check_in{std::string_view(text)};
  const std::vector<sim::LoggedPose> poses = sim::readFlightLogPoses(check_in, "nan.csv");
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[2].p_N_m, Eigen::Vector3d(3.0, 2.0, 3.0));
  auto errorUnder = [](const std::string& bytes, const sim::FlightLogRules& rules) {
    try {
      InputLines in{std::string_view(bytes)};
      sim::FlightLogReader reader(in, "log.csv", rules);
      std::vector<double> row;
      while (reader.next(row)) {
      }
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(errorUnder(text, check_rules), "no error");
  EXPECT_EQ(errorUnder(text, page_rules), "log.csv:4: rel_est_px: expected a finite number, got 'nan'");
  std::string v1 = text;
  v1.replace(v1.find(sim::kFlightLogFormat), std::string(sim::kFlightLogFormat).size(), sim::kFlightLogFormatV1);
  EXPECT_EQ(errorUnder(v1, check_rules), "no error");
  EXPECT_EQ(errorUnder(v1, page_rules), "log.csv:1: expected '# format: coni-flight-log 2': not a flight log of this version");
  // Rules asking a column the log lacks, and a quaternion off its unit norm.
  EXPECT_EQ(errorUnder(text, {false, {"t", "rel_true_pw"}, true, true}), "log.csv:2: column 'rel_true_pw' is missing");
  std::vector<sim::FlightLogRow> off = log;
  off[2].truth.q_NB = Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(errorUnder(sim::formatFlightLog(off), check_rules), "log.csv:5: rel_true_qw..z: norm 2, expected 1");
}

// The log's text with the columns `drop` names taken out of its column row and every row.
std::string withoutColumns(const std::string& text, const std::function<bool(std::string_view)>& drop) {
  std::string out;
  std::vector<bool> dropped;
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    if (line.empty() || line[0] == '#') {
      out += std::string(line) + "\n";
      continue;
    }
    splitCsvFields(line, fields);
    if (dropped.empty())
      for (const std::string_view name : fields) dropped.push_back(drop(name));
    std::string row;
    for (std::size_t i = 0; i < fields.size(); ++i)
      if (!dropped[i]) row.append(row.empty() ? "" : ",").append(fields[i]);
    out += row + "\n";
  }
  return out;
}

std::string readError(const std::string& bytes, const sim::FlightLogRules& rules) {
  try {
    InputLines in{std::string_view(bytes)};
    sim::FlightLogReader reader(in, "log.csv", rules);
    std::vector<double> row;
    while (reader.next(row)) {
    }
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

// The page's and the export's rule for a NaN estimate: taken only from a simulated flight
// whose run line turns the estimate_nan fault on, on rows at or after its start_s; the same
// NaN without that record, before the start, or in a real flight's log is refused, naming the
// line, the column and why. e and e_x0 under errors_may_be_nan stay NaN anywhere (coni
// onboard's rows without a step), and the bias columns whatever the rules.
TEST(RoundTrip, ANanEstimateIsReadOnlyUnderTheFaultItsLogRecords) {
  std::vector<sim::FlightLogRow> log(6);
  for (int k = 0; k < 6; ++k) log[k].t_s = 0.5 * k;  // 0, 0.5, ..., 2.5 s
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 4; k < 6; ++k) {  // 2 and 2.5 s: inside a window from 2 s
    log[k].estimate.p_N_m.setConstant(nan);
    log[k].estimate.q_NB.coeffs().setConstant(nan);
    log[k].measured_p_N_m.setConstant(nan);
    log[k].error_m = log[k].x0_error_m = nan;
  }
  const auto runWith = [](const std::string& nan_fault) {
    return R"({"inputs":{"simulator":{"faults":{"estimate_dropout":{"start_s":0,"duration_s":0},"estimate_nan":)" + nan_fault +
           R"(}}},"steps":6})";
  };
  const std::string on = runWith(R"({"start_s":2,"duration_s":0.5,"rate_per_s":0})");
  const std::string late = runWith(R"({"start_s":2.25,"duration_s":0.5,"rate_per_s":0})");
  const std::string off = runWith(R"({"start_s":2,"duration_s":0,"rate_per_s":0})");
  sim::FlightLogRules rules{true, {}, false, true};  // the page's (playback/src/flight_log.cpp)
  rules.estimates_nan_need_fault = true;
  rules.truth_required = false;
  rules.errors_may_be_nan = true;
  // Line 1 the format, 2 the run line, 3 the column row: the row at 2 s is line 8.
  EXPECT_EQ(readError(sim::formatFlightLog(log, on), rules), "no error");
  EXPECT_EQ(readError(sim::formatFlightLog(log, late), rules),
            "log.csv:8: rel_est_px: expected a finite number, got 'nan' before the estimate_nan fault's start at 2.25 s (the run "
            "line's inputs.simulator.faults.estimate_nan.start_s)");
  const std::string unexplained = "log.csv:8: rel_est_px: expected a finite number, got 'nan' (no estimate_nan fault in the log's run line explains a NaN estimate)";
  EXPECT_EQ(readError(sim::formatFlightLog(log, off), rules), unexplained);
  EXPECT_EQ(readError(sim::formatFlightLog(log, "{\"steps\":6}"), rules), unexplained);  // an older run line: no config
  // Without a run line the rows start a line earlier.
  EXPECT_EQ(readError(sim::formatFlightLog(log), rules),
            "log.csv:7: rel_est_px: expected a finite number, got 'nan' (no estimate_nan fault in the log's run line explains a NaN estimate)");
  // A real flight's log has no simulator and no fault, whatever its run line says.
  EXPECT_EQ(readError(sim::formatFlightLog(log, on, sim::FlightLogContent::kOnboard), rules),
            "log.csv:8: rel_est_px: expected a finite number, got 'nan' (a real flight's log: no simulated fault explains a NaN estimate)");
  // Only e and e_x0 NaN: taken under errors_may_be_nan (coni onboard's rows without a step), not without it.
  std::vector<sim::FlightLogRow> no_step(log.begin(), log.begin() + 4);
  no_step[3].error_m = no_step[3].x0_error_m = nan;
  EXPECT_EQ(readError(sim::formatFlightLog(no_step, off, sim::FlightLogContent::kOnboard), rules), "no error");
  sim::FlightLogRules strict_errors = rules;
  strict_errors.errors_may_be_nan = false;
  EXPECT_EQ(readError(sim::formatFlightLog(no_step, off), strict_errors),
            "log.csv:7: e: expected a finite number, got 'nan' (no estimate_nan fault in the log's run line explains a NaN estimate)");
  // The clearance check's rules (the default) read the truth of any of them.
  const sim::FlightLogRules check_rules{false, {"t", "rel_true_px"}, true, true};
  EXPECT_EQ(readError(sim::formatFlightLog(log, off), check_rules), "no error");
}

// Forty rows, every field of each a different value (truth and estimate alike).
std::vector<sim::FlightLogRow> randomLog() {
  std::mt19937_64 engine(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto vec = [&] { return Eigen::Vector3d(u(engine), u(engine), u(engine)); };
  auto rotation = [&] { return quaternionFromRotationVector(vec()); };
  std::vector<sim::FlightLogRow> log(40);
  for (std::size_t k = 0; k < log.size(); ++k) {
    sim::FlightLogRow& r = log[k];
    r.t_s = 0.01 * static_cast<double>(k);
    r.target.position_W_m = vec(), r.target.q_WN = rotation(), r.target.velocity_W_mps = vec();
    r.quadrotor.position_W_m = vec(), r.quadrotor.q_WB = rotation(), r.quadrotor.velocity_W_mps = vec();
    r.quadrotor.rate_B_radps = vec(), r.quadrotor.thrust_mps2 = 9.81 + u(engine);
    r.truth.p_N_m = vec(), r.truth.v_N_mps = vec(), r.truth.q_NB = rotation();
    r.estimate.p_N_m = vec(), r.estimate.v_N_mps = vec(), r.estimate.q_NB = rotation();
    r.measured_p_N_m = vec();
    r.imu.specific_force_N_mps2 = vec(), r.imu.rate_N_radps = vec(), r.imu.angular_accel_N_radps2 = vec();
    r.reference.p_N_m = vec(), r.reference.v_N_mps = vec(), r.reference.q_NB = rotation();
    r.command.thrust_mps2 = 9.81 + u(engine), r.command.rate_B_radps = vec();
    r.info.status = static_cast<mpc::SolveStatus>(k % mpc::kSolveStatusCount);
    r.info.fallback = k % 3 == 0, r.info.time_us = 100.0 + u(engine), r.info.sqp_iterations = 1 + static_cast<int>(k % 3);
    r.info.qp_iterations = 5 + static_cast<int>(k % 7), r.info.gap_norm = std::abs(u(engine));
    r.error_m = std::abs(u(engine)), r.true_error_m = std::abs(u(engine)), r.x0_error_m = std::abs(u(engine));
    r.input_time_us = 50.0 + u(engine), r.step_time_us = 70.0 + u(engine), r.estimate_stamp_s = r.t_s - 0.005;
    r.faults = static_cast<unsigned>(k % 4), r.contact_force_N = std::abs(u(engine)), r.wind_W_mps = vec();
    r.command_delay_s = 0.002 + 0.001 * u(engine);
    r.bias_N_mps2 = vec(), r.world_bias_N_mps2 = vec();
  }
  return log;
}

// A real flight's log leaves the truth group out: the writer's onboard log is the log with
// truth less those columns, every other in the same order with the same bytes; read back
// (truth not required) it has no truth column and every value equal, exactly, to the row's.
TEST(RoundTrip, AFlightLogWithoutTruthReadsBackWithoutIt) {
  const std::vector<sim::FlightLogRow> log = randomLog();
  const std::string with_truth = sim::formatFlightLog(log, "{\"steps\":40}");
  const std::string onboard = sim::formatFlightLog(log, "{\"steps\":40}", sim::FlightLogContent::kOnboard);
  EXPECT_EQ(onboard, withoutColumns(with_truth, sim::isFlightLogTruthColumn));
  const std::vector<std::string> truth = {
      "target_w_px", "target_w_py", "target_w_pz", "target_w_qw", "target_w_qx", "target_w_qy", "target_w_qz",
      "target_w_vx", "target_w_vy", "target_w_vz", "quad_w_px", "quad_w_py", "quad_w_pz", "quad_w_qw", "quad_w_qx",
      "quad_w_qy", "quad_w_qz", "quad_w_vx", "quad_w_vy", "quad_w_vz", "quad_b_wx", "quad_b_wy", "quad_b_wz",
      "quad_thrust_mps2", "rel_true_px", "rel_true_py", "rel_true_pz", "rel_true_vx", "rel_true_vy", "rel_true_vz",
      "rel_true_qw", "rel_true_qx", "rel_true_qy", "rel_true_qz", "e_true", "faults", "contact_force_n",
      "wind_w_vx", "wind_w_vy", "wind_w_vz"};
  EXPECT_EQ(sim::flightLogTruthColumns(), truth);  // the group docs/flight-log.md marks
  EXPECT_EQ(sim::flightLogColumns(sim::FlightLogContent::kOnboard).size(), sim::flightLogColumns().size() - truth.size());

  sim::FlightLogRules rules{true, {}, false, false};
  rules.truth_required = false;
  InputLines in{std::string_view(onboard)};
  sim::FlightLogReader reader(in, "onboard.csv", rules);
  EXPECT_FALSE(reader.hasTruth());
  EXPECT_EQ(reader.columns(), sim::flightLogColumns(sim::FlightLogContent::kOnboard));
  EXPECT_EQ(reader.runJson(), "{\"steps\":40}");
  for (const std::string& name : truth) EXPECT_EQ(reader.column(name), reader.columns().size()) << name;
  auto at = [&](const std::vector<double>& values, const char* name) { return values.at(reader.column(name)); };
  std::vector<double> v;
  std::size_t k = 0;
  for (; reader.next(v); ++k) {
    const sim::FlightLogRow& r = log.at(k);
    const double expected[] = {r.t_s, r.estimate.p_N_m.x(), r.estimate.v_N_mps.z(), r.estimate.q_NB.w(), r.measured_p_N_m.y(),
                               r.imu.angular_accel_N_radps2.z(), r.reference.q_NB.x(), r.command.thrust_mps2,
                               static_cast<double>(r.info.status), r.info.fallback ? 1.0 : 0.0, r.info.gap_norm, r.error_m,
                               r.x0_error_m, r.estimate_stamp_s, r.command_delay_s, r.input_time_us, r.step_time_us,
                               r.bias_N_mps2.x(), r.world_bias_N_mps2.z()};
    const char* names[] = {"t", "rel_est_px", "rel_est_vz", "rel_est_qw", "meas_py", "imu_n_betaz", "ref_qx", "cmd_thrust_mps2",
                           "solver_status", "solver_fallback", "solver_gap", "e", "e_x0", "est_stamp", "cmd_delay_s",
                           "input_time_us", "step_time_us", "est_n_bias_x_mps2", "est_n_world_bias_z_mps2"};
    for (std::size_t i = 0; i < std::size(names); ++i) EXPECT_EQ(at(v, names[i]), expected[i]) << names[i] << " row " << k;
  }
  EXPECT_EQ(k, log.size());

  // The same log with truth reads as one with truth under the same rules.
  InputLines in_truth{std::string_view(with_truth)};
  EXPECT_TRUE(sim::FlightLogReader(in_truth, "sim.csv", rules).hasTruth());
}

// A reader that needs the truth refuses a real flight's log in one line naming the file and
// what it needs; any reader refuses a part of the truth group, naming its first missing column.
TEST(RoundTrip, AFlightLogReaderRefusesAMissingOrPartialTruthGroup) {
  const std::vector<sim::FlightLogRow> log = randomLog();
  const std::string onboard = sim::formatFlightLog(log, "", sim::FlightLogContent::kOnboard);
  InputLines in{std::string_view(onboard)};
  try {
    sim::readFlightLogPoses(in, "real.csv");
    ADD_FAILURE() << "the clearance check read a log without truth";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "real.csv: no truth columns (a real flight's log): the clearance check needs the true relative poses rel_true_p*, "
              "rel_true_q*");
  }
  const sim::FlightLogRules page_rules{true, {}, false, false};
  EXPECT_EQ(readError(onboard, page_rules),
            "log.csv: no truth columns (a real flight's log): this reader needs the simulator's truth");

  const std::string with_truth = sim::formatFlightLog(log);
  const std::string partial = withoutColumns(with_truth, [](std::string_view name) { return name == "quad_w_qx" || name == "wind_w_vz"; });
  sim::FlightLogRules lenient{false, {"t"}, true, true};
  lenient.truth_required = false;
  const std::string why = ": a log has the truth group (target_w_px ... wind_w_vz) whole or not at all";
  EXPECT_EQ(readError(partial, lenient), "log.csv:2: column 'quad_w_qx' is missing" + why);
  EXPECT_EQ(readError(partial, page_rules), "log.csv:2: column 'quad_w_qx' is missing" + why);
  const std::string one = withoutColumns(with_truth, [](std::string_view name) { return sim::isFlightLogTruthColumn(name) && name != "faults"; });
  EXPECT_EQ(readError(one, lenient), "log.csv:2: column 'target_w_px' is missing" + why);
  // A column this reader asks for and an onboard log lacks is still named.
  sim::FlightLogRules wants_meas = lenient;
  wants_meas.required = {"t", "rel_true_px", "meas_px"};
  EXPECT_EQ(readError(onboard, wants_meas), "no error");  // a truth column is asked only of a log with truth
  EXPECT_EQ(readError(withoutColumns(onboard, [](std::string_view name) { return name == "meas_px"; }), wants_meas),
            "log.csv:2: column 'meas_px' is missing");
}

// JSON carries names too (--json, the flight log's run line): quoted so that any bytes give
// valid JSON, control characters escaped, valid UTF-8 kept, other bytes U+FFFD.
TEST(RoundTrip, JsonQuotesAnyNameAsValidJson) {
  EXPECT_EQ(jsonQuote("a\nb, \"q\"\\"), "\"a\\nb, \\\"q\\\"\\\\\"");
  EXPECT_EQ(jsonQuote(std::string("\x01\x1f\0", 3)), "\"\\u0001\\u001f\\u0000\"");
  EXPECT_EQ(jsonQuote("\xc3\xbcn\xe2\x9c\x93 \xf0\x9f\x9a\x81"), "\"\xc3\xbcn\xe2\x9c\x93 \xf0\x9f\x9a\x81\"");
  // A lone continuation byte, a cut sequence, an overlong form, a surrogate, beyond U+10FFFF.
  EXPECT_EQ(jsonQuote("\x80|\xe2\x9c|\xc0\xaf|\xed\xa0\x80|\xf4\x90\x80\x80"),
            "\"\\ufffd|\\ufffd\\ufffd|\\ufffd\\ufffd|\\ufffd\\ufffd\\ufffd|\\ufffd\\ufffd\\ufffd\\ufffd\"");
  // And each reads back (nlohmann-json decodes it) as the name, every bad byte a U+FFFD.
  const std::string fffd = "\xef\xbf\xbd";
  const std::vector<std::pair<std::string, std::string>> names = {
      {std::string("a\nb\r\b\f\x01\x1f\x7f\"\\/\0", 13), std::string("a\nb\r\b\f\x01\x1f\x7f\"\\/\0", 13)},
      {"\xc3\xbcn \xf0\x9f\x9a\x81", "\xc3\xbcn \xf0\x9f\x9a\x81"},
      {"\x80|\xe2\x9c|\xed\xa0\x80", fffd + "|" + fffd + fffd + "|" + fffd + fffd + fffd}};
  for (const auto& [name, read_back] : names) {
    const std::vector<JsonLeaf> leaves = flattenJson("{\"name\":" + jsonQuote(name) + "}");
    ASSERT_EQ(leaves.size(), 1u);
    EXPECT_EQ(leaves[0].text, read_back) << escapeControl(name);
  }
}

// What JsonWriter writes, flattenJson reads back leaf by leaf: each number exactly as written
// (nlohmann reads "-0" as the integer 0; the text keeps the sign), keys joined as documented.
TEST(RoundTrip, JsonLeavesAreWhatTheWriterWrote) {
  const std::vector<double> numbers = {-0.0, 1.0, 0.1, 1e-07, 1e300, 5e-324, -2.5e-3, 123456789.125};
  JsonWriter json;
  json.beginObject().beginArray("x");
  for (const double x : numbers) json.value("", x);
  json.endArray()
      .value("big", std::numeric_limits<std::uint64_t>::max())
      .value("low", std::numeric_limits<std::int64_t>::min())
      .beginObject("o").value("yes", true).value("no", false).null("none").value("s", "a,b").endObject()
      .beginArray("m").beginArray().value("", 1).value("", 2).endArray().beginObject().endObject().beginArray().endArray().endArray()
      .value("nan", std::nan(""))
      .endObject();
  const std::vector<JsonLeaf> dotted = flattenJson(json.text(), '.');
  std::vector<std::pair<std::string, std::string>> want;
  for (std::size_t i = 0; i < numbers.size(); ++i) want.emplace_back("x[" + std::to_string(i) + "]", formatNumber(numbers[i]));
  for (const auto& kv : std::vector<std::pair<std::string, std::string>>{
           {"big", "18446744073709551615"}, {"low", "-9223372036854775808"}, {"o.yes", "1"}, {"o.no", "0"},
           {"o.none", ""}, {"o.s", "a,b"}, {"m[0][0]", "1"}, {"m[0][1]", "2"}, {"nan", ""}})
    want.push_back(kv);
  ASSERT_EQ(dotted.size(), want.size()) << json.text();
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(dotted[i].key, want[i].first);
    EXPECT_EQ(dotted[i].text, want[i].second) << dotted[i].key;
    EXPECT_EQ(dotted[i].is_null, dotted[i].key == "o.none" || dotted[i].key == "nan") << dotted[i].key;
  }
  EXPECT_EQ(dotted[0].text, "-0");
  const std::vector<JsonLeaf> underscored = flattenJson(json.text());
  EXPECT_EQ(underscored[1].key, "x_1");
  EXPECT_EQ(underscored[numbers.size() + 2].key, "o_yes");
  EXPECT_EQ(underscored[numbers.size() + 7].key, "m_0_1");
  EXPECT_THROW(flattenJson(json.text().substr(1)), std::runtime_error);
}

// A member is its text as written, byte for byte: an escape stays an escape, -0 keeps its sign.
TEST(RoundTrip, JsonMemberIsTheTextAsWritten) {
  JsonWriter inner;
  inner.beginObject().value("member", 2).beginArray("list").value("", -0.0).value("", "\xff").endArray().endObject();
  const std::string object = inner.text();
  JsonWriter json;
  json.beginObject().beginObject("deep").value("member", 1).endObject().value("member", -0.0).value("name", "\xff\n");
  json.beginObject("object").value("member", 2).beginArray("list").value("", -0.0).value("", "\xff").endArray().endObject();
  json.null("none").value("last", true).endObject();
  const std::string text = json.text();
  EXPECT_EQ(jsonMember(text, "object"), object);
  EXPECT_EQ(jsonMember(text, "member"), "-0");  // the top level's, not the one inside "deep"
  EXPECT_EQ(jsonMember(text, "name"), "\"\\ufffd\\n\"");
  EXPECT_EQ(jsonMember(text, "deep"), "{\"member\":1}");
  EXPECT_EQ(jsonMember(text, "none"), "null");
  EXPECT_EQ(jsonMember(text, "last"), "true");
  EXPECT_EQ(jsonMember(jsonMember(text, "object"), "list"), "[-0,\"\\ufffd\"]");
  EXPECT_EQ(jsonMember(text, "absent"), "");
  EXPECT_EQ(jsonMember(text, "list"), "");                                 // not a top-level member
  EXPECT_EQ(jsonMember(" { \"a\" :\t[1, 2 ] ,\"b\":3}", "a"), "[1, 2 ]");  // whitespace outside kept out
  EXPECT_EQ(jsonMember(text.substr(0, text.size() - 1), "object"), "");    // malformed: nothing
}

// What is wrong, at which character (1-based), in one line; nlohmann's words for the syntax.
TEST(RoundTrip, JsonObjectErrorNamesWhatAndWhere) {
  EXPECT_EQ(jsonObjectError(" [1]"), "expected '{' at character 2");
  EXPECT_EQ(jsonObjectError("  "), "expected '{' at character 3");
  EXPECT_EQ(jsonObjectError(R"({"a":1,})"), "unexpected '}'; expected string literal at character 8");
  EXPECT_EQ(jsonObjectError(R"({"a" 1})"), "unexpected number literal; expected ':' at character 6");
  EXPECT_EQ(jsonObjectError("{\"a\":\"\x01\"}"),
            "invalid string: control character U+0001 (SOH) must be escaped to \\u0001 at character 7");
  EXPECT_EQ(jsonObjectError(R"({"a":1} x)"), "invalid literal; expected end of input at character 9");
  EXPECT_EQ(jsonObjectError("{\"a\":\"\xff\"}"), "invalid string: ill-formed UTF-8 byte at character 7");
  // kMaxJsonDepth objects nest; one more is refused at its brace.
  std::string deep;
  for (int i = 0; i < kMaxJsonDepth; ++i) deep += "{\"a\":";
  EXPECT_EQ(jsonObjectError(deep + "1" + std::string(kMaxJsonDepth, '}')), "");
  EXPECT_EQ(jsonObjectError(deep + "{}" + std::string(kMaxJsonDepth, '}')),
            "nested more than 64 deep at character " + std::to_string(deep.size() + 1));
}

}  // namespace
}  // namespace coni
