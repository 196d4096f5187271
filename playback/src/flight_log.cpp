#include "coni/playback/flight_log.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json_read.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/sim/closed_loop.hpp"

namespace coni::playback {
namespace {

std::vector<std::string> splitCommas(std::string_view line) {
  std::vector<std::string> fields;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    fields.emplace_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// Quaternion columns (w first) whose norm must be 1: they are drawn as attitudes.
constexpr const char* kQuaternions[] = {"target_w_q", "quad_w_q", "rel_true_q", "rel_est_q", "ref_q"};
constexpr double kUnitTolerance = 1e-6;

}  // namespace

const std::vector<std::string>& flightLogColumns() {
  // The simulator's own column row (its empty log): one source of truth for the column set.
  static const std::vector<std::string> columns = [] {
    const std::string text = sim::formatFlightLog({}, "");
    const std::size_t first = text.find('\n') + 1;
    return splitCommas(std::string_view(text).substr(first, text.find('\n', first) - first));
  }();
  return columns;
}

const std::vector<double>& FlightLog::column(std::string_view name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::out_of_range("flight log has no column '" + std::string(name) + "'");
  return values[static_cast<std::size_t>(it - columns.begin())];
}

namespace {

// Streams the lines once and refuses as it goes (the row limit, increasing time, the values),
// so that a log of ten million rows is refused at the limit, in bounded memory.
FlightLog parseFlightLog(InputLines& in, const std::string& source) {
  FlightLog log;
  log.source = source;
  int line_number = 0;
  std::string_view line;
  // Returns false at the end of the input; `cut` tells that the line had no line end.
  bool cut = false;
  auto next = [&]() {
    if (!in.next(line)) return false;
    cut = in.cut();
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_number;
    return true;
  };
  auto where = [&]() { return source + ":" + std::to_string(line_number) + ": "; };

  const std::string format_line = std::string("# format: ") + sim::kFlightLogFormat;
  if (!next() || line != format_line)
    throw InputError(source + ":1: expected '" + format_line + "': not a flight log" +
                     (line.rfind("# format:", 0) == 0 ? " of this version" : ""));
  while (true) {
    if (!next()) throw InputError(where() + "no column row");
    if (line.empty() || line[0] != '#') break;
    if (line.rfind("# run:", 0) == 0) {
      if (!log.run_json.empty()) throw InputError(where() + "run: a second '# run:' line");
      std::string_view json = line.substr(6);
      while (!json.empty() && json.front() == ' ') json.remove_prefix(1);
      const std::string error = jsonObjectError(json);
      if (!error.empty()) throw InputError(where() + "run: not one JSON object: " + error);
      log.run_json = std::string(json);
    }
  }

  // The column row: every documented column once, nothing else.
  log.columns = splitCommas(line);  // copied: `line` lives until the next line only
  const std::vector<std::string>& expected = flightLogColumns();
  for (std::size_t i = 0; i < log.columns.size(); ++i) {
    const std::string& name = log.columns[i];
    if (std::find(expected.begin(), expected.end(), name) == expected.end())
      throw InputError(where() + "column " + std::to_string(i + 1) + " '" + name + "' is not a flight-log column");
    if (std::find(log.columns.begin(), log.columns.begin() + static_cast<long>(i), name) != log.columns.begin() + static_cast<long>(i))
      throw InputError(where() + "column '" + name + "' appears twice");
  }
  for (const std::string& name : expected)
    if (std::find(log.columns.begin(), log.columns.end(), name) == log.columns.end())
      throw InputError(where() + "column '" + name + "' is missing");
  const std::size_t width = log.columns.size();
  log.values.assign(width, {});
  const std::size_t t_column = static_cast<std::size_t>(std::find(log.columns.begin(), log.columns.end(), "t") - log.columns.begin());
  const std::size_t status_column =
      static_cast<std::size_t>(std::find(log.columns.begin(), log.columns.end(), "solver_status") - log.columns.begin());
  std::vector<std::array<std::size_t, 4>> quaternions;
  for (const char* prefix : kQuaternions) {
    std::array<std::size_t, 4> q{};
    for (int k = 0; k < 4; ++k)
      q[k] = static_cast<std::size_t>(std::find(log.columns.begin(), log.columns.end(), std::string(prefix) + "wxyz"[k]) -
                                      log.columns.begin());
    quaternions.push_back(q);
  }

  std::vector<double> row(width);
  while (next()) {
    if (line.empty()) continue;
    if (cut) throw InputError(where() + "the last line has no line end: the file was cut off mid-row");
    std::size_t start = 0;
    for (std::size_t i = 0; i < width; ++i) {
      const std::size_t comma = line.find(',', start);
      const bool last = i + 1 == width;
      if (last != (comma == std::string_view::npos))
        throw InputError(where() + "expected " + std::to_string(width) + " values, got " + std::to_string(splitCommas(line).size()));
      const std::string_view field = line.substr(start, (last ? line.size() : comma) - start);
      start = comma + 1;
      if (i == status_column) {
        int code = -1;
        for (int s = 0; s < mpc::kSolveStatusCount; ++s)
          if (field == mpc::solveStatusName(static_cast<mpc::SolveStatus>(s))) code = s;
        if (code < 0) throw InputError(where() + log.columns[i] + ": unknown solver status '" + std::string(field) + "'");
        row[i] = code;
        continue;
      }
      double value = 0.0;
      const auto result = std::from_chars(field.data(), field.data() + field.size(), value);
      if (field.empty() || result.ec != std::errc() || result.ptr != field.data() + field.size() || !std::isfinite(value))
        throw InputError(where() + log.columns[i] + ": expected a finite number, got '" + std::string(field) + "'");
      row[i] = value;
    }
    if (!log.values[t_column].empty() && !(row[t_column] > log.values[t_column].back()))
      throw InputError(where() + "t: " + formatNumber(row[t_column]) + " does not increase (the row before: " +
                       formatNumber(log.values[t_column].back()) + ")");
    for (std::size_t k = 0; k < quaternions.size(); ++k) {
      const auto& q = quaternions[k];
      const double norm = std::sqrt(row[q[0]] * row[q[0]] + row[q[1]] * row[q[1]] + row[q[2]] * row[q[2]] + row[q[3]] * row[q[3]]);
      if (!(std::abs(norm - 1.0) <= kUnitTolerance))
        throw InputError(where() + kQuaternions[k] + "w..z: norm " + formatNumber(norm) + ", expected 1");
    }
    if (log.values[0].size() >= kMaxLogRows)
      throw InputError(where() + "more than " + std::to_string(kMaxLogRows) + " rows (an hour at 100 Hz), the page's limit");
    for (std::size_t i = 0; i < width; ++i) log.values[i].push_back(row[i]);
  }
  if (log.rows() == 0) throw InputError(source + ": no rows");
  return log;
}

}  // namespace

FlightLog parseFlightLog(const std::string& text, const std::string& source) {
  InputLines in(text);
  return parseFlightLog(in, source);
}

namespace {

// A string (or null) input of the run, `"inputs":{..."key":"text"...}`: nullopt when the key is
// absent (or the log has no run line); "" for null. The run line was checked when read.
std::optional<std::string> runInput(const std::string& run_json, const std::string& key) {
  if (run_json.empty()) return std::nullopt;
  for (const JsonLeaf& leaf : flattenJson(run_json, '.'))
    if (leaf.key == "inputs." + key) return leaf.text;
  return std::nullopt;
}

}  // namespace

void requireFlownFile(const FlightLog& log, const std::string& what, const std::string& option, const std::string& path,
                      const std::string& digest) {
  const std::optional<std::string> flown = runInput(log.run_json, what + "_fnv1a64");
  if (!flown || *flown == digest) return;
  const std::string flown_path = runInput(log.run_json, what).value_or("");
  if (flown->empty())
    throw InputError(option + " " + path + ": " + log.source + " was flown without a " + what + " (its run line: " + what +
                     " null), so this is not the one it flew");
  throw InputError(option + " " + path + ": not the " + what + " " + log.source + " flew: its bytes' fnv1a64 is " + digest +
                   ", the log's run line records " + (flown_path.empty() ? std::string("one") : "'" + flown_path + "'") +
                   " with fnv1a64 " + *flown);
}

FlightLog readFlightLog(const std::string& path) {
  InputLines in(path, kMaxCsvBytes);  // a device or a folder is refused; read once, a pipe works
  return parseFlightLog(in, path);
}

}  // namespace coni::playback
