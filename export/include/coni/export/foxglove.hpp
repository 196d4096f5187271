#pragma once
// A flight as MCAP for Foxglove Studio (docs/foxglove.md): the frames W, N and B as
// foxglove.FrameTransform, the scene, the quadrotor and the paths as foxglove.SceneUpdate, and
// the log's time series as JSON objects that the Plot panel reads by message path.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "coni/common/files.hpp"
#include "coni/common/reference.hpp"
#include "coni/geometry/scene.hpp"

namespace coni::exporter {

// A flight log (docs/flight-log.md, version 2) read whole, with or without the truth group.
struct FlightTable {
  std::string source;
  std::string run_json;                     // the '# run:' line's object, checked; empty when absent
  std::vector<std::string> columns;         // in file order
  std::vector<std::vector<double>> values;  // values[column][row]; solver_status as its code
  bool has_truth = true;                    // false: a real flight's log
  std::size_t rows() const { return values.empty() ? 0 : values[0].size(); }
  bool has(std::string_view name) const;
  // Throws std::out_of_range for a name the log does not have.
  const std::vector<double>& column(std::string_view name) const;
};

// Throws InputError "source:line: what" for a log that is not one (sim::FlightLogReader's
// faults), one of version 1, without rows, with a run line that is not one JSON object, or with a
// time before 0 (MCAP's timestamps are unsigned). A NaN estimate is read only under the
// estimate_nan fault the log records (sim::FlightLogRules::estimates_nan_need_fault); e and
// e_x0 may be NaN too on coni onboard's rows without a step.
FlightTable readFlightTable(InputLines& in, const std::string& source);

struct FlightExportInputs {
  const FlightTable* log = nullptr;
  std::optional<Reference> reference;    // drawn as the reference path; else the log's ref_p
  std::string reference_source;          // its path, for the file's metadata
  std::optional<geometry::Scene> scene;  // drawn; else a stand-in vehicle and pad
  std::string scene_source;
};

struct ExportedChannel {
  std::string topic, schema;
  std::uint64_t messages = 0;
};

struct FlightExport {
  std::uint64_t bytes = 0;                // the file's size
  std::vector<ExportedChannel> channels;  // in channel-id order
};

// The MCAP file, streamed to `out` (the log's table and one chunk in memory). Same inputs,
// same bytes.
FlightExport exportFlight(const FlightExportInputs& inputs, std::ostream& out);

}  // namespace coni::exporter
