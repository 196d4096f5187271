#pragma once
// A flight log (docs/flight-log.md) read whole and strictly, for the playback page: every
// column the writer writes for the log's kind (a simulated flight's, or a real one's without
// the truth group) must be there, once, and every value finite; time increases. Three kinds
// of NaN are read, each for its reason:
// - the estimator's bias columns, where the MPC flew without the estimator;
// - e and e_x0, on coni onboard's rows without a control step (after touchdown);
// - the estimates (rel_est_*, meas_*, e, e_x0) of a simulated flight under the estimate_nan
//   fault it records: only in a log with the truth group whose run line turns that fault on,
//   and only from the fault's start_s on (its NaN measurements arrive until a latency after
//   the window). A NaN estimate in a real flight's log, in one without a run line or before
//   the fault is refused: no fault explains it (sim::FlightLogRules).
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace coni::playback {

struct FlightLog {
  std::string source;                       // the path (or name) it was read from
  std::string run_json;                     // the '# run:' line's object, checked JSON; empty when absent
  bool has_truth = true;                    // false: a real flight's log, without the truth group
  std::vector<std::string> columns;         // in file order
  std::vector<std::vector<double>> values;  // values[column][row]; solver_status as its mpc::SolveStatus code
  std::size_t rows() const { return values.empty() ? 0 : values[0].size(); }
  // The column's values; throws std::out_of_range for a name the log does not have.
  const std::vector<double>& column(std::string_view name) const;
};

// Budgets: a log longer than an hour at 100 Hz would make a page of hundreds of MB.
inline constexpr std::size_t kMaxLogRows = 360000;

// Throws InputError "path:line: column: what" for the first fault: no format line, a part of
// the truth group, a missing, repeated or unknown column, a row of the wrong width, a value that is not a finite number (but the NaNs above),
// an unknown solver status, a quaternion off unit norm, time that does not increase, a file cut
// off mid-row, more than kMaxLogRows rows, or a '# run:' line that is not one JSON object.
FlightLog readFlightLog(const std::string& path);
FlightLog parseFlightLog(const std::string& text, const std::string& source);

// Throws InputError unless the file given as `option` (`path`, its bytes' FNV-1a 64 `digest`)
// is the `what` ("reference" or "scene") that `log` flew, by its '# run:' line's inputs
// (`reference_fnv1a64`, `scene_fnv1a64`): another file, or one given for a log that flew none,
// is refused naming both. A log without that record (no run line, an older coni) passes.
void requireFlownFile(const FlightLog& log, const std::string& what, const std::string& option, const std::string& path,
                      const std::string& digest);

// The columns of a flight log in their documented order (as the simulator writes them).
const std::vector<std::string>& flightLogColumns();

}  // namespace coni::playback
