// The playback page generator: the strict flight-log reader (every column, bit for bit; each
// fault one error naming file, line and column), the JSON check, and the page's data (what
// the page decodes equals the log) and determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <regex>
#include <thread>

#include <csignal>
#include <unistd.h>

#include "coni/common/error.hpp"
#include "coni/common/json_read.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/playback/flight_log.hpp"
#include "coni/playback/page.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_log.hpp"

namespace coni {
namespace {

// A real flight: hold a point over a circling target for 0.3 s (30 control steps).
const std::vector<sim::FlightLogRow>& flight(std::uint64_t seed = 1) {
  static std::map<std::uint64_t, std::vector<sim::FlightLogRow>> logs;
  auto& log = logs[seed];
  if (log.empty()) {
    sim::SimulatorConfig config;
    config.motion.type = "circle";
    config.motion.speed_mps = 1.0;
    config.motion.yaw_rate_radps = 0.31;
    config.seed = seed;
    sim::FlightOptions options;
    options.duration_s = 0.3;
    log = sim::flyPaperLoop(config, mpc::FixedPointWindow({-1.0, 0.0, 2.0}), options).log;
  }
  return log;
}

const std::string kRun = R"({"inputs":{"scheme":"fixed-point","controller":{"thrust_min_mps2":2}},"steps":30})";

std::string logText(std::uint64_t seed = 1) { return sim::formatFlightLog(flight(seed), kRun); }

// The log text with line `line` (1-based) passed through `edit`.
std::string editLine(const std::string& text, int line, const std::function<std::string(std::string)>& edit) {
  std::string out;
  std::size_t start = 0;
  for (int n = 1; start < text.size(); ++n) {
    const std::size_t end = text.find('\n', start);
    const std::string row = text.substr(start, end - start);
    out += (n == line ? edit(row) : row) + "\n";
    start = end + 1;
  }
  return out;
}

std::string replaceField(const std::string& row, std::size_t field, const std::string& value) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (std::size_t comma; (comma = row.find(',', start)) != std::string::npos; start = comma + 1) fields.push_back(row.substr(start, comma - start));
  fields.push_back(row.substr(start));
  fields.at(field) = value;
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
  return out;
}

std::size_t columnIndex(const std::string& name) {
  const auto& columns = playback::flightLogColumns();
  return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
}

std::string errorOfCall(const std::function<void()>& run) {
  try {
    run();
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

std::string errorOf(const std::string& text) {
  try {
    playback::parseFlightLog(text, "flight.csv");
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(PlaybackLog, ReadsEveryColumnBackBitForBit) {
  const playback::FlightLog log = playback::parseFlightLog(logText(), "flight.csv");
  ASSERT_EQ(log.rows(), flight().size());
  EXPECT_EQ(log.columns, playback::flightLogColumns());
  EXPECT_EQ(log.run_json, kRun);
  for (std::size_t i = 0; i < log.rows(); ++i) {
    const sim::FlightLogRow& row = flight()[i];
    EXPECT_EQ(log.column("t")[i], row.t_s);  // shortest round-trip text: exact
    EXPECT_EQ(log.column("quad_w_px")[i], row.quadrotor.position_W_m.x());
    EXPECT_EQ(log.column("rel_true_qz")[i], row.truth.q_NB.z());
    EXPECT_EQ(log.column("cmd_wy")[i], row.command.rate_B_radps.y());
    EXPECT_EQ(log.column("solver_status")[i], static_cast<double>(row.info.status));
    EXPECT_EQ(log.column("e_true")[i], row.true_error_m);
  }
  EXPECT_THROW(log.column("no_such_column"), std::out_of_range);
}

// A real flight's log (the writer's onboard kind, no truth group) is read as it is: every
// other column, bit for bit, and marked as without truth.
TEST(PlaybackLog, ReadsARealFlightsLogWithoutTruth) {
  const playback::FlightLog log =
      playback::parseFlightLog(sim::formatFlightLog(flight(), kRun, sim::FlightLogContent::kOnboard), "real.csv");
  EXPECT_FALSE(log.has_truth);
  EXPECT_EQ(log.columns, sim::flightLogColumns(sim::FlightLogContent::kOnboard));
  ASSERT_EQ(log.rows(), flight().size());
  for (std::size_t i = 0; i < log.rows(); ++i) {
    EXPECT_EQ(log.column("rel_est_px")[i], flight()[i].estimate.p_N_m.x());
    EXPECT_EQ(log.column("e")[i], flight()[i].error_m);
  }
  EXPECT_THROW(log.column("rel_true_px"), std::out_of_range);
  EXPECT_TRUE(playback::parseFlightLog(logText(), "sim.csv").has_truth);
}

TEST(PlaybackLog, EachFaultIsOneErrorNamingFileLineAndColumn) {
  const std::string text = logText();  // line 1 format, 2 run, 3 columns, 4.. rows
  // A missing column, from the column row and every row.
  const auto without = [&](const std::string& column) {
    std::string out;
    for (std::size_t start = 0; start < text.size();) {
      const std::size_t end = text.find('\n', start);
      std::string row = text.substr(start, end - start);
      if (row[0] != '#') {
        row = replaceField(row, columnIndex(column), "\x01");
        row.erase(row.find(",\x01"), 2);
      }
      out += row + "\n";
      start = end + 1;
    }
    return out;
  };
  EXPECT_EQ(errorOf(without("e_x0")), "flight.csv:3: column 'e_x0' is missing");
  // A part of the truth group is refused (the whole group or none: a real flight's log).
  EXPECT_EQ(errorOf(without("quad_w_px")),
            "flight.csv:3: column 'quad_w_px' is missing: a log has the truth group (target_w_px ... wind_w_vz) whole or not at all");
  EXPECT_EQ(errorOf(editLine(text, 13, [](std::string r) { return replaceField(r, columnIndex("rel_true_px"), "nan"); })),
            "flight.csv:13: rel_true_px: expected a finite number, got 'nan'");
  EXPECT_EQ(errorOf(editLine(text, 9, [](std::string r) { return replaceField(r, columnIndex("e"), "1e999"); })),
            "flight.csv:9: e: expected a finite number, got '1e999'");
  // NaN is a gap only where coni writes one: e, e_x0 (coni onboard's rows without a step) and the
  // estimator's bias; an estimate, which the 3D view draws, only under the estimate_nan fault the
  // log records (this flight's has none: RoundTrip.ANanEstimateIsReadOnlyUnderTheFaultItsLogRecords).
  const auto nanIn = [&](const char* column) {
    return errorOf(editLine(text, 9, [&](std::string r) { return replaceField(r, columnIndex(column), "nan"); }));
  };
  EXPECT_EQ(nanIn("e"), "(no error)");
  EXPECT_EQ(nanIn("e_x0"), "(no error)");
  EXPECT_EQ(nanIn("est_n_world_bias_z_mps2"), "(no error)");
  EXPECT_EQ(nanIn("rel_est_px"),
            "flight.csv:9: rel_est_px: expected a finite number, got 'nan' (no estimate_nan fault in the log's run line explains a NaN "
            "estimate)");
  EXPECT_EQ(errorOf(editLine(text, 8, [](std::string r) { return replaceField(r, 0, "0.03"); })),
            "flight.csv:8: t: 0.03 does not increase (the row before: 0.03)");
  EXPECT_EQ(errorOf(editLine(text, 5, [](std::string r) { return replaceField(r, columnIndex("solver_status"), "fine"); })),
            "flight.csv:5: solver_status: unknown solver status 'fine'");
  EXPECT_EQ(errorOf(editLine(text, 6, [](std::string r) { return replaceField(r, columnIndex("quad_w_qw"), "2"); })).substr(0, 30),
            "flight.csv:6: quad_w_qw..z: no");
  const std::string width = std::to_string(playback::flightLogColumns().size());
  const std::string wider = std::to_string(playback::flightLogColumns().size() + 1);
  EXPECT_EQ(errorOf(editLine(text, 6, [](std::string r) { return r + ",1"; })), "flight.csv:6: expected " + width + " values, got " + wider);
  EXPECT_EQ(errorOf(editLine(text, 3, [](std::string r) { return r + ",extra"; })),
            "flight.csv:3: column " + wider + " 'extra' is not a flight-log column");
  EXPECT_EQ(errorOf(editLine(text, 2, [](std::string) { return "# run: {\"steps\":30,}"; })),
            "flight.csv:2: run: not one JSON object: unexpected '}'; expected string literal at character 13");
  EXPECT_EQ(errorOf(text.substr(0, text.size() - 5)).substr(0, 50), "flight.csv:33: the last line has no line end: the ");
  EXPECT_EQ(errorOf("t,e\n0,1\n"), "flight.csv:1: expected '# format: coni-flight-log 2': not a flight log");
  EXPECT_EQ(errorOf(text.substr(0, text.find("\n", text.find("\n", text.find("\n") + 1) + 1) + 1)), "flight.csv: no rows");
}

// A log is read once, streamed: one of endless rows through a pipe is refused at the row
// limit while the writer is still writing, in the memory of the rows kept, not of the input.
TEST(PlaybackLog, AnEndlessLogThroughAPipeIsRefusedAtTheRowLimit) {
  const std::string text = logText();
  const std::size_t first_row = text.find('\n', text.find("\nt,") + 1) + 1;
  const std::string head = text.substr(0, first_row), row = text.substr(first_row, text.find('\n', first_row) + 1 - first_row);
  const std::size_t t_end = row.find(',');
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::signal(SIGPIPE, SIG_IGN);
  std::thread writer([&, fd = fds[1]] {
    auto put = [fd](const std::string& bytes) { return ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size()); };
    bool open = put(head);
    for (long i = 0; open && i < 10000000; ++i) open = put(formatNumber(1.0 + 0.01 * static_cast<double>(i)) + row.substr(t_end));
    ::close(fd);
  });
  const std::string error = errorOfCall([&] { playback::readFlightLog("/proc/self/fd/" + std::to_string(fds[0])); });
  ::close(fds[0]);
  writer.join();
  EXPECT_NE(error.find("more than " + std::to_string(playback::kMaxLogRows) + " rows"), std::string::npos) << error;
}

// --ref and --scene must be the files the log flew, by the digests its '# run:' line records.
TEST(PlaybackLog, AFileTheLogDidNotFlyIsRefusedNamingBoth) {
  playback::FlightLog log;
  log.source = "flight.csv";
  log.run_json = R"({"inputs":{"scheme":"fixed-plan","reference":"fig8.csv","scene":null,"reference_fnv1a64":"00000000000000aa","scene_fnv1a64":null}})";
  EXPECT_NO_THROW(playback::requireFlownFile(log, "reference", "--ref", "copy.csv", "00000000000000aa"));
  const std::string other = errorOfCall([&] { playback::requireFlownFile(log, "reference", "--ref", "land.csv", "00000000000000bb"); });
  EXPECT_NE(other.find("--ref land.csv: not the reference flight.csv flew"), std::string::npos) << other;
  EXPECT_NE(other.find("'fig8.csv' with fnv1a64 00000000000000aa"), std::string::npos) << other;
  const std::string none = errorOfCall([&] { playback::requireFlownFile(log, "scene", "--scene", "rings.yaml", "00000000000000cc"); });
  EXPECT_NE(none.find("flown without a scene"), std::string::npos) << none;
  log.run_json = R"({"inputs":{"scheme":"fixed-plan","reference":"fig8.csv"}})";  // an older coni: nothing to compare
  EXPECT_NO_THROW(playback::requireFlownFile(log, "reference", "--ref", "land.csv", "00000000000000bb"));
}

TEST(PlaybackJson, AcceptsObjectsAndRefusesEverythingElse) {
  EXPECT_EQ(jsonObjectError(R"( {"a":[1,-2.5e-3,true,false,null,"x\"\u00e9"],"b":{}} )"), "");
  EXPECT_EQ(jsonObjectError(kRun), "");
  EXPECT_NE(jsonObjectError("[1]"), "");
  EXPECT_NE(jsonObjectError(R"({"a":NaN})"), "");
  EXPECT_NE(jsonObjectError(R"({"a":01})"), "");
  EXPECT_NE(jsonObjectError(R"({"a":1,})"), "");
  EXPECT_NE(jsonObjectError(R"({"a":"unterminated})"), "");
  EXPECT_NE(jsonObjectError(R"({"a":1} {})"), "");
  EXPECT_NE(jsonObjectError("{\"a\":\"tab\there\"}"), "");
  EXPECT_NE(jsonObjectError(std::string(100, '[')), "");
}

// The page's embedded data, decoded the way the page decodes it.
std::string dataOf(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"coni-data\">";
  const std::size_t start = page.find(open) + open.size();
  return page.substr(start, page.find("</script>", start) - start);
}

std::vector<float> decodeFloat32(const std::string& base64) {
  std::vector<unsigned char> bytes;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (char c : base64) {
    if (c == '=') break;
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    buffer = (buffer << 6) | static_cast<std::uint32_t>(std::strchr(alphabet, c) - alphabet);
    if ((bits += 6) >= 8) bytes.push_back(static_cast<unsigned char>(buffer >> (bits -= 8)));
  }
  std::vector<float> out(bytes.size() / 4);
  std::memcpy(out.data(), bytes.data(), out.size() * 4);  // little-endian hosts only, as this test runs
  return out;
}

TEST(PlaybackPage, EmbedsTheLogsColumnsAsFloat32AndIsDeterministic) {
  playback::PageInputs inputs;
  inputs.logs.push_back(playback::parseFlightLog(logText(), "dir/flight.csv"));
  const std::string page = playback::renderPage(inputs);
  EXPECT_EQ(page, playback::renderPage(inputs));  // same log, same bytes
  const std::string data = dataOf(page);
  EXPECT_EQ(jsonObjectError(data), "");
  EXPECT_EQ(data.find('<'), std::string::npos);
  const std::smatch match = [&] {
    std::smatch m;
    std::regex_search(data, m, std::regex("\"e_true\":\"([A-Za-z0-9+/=]*)\""));
    return m;
  }();
  ASSERT_EQ(match.size(), 2u);
  const std::vector<float> e_true = decodeFloat32(match[1].str());
  ASSERT_EQ(e_true.size(), flight().size());
  for (std::size_t i = 0; i < e_true.size(); ++i) EXPECT_EQ(e_true[i], static_cast<float>(flight()[i].true_error_m));
  EXPECT_NE(data.find(kRun), std::string::npos);  // the run line, verbatim
  EXPECT_NE(page.find("Content-Security-Policy\" content=\"default-src 'none'"), std::string::npos);  // no request
}

// A real flight's page holds the columns the log has and no truth column, says so, and has
// no clearance (that is of the true poses).
TEST(PlaybackPage, ARealFlightsPageHoldsNoTruth) {
  playback::PageInputs inputs;
  inputs.logs.push_back(playback::parseFlightLog(sim::formatFlightLog(flight(), kRun, sim::FlightLogContent::kOnboard), "real.csv"));
  const std::string data = dataOf(playback::renderPage(inputs));
  EXPECT_EQ(jsonObjectError(data), "");
  EXPECT_NE(data.find("\"truth\":false"), std::string::npos);
  EXPECT_NE(data.find("\"rel_est_qw\":\""), std::string::npos);
  EXPECT_NE(data.find("\"meas_px\":\""), std::string::npos);
  for (const char* truth : {"\"rel_true_px\"", "\"target_w_px\"", "\"quad_w_px\"", "\"e_true\""})
    EXPECT_EQ(data.find(truth), std::string::npos) << truth;
  EXPECT_NE(data.find("\"clearance\":null"), std::string::npos);
}

// The run line's absolute paths are named by their file names, and a file given to the page
// (--ref, --scene) as it was given; nothing else in the run line changes.
TEST(PlaybackPage, NamesFilesAsGivenNotByTheRunLinesAbsolutePaths) {
  const std::string run = R"({"inputs":{"scheme":"fixed-plan","reference":"/home/someone/work/fig.csv","scene":"/srv/x/r\"ings.yaml",)"
                          R"("profile":"paper","note":"a \"quoted\" /path"},"steps":30})";
  playback::PageInputs inputs;
  inputs.logs.push_back(playback::parseFlightLog(sim::formatFlightLog(flight(), run), "logs/flight.csv"));
  std::string data = dataOf(playback::renderPage(inputs));
  EXPECT_NE(data.find(R"("run":{"inputs":{"scheme":"fixed-plan","reference":"fig.csv","scene":"r\"ings.yaml","profile":"paper",)"
                      R"("note":"a \"quoted\" /path"},"steps":30})"), std::string::npos) << data.substr(0, 400);
  EXPECT_EQ(data.find("/home/someone"), std::string::npos);
  EXPECT_NE(data.find(R"("source":"logs/flight.csv")"), std::string::npos);  // the log as given
  inputs.reference_path = "refs/fig.csv";
  data = dataOf(playback::renderPage(inputs));
  EXPECT_NE(data.find(R"("reference":"refs/fig.csv","scene":"r\"ings.yaml")"), std::string::npos);
}

TEST(PlaybackPage, ComparesFlightsOfOneReferenceAndRefusesAnother) {
  playback::PageInputs inputs;
  inputs.logs.push_back(playback::parseFlightLog(logText(1), "a.csv"));
  inputs.logs.push_back(playback::parseFlightLog(logText(2), "b.csv"));  // another seed, the same point
  EXPECT_NO_THROW(playback::renderPage(inputs));
  inputs.logs.push_back(playback::parseFlightLog(
      editLine(logText(1), 10, [](std::string r) { return replaceField(r, columnIndex("ref_pz"), "2.5"); }), "c.csv"));
  try {
    playback::renderPage(inputs);
    FAIL() << "a log of another reference was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).substr(0, 60), "c.csv: flies another reference than a.csv: ref_p differs by ");
  }
  inputs.logs.assign(playback::kMaxLogs + 1, inputs.logs[0]);
  EXPECT_THROW(playback::renderPage(inputs), InputError);
  EXPECT_THROW(playback::renderPage({}), InputError);
}

}  // namespace
}  // namespace coni
