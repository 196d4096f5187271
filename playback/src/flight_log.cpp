#include "coni/playback/flight_log.hpp"

#include <algorithm>
#include <stdexcept>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json_read.hpp"
#include "coni/sim/flight_log.hpp"

namespace coni::playback {

const std::vector<std::string>& flightLogColumns() { return sim::flightLogColumns(); }

const std::vector<double>& FlightLog::column(std::string_view name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::out_of_range("flight log has no column '" + std::string(name) + "'");
  return values[static_cast<std::size_t>(it - columns.begin())];
}

namespace {

static_assert(kMaxLogRows == sim::kMaxFlightLogRows, "the page draws any log coni writes");

// The page draws every column of this version, each value finite but e and e_x0, NaN in coni
// onboard's rows without a step (sim::FlightLogReader), the bias columns, and the estimates
// under the estimate_nan fault the log records (sim::FlightLogRules); the run line is shown,
// so it must be one JSON object. A real flight's log (no truth group) is read too: the page
// then draws what the onboard computer knew.
FlightLog parseFlightLog(InputLines& in, const std::string& source) {
  sim::FlightLogRules rules{true, {}, false, true};
  rules.estimates_nan_need_fault = true;  // drawn as gaps, the estimate hidden, the readout saying so
  rules.truth_required = false;
  rules.errors_may_be_nan = true;  // a real landing's rows at minimum thrust have no step, so no e: gaps
  sim::FlightLogReader reader(in, source, rules);
  FlightLog log;
  log.source = source;
  log.has_truth = reader.hasTruth();
  if (reader.runLine() > 0) {
    const std::string error = jsonObjectError(reader.runJson());
    if (!error.empty())
      throw InputError(source + ":" + std::to_string(reader.runLine()) + ": run: not one JSON object: " + error);
    log.run_json = reader.runJson();
  }
  log.columns = reader.columns();
  log.values.assign(log.columns.size(), {});
  std::vector<double> row;
  while (reader.next(row))
    for (std::size_t i = 0; i < row.size(); ++i) log.values[i].push_back(row[i]);
  if (log.rows() == 0) throw InputError(source + ": no rows");
  return log;
}

}  // namespace

FlightLog parseFlightLog(const std::string& text, const std::string& source) {
  InputLines in(text);
  return parseFlightLog(in, source);
}

void requireFlownFile(const FlightLog& log, const std::string& what, const std::string& option, const std::string& path,
                      const std::string& digest) {
  sim::requireFlownFile(log.run_json, log.source, what, option, path, digest);
}

FlightLog readFlightLog(const std::string& path) {
  InputLines in(path, kMaxCsvBytes);  // a device or a folder is refused; read once, a pipe works
  return parseFlightLog(in, path);
}

}  // namespace coni::playback
